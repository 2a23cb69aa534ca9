#!/usr/bin/env bash
# Service benchmark on loopback: submission and query latency (p50/p99) and throughput with 50
# concurrent clients, the profile-slice query p99, and demlabd's RSS with 10,000 catalogued jobs
# while two run, and (on a second daemon with the real runner) the slice query. Uses the Release build in build/ (scripts/build) and the fake runner for the
# queue load (the figures are about the service, not the physics).
#   bench/service/run.sh [CLIENTS] [REQUESTS_PER_CLIENT]
# (bench/service/single_client.sh repeats the single-client submission line on fresh daemons.)
# Closed loop (each client waits for its reply before the next request) measures throughput; the
# open-loop lines (demlab-loadgen's RATE) measure latency at a given offered load.
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
. "$here/bench/service/common.sh"
clients=${1:-50}
per=${2:-100}
demlabd="$here/build/server/demlabd"
[ -x "$demlabd" ] || { echo "run scripts/build first (needs $demlabd)" >&2; exit 2; }
lg=$(build_loadgen "$here")
data=$(mktemp -d)
cleanup() { [ -n "${pid:-}" ] && kill "$pid" 2>/dev/null; wait 2>/dev/null; rm -rf "$data"; }
trap cleanup EXIT
# The floor under a durable submission: what one fsync of a 4 KiB append costs on this disk (a
# synchronous commit is one or two of them). Its p99 bounds the service's single-client p99.
/usr/bin/python3 - "$data" <<'PY'
import os, sys, time
fd = os.open(os.path.join(sys.argv[1], "fsync-probe"), os.O_WRONLY | os.O_CREAT)
t = []
for _ in range(1000):
    os.write(fd, b"x" * 4096)
    t0 = time.perf_counter()
    os.fsync(fd)
    t.append(time.perf_counter() - t0)
os.close(fd)
os.unlink(os.path.join(sys.argv[1], "fsync-probe"))
t.sort()
# A request arriving at a random moment lands in an fsync with a probability proportional to its
# length, so the rare slow ones (the max is often 50x the median) weigh on a request's p99 far
# more than on the p99 over fsyncs: the "seen by arrivals" p99 is the length at which the longer
# fsyncs hold 1 % of the time. A synced submission waits for the fsync in progress, then its own.
total, acc, seen = sum(t), 0.0, t[-1]
for d in reversed(t):
    acc += d
    if acc >= 0.01 * total:
        seen = d
        break
print(f"disk    fsync of a 4 KiB append: p50={t[500]*1e3:.3f}ms p99={t[990]*1e3:.3f}ms "
      f"max={t[-1]*1e3:.3f}ms seen_by_arrivals_p99={seen*1e3:.3f}ms "
      f"(1,000 in the data directory)")
PY
sync_mode=${DEMLAB_SQLITE_SYNCHRONOUS:-FULL}
"$demlabd" --data "$data" --port 0 "${FAKE_DAEMON_FLAGS[@]}" \
  --sqlite-synchronous "$sync_mode" >"$data/log" 2>&1 &
