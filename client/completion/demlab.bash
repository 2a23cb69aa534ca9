# bash completion for demlab (the demlabd client). Installed to
# share/bash-completion/completions/demlab; or `source` this file. Kept in step with the CLI's
# subcommands by tests/completion (which compares it with `demlab --help`).

# Job ids from the server the command line names (its --server/--token, else the CLI's own
# defaults), newest first; nothing if it does not answer within two seconds.
_demlab_job_ids() {
    local args=() j
    for ((j = 1; j < cword; j++)); do
        case ${words[j]} in --server | --token | --cacert) args+=("${words[j]}" "${words[j + 1]}") ;; esac
    done
    timeout 2 "${words[0]}" "${args[@]}" list --json --limit 200 2>/dev/null |
        sed -n 's/^{.*"id":"\([^"]*\)".*/\1/p'
}

_demlab() {
    local cur prev words cword
    if declare -F _init_completion >/dev/null; then
        _init_completion || return
    else
        cur=${COMP_WORDS[COMP_CWORD]}
        prev=${COMP_WORDS[COMP_CWORD - 1]}
        words=("${COMP_WORDS[@]}")
        cword=$COMP_CWORD
    fi

    local commands="submit status wait list cancel get data fetch run export analyze reproduce token"
    local global="--server --token --cacert --version --help"

    # The subcommand: the first word after demlab that is not an option or its value.
    local cmd="" i
    for ((i = 1; i < cword; i++)); do
        case ${words[i]} in
            --server | --token | --cacert) ((i++)) ;;
            -*) ;;
            *) cmd=${words[i]}; break ;;
        esac
    done

    local opts files=""
    case $cmd in
        "")
            case $prev in
                --server | --token) return ;;
                --cacert) COMPREPLY=($(compgen -f -- "$cur")); return ;;
            esac
            if [[ $cur == -* ]]; then
                COMPREPLY=($(compgen -W "$global" -- "$cur"))
            else
                COMPREPLY=($(compgen -W "$commands" -- "$cur"))
            fi
            return
            ;;
        submit) opts="--wait --force --priority --idempotency-key -q --quiet --help"; files=json ;;
        status) opts="--json --help" ;;
        wait) opts="-q --quiet --help" ;;
        list)
            opts="--state --owner --series --n --phi --gamma_o --condition --campaign --label
                  --created_after --created_before --sort --limit --all --json --help"
            ;;
        cancel | get) opts="--help" ;;
        token)
            if [[ $cur == -* ]]; then
                COMPREPLY=($(compgen -W "--help" -- "$cur"))
            else
                COMPREPLY=($(compgen -W "rotate" -- "$cur"))
            fi
            return
            ;;
        data) opts="--rows --cols --csv --help" ;;
        fetch) opts="-o --output --help" ;;
        run) opts="-o --output --threads --checkpoint --no-resume --assembly-cache --progress-file --result-file --max-steps --max-particles --help"; files=json ;;
        export) opts="-f --format -o --output --snapshot --ascii --help"; files=h5 ;;
        reproduce) opts="--scale --out --threads --docs --python --plan-only --reuse-payloads --packings --sizes --relaxation --help" ;;
        analyze)
            local sub="" j
            for ((j = i + 1; j < cword; j++)); do
                case ${words[j]} in -*) ;; *) sub=${words[j]}; break ;; esac
            done
            if [[ -z $sub ]]; then
                if [[ $cur == -* ]]; then
                    COMPREPLY=($(compgen -W "--help" -- "$cur"))
                else
                    COMPREPLY=($(compgen -W "table2 fold voids bands" -- "$cur"))
                fi
                return
            fi
            opts="--help"
            [[ $sub == fold ]] && opts="--edges-pp --edges-p --grid --max-samples --help"
            [[ $sub == voids ]] && opts="--figure --grid --help"
            [[ $sub == bands ]] && opts="--table --window --step --threshold --match --reference --every --help"
            files=h5
            ;;
        *) return ;;
    esac

    case $prev in
        -f | --format)
            [[ $cmd == export ]] && COMPREPLY=($(compgen -W "lammps-dump xyz xdmf csv vtk" -- "$cur"))
            return
            ;;
        --state)
            COMPREPLY=($(compgen -W "queued running cancelling succeeded failed cancelled" -- "$cur"))
            return
            ;;
        --series)
            COMPREPLY=($(compgen -W "I II III IV" -- "$cur"))
            return
            ;;
        --scale)
            COMPREPLY=($(compgen -W "tiny small full" -- "$cur"))
            return
            ;;
        --sizes)
            COMPREPLY=($(compgen -W "power_law paper_cell_height" -- "$cur"))
            return
            ;;
        --relaxation)
            COMPREPLY=($(compgen -W "local_damping fire" -- "$cur"))
            return
            ;;
        --out)
            COMPREPLY=($(compgen -d -- "$cur"))
            return
            ;;
        --docs | --python)
            COMPREPLY=($(compgen -f -- "$cur"))
            return
            ;;
        -o | --output)
            COMPREPLY=($(compgen -f -- "$cur"))
            return
            ;;
        --priority | --idempotency-key | --threads | --snapshot | --rows | --cols | --limit | \
            --owner | --n | --phi | --gamma_o | --condition | --campaign | --label | --created_after | \
            --created_before | --sort | --server | --token | --edges-pp | --edges-p | --grid | --max-samples)
            return
            ;;
    esac

    # The job id: the first word after status, wait, cancel, get, data or fetch.
    local positional=0 j
    for ((j = i + 1; j < cword; j++)); do [[ ${words[j]} == -* ]] || ((positional++)); done
    if [[ $cur == -* ]]; then
        COMPREPLY=($(compgen -W "$opts" -- "$cur"))
    elif [[ $cmd =~ ^(status|wait|cancel|get|data|fetch)$ ]] && ((positional == 0)); then
        COMPREPLY=($(compgen -W "$(_demlab_job_ids)" -- "$cur"))
    elif [[ -n $files ]]; then
        COMPREPLY=($(compgen -f -X "!*.$files" -- "$cur") $(compgen -d -- "$cur"))
    fi
}
complete -o filenames -F _demlab demlab
