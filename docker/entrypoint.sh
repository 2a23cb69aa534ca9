#!/bin/bash
# demlab-entrypoint: the container image's entrypoint (docker/Dockerfile; docs/operations.md,
# section 9 "Containers"). The data directory is $DEMLAB_DATA (/var/lib/demlab/data, the volume).
#
#   serve [OPTION...]   (the default command) demlabd in the foreground, listening on
#                       $DEMLAB_ADDRESS:$DEMLAB_PORT (0.0.0.0:8080); OPTIONs go to demlabd.
#                       SIGTERM drains it. Exit 2 (bad option, value or config key) or 3 (no user
#                       for a non-loopback address, lock held, address in use) would fail the same
#                       way on every restart, so instead of exiting (and being restarted in a loop
#                       by `restart: unless-stopped`) it says so and waits, unhealthy, until
#                       stopped; DEMLAB_HOLD_ON_FATAL=0 exits with the code instead.
#   init                creates the first admin user, $DEMLAB_ADMIN_USER (admin), unless the
#                       catalog already has an active user (so it is safe to run at every start),
#                       and writes its token to $DEMLAB_TOKEN_FILE
#                       ($DEMLAB_DATA/initial-admin-token), mode 0600. The token is printed nowhere.
#   health              exit 0 when GET /v1/health on 127.0.0.1:$DEMLAB_PORT says "status":"ok"
#                       (the image's HEALTHCHECK; the image has no curl)
#   user|backup|restore|verify-backup ARG...   demlabd SUBCOMMAND ARG... on $DEMLAB_DATA
#   anything else       run as it is (demlabd ..., demlab ..., bash)
set -euo pipefail

export DEMLAB_DATA=${DEMLAB_DATA:-/var/lib/demlab/data}
me=demlab-entrypoint

init() {
    local admin=${DEMLAB_ADMIN_USER:-admin}
    local token_file=${DEMLAB_TOKEN_FILE:-$DEMLAB_DATA/initial-admin-token}
    local users active tmp err
    if ! users=$(demlabd user list); then
        echo "$me init: cannot read the catalog in $DEMLAB_DATA (see above)" >&2
        exit 1
    fi
    # `user list`: NAME<TAB>ROLE<TAB>CREATED<TAB>active|revoked TIME
    active=$(awk -F'\t' '$4 == "active"' <<<"$users" | wc -l)
    if [ "$active" -gt 0 ]; then
        echo "$me init: $active active user(s) in $DEMLAB_DATA; no user created"
        return 0
    fi
    umask 077
    tmp=$(mktemp "$token_file.XXXXXX")
    err=$(mktemp)
    # stdout is the token alone; stderr's "shown only once" note would mislead here.
    if ! demlabd user add "$admin" --admin >"$tmp" 2>"$err"; then
        cat "$err" >&2
        rm -f "$tmp" "$err"
        echo "$me init: could not create the admin user '$admin'" >&2
        exit 1
    fi
    rm -f "$err"
    chmod 0600 "$tmp"
    mv -f "$tmp" "$token_file"
    echo "$me init: created the admin user '$admin'; its token is in $token_file (mode 0600)."
    echo "$me init: read it with: docker compose exec demlabd cat $token_file"
    echo "$me init: keep it somewhere safe, then delete the file (docker compose exec demlabd rm $token_file)."
}

health() {
    local reply
    { exec 3<>"/dev/tcp/127.0.0.1/${DEMLAB_PORT:-8080}"; } 2>/dev/null || exit 1
    printf 'GET /v1/health HTTP/1.0\r\nHost: localhost\r\n\r\n' >&3
    reply=$(timeout 4 cat <&3)
    exec 3<&-
    [[ $reply == "HTTP/1.1 200"* && $reply == *'"status":"ok"'* ]]
}

serve() {
    local pid rc
    demlabd "$@" &
    pid=$!
    # PID 1 gets docker's SIGTERM: pass it on (demlabd drains: running jobs checkpoint).
    # (SIGINT too: a background job of a script starts with SIGINT ignored.)
    trap 'kill -TERM "$pid" 2>/dev/null || true' TERM INT
    while :; do
        # A trapped signal ends `wait` early (status > 128): wait again while demlabd drains.
        if wait "$pid"; then rc=0; else rc=$?; fi
        kill -0 "$pid" 2>/dev/null || break
    done
    # demlabd ended just as a signal came in: bash kept its status for one more `wait`.
    if [ "$rc" -gt 128 ]; then
        if wait "$pid"; then rc=0; else rc=$?; fi
    fi
    trap - TERM INT
    case $rc in
        2) why="a bad option, value or configuration key" ;;
        3) why="no user for a non-loopback address (docker compose run --rm init creates one)"
           why+=", another demlabd holding the data directory's lock, or a port already in use" ;;
        *) exit "$rc" ;;
    esac
    echo "$me: demlabd exited $rc: $why; see its message above." >&2
    if [ "${DEMLAB_HOLD_ON_FATAL:-1}" = 0 ]; then
        exit "$rc"
    fi
    echo "$me: waiting instead of exiting: a restart would fail the same way." >&2
    echo "$me: fix it, then: docker compose up -d --force-recreate demlabd" >&2
    trap 'exit "$rc"' TERM INT
    while :; do
        sleep 3600 &
        wait $! || true
    done
}

cmd=${1:-serve}
[ $# -gt 0 ] && shift
case $cmd in
    serve) serve "$@" ;;
    init) init ;;
    health) health ;;
    user | backup | restore | verify-backup) exec demlabd "$cmd" "$@" ;;
    -*) serve "$cmd" "$@" ;;   # `docker run IMAGE --workers 8`: options for demlabd
    *) exec "$cmd" "$@" ;;
esac