pid=$!
port=$(daemon_port "$data")
echo "# demlabd pid $pid port $port, sqlite synchronous=$sync_mode, $(nproc) cores"
# The daemon's own view of each phase's commits (group commit's share of a submission's latency,
# beside the disk's fsync above): its catalog histograms, scraped before and after.
scrape() { curl -s "http://127.0.0.1:$port/v1/metrics" >"$data/metrics.$1"; }
commits() { /usr/bin/python3 "$here/bench/service/commit_quantiles.py" "$1" "$data/metrics.$2" "$data/metrics.$3"; }
scrape 0
"$lg" "$port" submit "$clients" "$per" 1 2>"$data/first"
id=$(sed -n 's/first_id=//p' "$data/first")
scrape 1 && commits "submit $clients clients, closed loop" 0 1
# One client alone: the service time without queueing behind 49 others (closed-loop clients).
"$lg" "$port" submit 1 500 9000000 2>/dev/null
scrape 2 && commits "submit 1 client" 1 2
# Open loop: 50 clients offering 1,000 and then 2,000 submissions/s between them for 3 s; the
# latency of each is counted from when it was due (what a lab's scripts see at that load).
"$lg" "$port" submit "$clients" 60 12000000 1000 2>/dev/null
scrape 3 && commits "submit 1,000/s offered" 2 3
"$lg" "$port" submit "$clients" 120 15000000 2000 2>/dev/null
scrape 4 && commits "submit 2,000/s offered" 3 4
"$lg" "$port" get "$clients" "$per" "/v1/jobs/$id"
"$lg" "$port" list "$clients" "$((per / 4 > 0 ? per / 4 : 1))"
# Top up to 10,000 catalogued jobs, then measure RSS with two jobs running.
have=$(curl -s "http://127.0.0.1:$port/v1/metrics" | awk '/^demlab_jobs\{/ {s+=$2} END {print s+0}')
if [ "$have" -lt 10000 ]; then "$lg" "$port" submit 10 $(((10000 - have + 9) / 10)) 5000000 >/dev/null 2>&1 || true; fi
running=$(curl -s "http://127.0.0.1:$port/v1/jobs?state=running&limit=10" | python3 -c 'import json,sys;print(json.load(sys.stdin)["count"])')
total=$(curl -s "http://127.0.0.1:$port/v1/metrics" | awk '/^demlab_jobs\{/ {s+=$2} END {print s}')
rss=$(awk '/VmRSS/ {print $2, $3}' /proc/$pid/status)
echo "rss     catalogued_jobs=$total running=$running VmRSS=$rss"
# Profile-slice query: a real result (real runner, 400 disks) with a 51 x 96 profile dataset, served
# by a second daemon on its own data directory; 50 clients read 50 rows x 96 slices.
real_data="$data/real"
mkdir -p "$real_data"
"$demlabd" --data "$real_data" --port 0 --workers 1 --handler-threads 64 \
  --assembly-cache "$here/build/assembly-cache" >"$real_data/log" 2>&1 &
rpid=$!
rport=$(daemon_port "$real_data")
spec='{"schema_version":1,"series":"II","seed":1,"label":"service bench: 96 slices x 51 outputs",
  "assembly":{"generate":{"particles":400}},"loading":{"gamma_max":0.005},
  "outputs":{"slices":96,"profile_interval":0.0001,"timeseries_interval":0.0001}}'
rid=$(submit_job "$rport" "$spec")
for _ in $(seq 600); do
  st=$(job_state "$rport" "$rid")
  [ "$st" = succeeded ] || [ "$st" = failed ] && break
  sleep 0.5
done
echo "# real job $rid: $st"
"$lg" "$rport" get "$clients" "$per" "/v1/results/$rid/data/profiles/sigma21_strip?rows=0:50&cols=0:96"
"$lg" "$rport" get 1 500 "/v1/results/$rid/data/profiles/sigma21_strip?rows=0:50&cols=0:96"
# Open loop: 50 clients offering 500 slice queries/s between them for 3 s.
"$lg" "$rport" get "$clients" 30 "/v1/results/$rid/data/profiles/sigma21_strip?rows=0:50&cols=0:96" 500
# Issue 26's case: 20 concurrent readers while another job runs and writes its payload (a longer
# Series I on the same daemon's one worker).
wspec='{"schema_version":1,"series":"I","seed":2,"label":"service bench: a job writing",
  "assembly":{"generate":{"particles":400}},"loading":{"gamma_max":0.05},
  "outputs":{"slices":96,"profile_interval":0.0001,"timeseries_interval":0.0001}}'
wid=$(submit_job "$rport" "$wspec")
for _ in $(seq 100); do
  st=$(job_state "$rport" "$wid")
  [ "$st" = running ] && break
  sleep 0.1
done
"$lg" "$rport" get 20 "$per" "/v1/results/$rid/data/profiles/sigma21_strip?rows=0:50&cols=0:96"
st=$(job_state "$rport" "$wid")
echo "# the writing job $wid was $st when the 20 readers finished (must be running)"
kill "$rpid" 2>/dev/null || true
echo "# reproduce: bench/service/run.sh $clients $per   (DEMLAB_SQLITE_SYNCHRONOUS=NORMAL to compare)"
