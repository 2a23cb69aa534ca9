#!/usr/bin/env bash
# The single-client durable submission latency, repeated on fresh daemons: the figure behind the
# "p99 <= 2 ms" target, whose run-to-run spread on a shared VM is larger than one run shows.
# Each run starts a daemon (fake runner, two jobs stepping every 50 ms so progress commits
# interleave with the submissions), then one closed-loop client makes 1,000 submissions.
# Several binaries alternate run by run, for a side-by-side A/B of two builds.
#   bench/service/single_client.sh [RUNS] [DEMLABD...]    (default: 10 runs of build/server/demlabd)
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
. "$here/bench/service/common.sh"
runs=${1:-10}
shift || true
[ $# -gt 0 ] || set -- "$here/build/server/demlabd"
for bin in "$@"; do [ -x "$bin" ] || { echo "no executable $bin (run scripts/build first)" >&2; exit 2; }; done
lg=$(build_loadgen "$here")
p99s=$(mktemp)
trap 'rm -f "$p99s"' EXIT
for run in $(seq "$runs"); do
  for bin in "$@"; do
    data=$(mktemp -d)
    "$bin" --data "$data" --port 0 "${FAKE_DAEMON_FLAGS[@]}" >"$data/log" 2>&1 &
    pid=$!
    port=$(daemon_port "$data")
    "$lg" "$port" submit 2 1 100 >/dev/null 2>&1  # the two running jobs
    sleep 0.3
    out=$("$lg" "$port" submit 1 1000 9000000 2>/dev/null)
    echo "run $run $bin: $out"
    echo "$bin $(sed -n 's/.*p99=\([0-9.]*\)ms.*/\1/p' <<<"$out")" >>"$p99s"
    kill "$pid"
    wait "$pid" 2>/dev/null || true
    rm -rf "$data"
  done
done
for bin in "$@"; do
  awk -v b="$bin" '$1 == b {print $2}' "$p99s" | sort -n |
    awk -v b="$bin" '{v[NR] = $1} END {m = NR % 2 ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2;
      printf "p99 over %d runs of %s: min %.3f median %.3f max %.3f ms\n", NR, b, v[1], m, v[NR]}'
done
echo "# reproduce: bench/service/single_client.sh $runs $*"
