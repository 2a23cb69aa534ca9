#!/usr/bin/env bash
# Sources client/completion/demlab.bash in a plain bash (no bash-completion package) and checks
# what it completes; also that it offers every subcommand and long option `demlab --help` lists.
# Usage: completion_check.sh COMPLETION_SCRIPT DEMLAB_BINARY
set -u
script=$1 demlab=$2
# shellcheck source=/dev/null
source "$script" || { echo "cannot source $script"; exit 1; }
failures=0

# Completions of a command line whose last word is being completed ("" = a new word).
complete_line() {
    COMP_WORDS=("$@")
    COMP_CWORD=$((${#COMP_WORDS[@]} - 1))
    COMPREPLY=()
    _demlab
    printf '%s\n' "${COMPREPLY[@]}" | sort | tr '\n' ' ' | sed 's/ $//'
}

expect() {
    local want=$1
    shift
    local got
    got=$(complete_line "$@")
    if [[ $got != "$want" ]]; then
        echo "FAIL: '$*' completes to '$got', expected '$want'"
        failures=$((failures + 1))
    fi
}

# Whether `word` is among the completions of the line.
expect_has() {
    local word=$1
    shift
    local got
    got=" $(complete_line "$@") "
    if [[ $got != *" $word "* ]]; then
        echo "FAIL: '$*' does not offer $word (got:$got)"
        failures=$((failures + 1))
    fi
}

[[ $(complete -p demlab 2>/dev/null) == *"-F _demlab"* ]] || { echo "FAIL: not registered"; failures=$((failures + 1)); }
expect "export" demlab ex
expect "status submit" demlab s
expect "--server" demlab --se
expect "export" demlab --server http://h:1 exp
expect "lammps-dump" demlab export p.h5 --format l
expect "csv lammps-dump vtk xdmf xyz" demlab export p.h5 -f ""
expect "--snapshot" demlab export p.h5 --sn
expect "succeeded" demlab list --state su
expect "cancelled cancelling" demlab list --state canc
expect "fire local_damping" demlab reproduce --relaxation ""
# Job ids come from `demlab list --json` of the server the line names: a stand-in CLI answers.
stub=$(mktemp -d)
cat >"$stub/demlab" <<'STUB'
#!/usr/bin/env bash
[[ "$*" == "--server http://h:1 list --json --limit 200" ]] || exit 3
echo '{"campaign_id":"c9","id":"j0123","index":{"n":8},"state":"running"}'
echo '{"campaign_id":null,"id":"j0456","index":{},"state":"succeeded"}'
STUB
chmod +x "$stub/demlab"
PATH="$stub:$PATH" expect "j0123 j0456" demlab --server http://h:1 status ""
PATH="$stub:$PATH" expect "j0456" demlab --server http://h:1 cancel j04
PATH="$stub:$PATH" expect "" demlab --server http://h:1 data j0123 ""   # a dataset, not an id
rm -rf "$stub"

# Every subcommand and every long option of the CLI is offered.
commands=$("$demlab" --help | sed -n '/^Subcommands:/,/^$/p' | awk 'NR > 1 && NF {print $1}')
[[ -n $commands ]] || { echo "FAIL: no subcommands in demlab --help"; exit 1; }
for c in $commands; do
    expect_has "$c" demlab ""
    for opt in $("$demlab" "$c" --help | sed -n '/^Options:/,/^$/p' | grep -o -- '--[a-z_][a-z_-]*' | sort -u); do
        expect_has "$opt" demlab "$c" --
    done
done

if ((failures)); then
    echo "$failures completion check(s) failed"
    exit 1
fi
echo "completion ok"
