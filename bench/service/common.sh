# Sourced by the service benchmarks (run.sh, single_client.sh): the load generator's build, the
# fake-runner daemon both start, and the wait for a daemon's port.

# The queue load: a fake runner (the figures are about the service, not the physics) whose two
# workers step every 50 ms, so progress commits interleave with the submissions.
FAKE_DAEMON_FLAGS=(--runner fake --fake-steps 100000 --fake-step-ms 50 --workers 2
  --handler-threads 64 --io-threads 4 --max-queued-per-user 1000000)

# build_loadgen ROOT: builds bench/service's demlab-loadgen and prints its path.
build_loadgen() {
  cmake -S "$1/bench/service" -B "$1/build-bench-service" >/dev/null
  cmake --build "$1/build-bench-service" >/dev/null
  echo "$1/build-bench-service/demlab-loadgen"
}

# submit_job PORT SPEC_JSON: submits and prints the new job's id.
submit_job() {
  curl -s -X POST -H 'Content-Type: application/json' --data "$2" "http://127.0.0.1:$1/v1/jobs" |
    /usr/bin/python3 -c 'import json,sys;print(json.load(sys.stdin)["id"])'
}

# job_state PORT ID: prints the job's state.
job_state() {
  curl -s "http://127.0.0.1:$1/v1/jobs/$2" |
    /usr/bin/python3 -c 'import json,sys;print(json.load(sys.stdin)["state"])'
}

# daemon_port DATA_DIR: waits (up to 5 s) for the daemon started on DATA_DIR with --port 0 and
# prints the port it bound.
daemon_port() {
  for _ in $(seq 100); do [ -s "$1/demlabd.port" ] && break; sleep 0.05; done
  cat "$1/demlabd.port"
}
