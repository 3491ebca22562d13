# Sourced by the scripts/reproduce_*.sh scripts after they set `repo` and `name` (the script's
# name for messages): their OUT [--episodes N] [--rollouts N] [--seed S] [--epochs N] arguments,
# the craft program, one JSON value of a file, a training stage that resumes, a file newer than
# its inputs, the Fig. 3 policies' labels and rollout lengths, the closed-loop columns of a
# rollout summary and the rollouts' pacing. The functions that run craft use $craft.
# Sets out, episodes, rollouts, seed (defaults: the caller's values of those variables) and
# epoch_sets (--set train.epochs=N for the estimators when --epochs is given: smoke runs). A
# caller with options of its own defines parse_extra_arg OPTION VALUE, which returns 0 when it
# takes them.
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
      *)
        if ! declare -F parse_extra_arg >/dev/null || ! parse_extra_arg "$1" "$2"; then
          echo "$name: unknown argument '$1'" >&2
          exit 2
        fi ;;
    esac
    shift 2
  done
  craft=${CRAFT_BIN:-$repo/build/bin/craft}
  [[ $craft == /* ]] || craft=$PWD/$craft
  [[ -x $craft ]] || { echo "$name: $craft: expected the craft program (scripts/build.sh)" >&2; exit 1; }
}

# The rollouts' pacing flag for --pace VALUE into `pace`: realtime, at the control rate (the
# published pace), or unpaced, as fast as they go (smoke runs).
set_pace() {
  case $1 in
    realtime) pace=--realtime ;;
    unpaced) pace= ;;
    *) echo "$name: --pace: expected realtime or unpaced, found '$1'" >&2; exit 2 ;;
  esac
}

# One JSON value of a file, by a Python expression on `j` (python3 is a test dependency).
json_value() { /usr/bin/python3 -c "import json, sys; j = json.load(open(sys.argv[1])); print($2)" "$1"; }

# Whether the training of the run folder RUN finished (run.json's status: best.pt is written at
# every better validation, so an interrupted run has one too).
run_finished() { [[ -f $1/run.json && $(json_value "$1/run.json" "j['status']") == finished ]]; }

# Whether the file OUTPUT exists and was written after every INPUT: OUTPUT INPUT...
fresh() {
  local output=$1 input
  shift
  [[ -f $output ]] || return 1
  for input in "$@"; do
    [[ $output -nt $input ]] || return 1
  done
}

# Trains the run folder RUN with craft train's ARGS on every core (the configs' compute.threads
# is for a shared machine), from the current folder: [--after DEP] RUN ARGS... A finished run is
# kept unless the run DEP it starts from finished after it. An interrupted run continues from
# its last.pt; one that stopped before its first checkpoint starts again.
train_run() {
  local dep=
  [[ $1 == --after ]] && { dep=$2; shift 2; }
  local run=$1
  shift
  if run_finished "$run"; then
    [[ -z $dep ]] || fresh "$run/run.json" "$dep/run.json" && return 0
    rm -rf "$run"
  fi
  if [[ -f $run/last.pt ]]; then
    "$craft" --threads "$(nproc)" train --resume --out "$run"
  else
    rm -rf "$run"
    "$craft" --threads "$(nproc)" train --out "$run" "$@"
  fi
}

# The label of a Fig. 3 policy stage (or of the scripted expert) in charts and tables.
fig3_label() {
  case $1 in
    scripted) echo scripted ;;
    act) echo ACT ;;
    cact_sa) echo "CACT(SA)" ;;
    cact_sa_ra) echo "CACT(SA+RA)" ;;
    *) echo "$name: unknown policy '$1' (expected scripted, act, cact_sa or cact_sa_ra)" >&2; exit 2 ;;
  esac
}

# Sets `duration`, the --max-duration of a Fig. 3 bundle's rollouts: POLICY TORQUE [SMOKE_S].
# Without the switch (ACT, CACT(SA)) the torque is never reset, so under insufficient torque the
# screw cannot come out: 15 s (the expert's whole task takes about 11 s) settles those rollouts
# at half the cost. SMOKE_S, when given, ends every rollout then.
fig3_duration() {
  duration=()
  if [[ -n ${3:-} ]]; then
    duration=(--max-duration "$3")
  elif [[ $2 == insufficient && ($1 == act || $1 == cact_sa) ]]; then
    duration=(--max-duration 15)
  fi
}

# The closed-loop columns of a rollout summary.json, named by perception_header: task success,
# recoveries (false alarms), the confirmed z's and the raw argmax's accuracy against the plant's
# truth, z's failure recall, the shares of the time of confirmed failure while the truth is not
# (false) and of truth failure not confirmed (missed), and the median failure onset to its
# confirmation (docs/closed-loop.md).
perception_header() {
  printf '%8s %12s %7s %7s %8s %7s %7s %9s' success "recov(false)" z_acc raw_acc fail_rec false \
    missed onset_p50
}
perception_columns() {
  /usr/bin/python3 - "$1" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
p = j["perception"]
def share(v): return "-" if v is None else "%.1f%%" % (100 * v)
onset = p["onset_to_confirmation"]["failure"]["p50_s"]
print("%7.0f%% %12s %7s %7s %8s %7s %7s %9s" % (
    100 * j["success_rate"], "%d (%d)" % (j["recoveries"], j["false_alarms"]),
    share(p["confirmed"]["accuracy"]), share(p["raw"]["accuracy"]),
    share(p["confirmed"]["classes"]["failure"]["recall"]), share(p["false_failure_share"]),
    share(p["missed_failure_share"]), "-" if onset is None else "%.2fs" % onset), end="")
PY
}
