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
#          [--epochs N]   (every estimator that many epochs: smoke runs)
# On 2 CPU cores the whole run takes about 3 minutes. Stages whose output exists in OUT are kept.
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
name=reproduce_skins.sh
usage() { sed -n '2,14p' "$0"; }
episodes=100
rollouts=10
seed=7
source "$repo/scripts/reproduce_common.sh"
parse_reproduce_args "$@"
configs=$repo/configs/skins
mkdir -p "$out"
report=$out/skins.txt
tmp_report=$(mktemp "$out/.skins.XXXXXX")
trap 'rm -f "$tmp_report"' EXIT
printf '%-22s %-10s %9s %15s %16s\n' skin features accuracy failure_recall failure_latency >"$tmp_report"

for skin in anyskin_1x5x3_400hz xela_2x16x3_1khz; do
  vendor=${skin%%_*}
  dir=$out/$skin
  if [[ ! -f $dir/data/dataset.json ]]; then
    "$craft" generate --config "$configs/sim_$skin.json" --out "$dir/data" --episodes "$episodes" \
      --seed "$seed" --workers 2 --no-images
  fi
  for features in magnitude axes; do
    run=$dir/runs/$features
    if [[ ! -f $run/eval.json ]]; then
      rm -rf "$run"
      "$craft" train --config "$configs/estimator_${vendor}_$features.json" --data "$dir/data" \
        --out "$run" \
        "${epoch_sets[@]}"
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
