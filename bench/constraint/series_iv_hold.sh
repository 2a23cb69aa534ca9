#!/usr/bin/env bash
# The relaxation a Series IV hold measures, beside the two signed increments of the same condition:
# 2,000 disks, gamma_o = 1 %, condition 3 at n = 4, dgamma'' D50^2 = 1e-4 (peak strain ~1e-3),
# default numerics. Prints each run's dsigma21 at the reading levels and the Table 2 row.
#   bench/constraint/series_iv_hold.sh [OUT_DIR]     (needs scripts/build release)
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
out=${1:-/tmp/series_iv_hold}
demlab="$root/build/client/demlab"
mkdir -p "$out"
echo "# $0 $out"
for run in plus:'"sign":1' minus:'"sign":-1' hold:'"hold":true'; do
  name=${run%%:*}
  cat > "$out/$name.json" <<JSON
{"schema_version":1,"series":"IV","seed":1,"assembly":{"generate":{"particles":2000,"relaxation":"local_damping"}},
 "loading":{"n":4,"gamma_o":0.01,"condition":3,"increment":{${run#*:},"size":1e-4}},
 "outputs":{"profile_interval":0.05,"timeseries_interval":0.001,"slices":48},"numerics":{"threads":2}}
JSON
  "$demlab" run "$out/$name.json" -o "$out/$name.h5" --assembly-cache "$root/build/assembly-cache" \
    --result-file "$out/$name.result.json" >/dev/null 2>&1
  /usr/bin/python3 -c "import json,sys; s=json.load(open(sys.argv[1]))['summary']; print(sys.argv[2], 'dsigma21', round(s['dsigma21'], 5), 'increment_peak_strain', round(s['increment_peak_strain'], 6))" "$out/$name.result.json" "$name"
done
"$demlab" analyze table2 "$out"/plus.h5 "$out"/minus.h5 "$out"/hold.h5
