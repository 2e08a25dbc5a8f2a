#!/usr/bin/env bash
# `seamesh completion bash`: a script bash reads, that completes commands,
# subcommands, each command's options and the keys --set takes.
source "$(dirname "$0")/common.sh"
tmp="$E2E_DIR/completion"
rm -rf "$tmp" && mkdir -p "$tmp"
"$SEAMESH" completion bash > "$tmp/seamesh.bash" || fail "seamesh completion bash failed"
bash -n "$tmp/seamesh.bash" || fail "the completion script does not parse"
expect_error "bash" "$SEAMESH" completion fish
check() {  # expected words, then the command line, its last word being completed
  local want=$1; shift
  local got
  got=$(bash -c 'source "$1"; shift; COMP_WORDS=("$@"); COMP_CWORD=$((${#COMP_WORDS[@]} - 1)); _seamesh; echo "${COMPREPLY[*]}"' \
        _ "$tmp/seamesh.bash" "$@")
  [ "$got" = "$want" ] || fail "completing '$*': got '$got', want '$want'"
}
check "run" seamesh ru
check "--settings --set" seamesh run --se
check "Mapping.lp_px=" seamesh run data --set Mapping.lp
check "ate" seamesh eval a
check "--align" seamesh eval ate est.tum --al
check "--frames" seamesh track data --settings x.yaml --fr
check "--overwrite" seamesh map data --ov
check "--traj-format" seamesh eval rpe est.tum --tr
check "--num-frames" seamesh synth --nu
check "" seamesh run data --settings x
echo "completion ok"
