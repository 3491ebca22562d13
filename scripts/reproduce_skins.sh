#!/usr/bin/env bash
# Reproduces docs/results.md's "Other skins" table in the simulator from configs/skins/:
#   sim_anyskin_1x5x3_400hz.json  an AnySkin-class pad: 1 x 5 three-axis magnetometers, 400 Hz
#   sim_xela_2x16x3_1khz.json     a Xela-class grid: 2 pads x 4 x 4 three-axis taxels, 1 kHz
#   estimator_<skin>_magnitude.json, estimator_<skin>_axes.json
#                                 the shipped CWT+CNN with RA from |B| or from each axis
# For each skin: demonstrations -> OUT/<skin>/data, both estimators -> OUT/<skin>/runs/*, their
# held-out evaluation, a bundle of the per-axis estimator with the scripted policy, and
# closed-loop rollouts under insufficient torque (the recovery must fire) -> OUT/<skin>/rollouts.
# Writes OUT/skins.txt: accuracy and failure recall per skin and features, and the closed loop.
#
# Usage: scripts/reproduce_skins.sh OUT [--episodes N] [--rollouts N] [--seed S]
# On 2 CPU cores the whole run takes about 3 minutes. Stages whose output exists in OUT are kept.
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
if [[ $# -lt 1 || $1 == -* ]]; then
  sed -n '2,13p' "$0" >&2
  exit 2
fi
out=$1
shift
episodes=100
rollouts=10
seed=7
while [[ $# -gt 0 ]]; do
  [[ $# -ge 2 ]] || { echo "reproduce_skins.sh: $1: expected a value" >&2; exit 2; }
  case $1 in
    --episodes) episodes=$2 ;;
    --rollouts) rollouts=$2 ;;
    --seed) seed=$2 ;;
    *) echo "reproduce_skins.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
  shift 2
done
craft=${CRAFT_BIN:-$repo/build/bin/craft}
[[ $craft == /* ]] || craft=$PWD/$craft
configs=$repo/configs/skins
mkdir -p "$out"
report=$out/skins.txt
tmp_report=$(mktemp "$out/.skins.XXXXXX")
trap 'rm -f "$tmp_report"' EXIT
printf '%-22s %-10s %9s %15s %16s\n' skin features accuracy failure_recall failure_latency >"$tmp_report"

# One JSON value of a file, by a Python expression on `j` (python3 is a test dependency).
json_value() { /usr/bin/python3 -c "import json, sys; j = json.load(open(sys.argv[1])); print($2)" "$1"; }

for skin in anyskin_1x5x3_400hz xela_2x16x3_1khz; do
  name=${skin%%_*}
  dir=$out/$skin
  if [[ ! -f $dir/data/dataset.json ]]; then
    "$craft" generate --config "$configs/sim_$skin.json" --out "$dir/data" --episodes "$episodes" \
      --seed "$seed" --workers 2 --no-images
  fi
  for features in magnitude axes; do
    run=$dir/runs/$features
    if [[ ! -f $run/eval.json ]]; then
      rm -rf "$run"
      "$craft" train --config "$configs/estimator_${name}_$features.json" --data "$dir/data" \
        --out "$run"
      "$craft" eval --run "$run"
    fi
    printf '%-22s %-10s %8.1f%% %14.1f%% %14.0fms\n' "$skin" "$features" \
      "$(json_value "$run/eval.json" "100 * j['accuracy']")" \
      "$(json_value "$run/eval.json" "100 * j['recall']['failure']")" \
      "$(json_value "$run/eval.json" "j['online']['failure_latency_ms']['median']")" \
      >>"$tmp_report"
  done
  [[ -d $dir/bundle ]] || "$craft" export --estimator "$dir/runs/axes" --out "$dir/bundle"
  if [[ ! -f $dir/rollouts/summary.json ]]; then
    "$craft" rollout --bundle "$dir/bundle" --config "$configs/sim_$skin.json" --torque insufficient \
      --rollouts "$rollouts" --seed "$seed" --workers 2 --out "$dir/rollouts"
  fi
  summary=$dir/rollouts/summary.json
  printf '  closed loop, insufficient torque, per-axis bundle: success %s, %s recoveries, z %.1f%% of the plant truth\n' \
    "$(json_value "$summary" "j['success_rate']")" "$(json_value "$summary" "j['recoveries']")" \
    "$(json_value "$summary" "100 * j['perception']['confirmed']['accuracy']")" >>"$tmp_report"
done
mv "$tmp_report" "$report"
cat "$report"
