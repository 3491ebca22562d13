# Sourced by scripts/reproduce_skins.sh and scripts/reproduce_skating.sh after they set `repo`
# and `name` (the script's name for messages): their OUT [--episodes N] [--rollouts N] [--seed S]
# [--epochs N] arguments, the craft program, and one JSON value of a file.
# Sets out, episodes, rollouts, seed (defaults: the caller's values of those variables) and
# epoch_sets (--set train.epochs=N for the estimators when --epochs is given: smoke runs).
parse_reproduce_args() {
  if [[ $# -lt 1 || $1 == -* ]]; then
    usage >&2
    exit 2
  fi
  out=$1
  shift
  epoch_sets=()
  while [[ $# -gt 0 ]]; do
    [[ $# -ge 2 ]] || { echo "$name: $1: expected a value" >&2; exit 2; }
    case $1 in
      --episodes) episodes=$2 ;;
      --rollouts) rollouts=$2 ;;
      --seed) seed=$2 ;;
      --epochs) epoch_sets=(--set "train.epochs=$2") ;;
      *) echo "$name: unknown argument '$1'" >&2; exit 2 ;;
    esac
    shift 2
  done
  craft=${CRAFT_BIN:-$repo/build/bin/craft}
  [[ $craft == /* ]] || craft=$PWD/$craft
  [[ -x $craft ]] || { echo "$name: $craft: expected the craft program (scripts/build.sh)" >&2; exit 1; }
}

# One JSON value of a file, by a Python expression on `j` (python3 is a test dependency).
json_value() { /usr/bin/python3 -c "import json, sys; j = json.load(open(sys.argv[1])); print($2)" "$1"; }
