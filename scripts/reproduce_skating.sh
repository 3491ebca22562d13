#!/usr/bin/env bash
# Reproduces docs/results.md's "The skating bit" table: how the CWT+CNN estimator sees a bit
# that skates on the head (docs/simulator.md, "Labels"), before and after the demonstrations
# contain such seat losses. From configs/skating/:
#   sim_demonstrations.json  the default plant; the expert loses the seat in 30 % of episodes
#   sim_rollouts.json        the default plant; the scripted policy loses it in every rollout
# For each demonstration set, plain (configs/sim_unscrew.json) and seat_losses: demonstrations
# -> OUT/<set>/data, the estimator of configs/estimator_cwt_cnn.json -> OUT/<set>/estimator and
# its held-out evaluation, a bundle with the scripted policy -> OUT/<set>/bundle, and closed-loop
# rollouts on the same seeds -> OUT/<set>/rollouts/<plant>_<torque>_<recovery>: with seat losses
# under both torques, and without them under sufficient torque.
# Writes OUT/skating.txt: per bundle and condition, task success, recoveries (false alarms), the
# confirmed z's and the raw argmax's accuracy and z's failure recall against the plant's truth,
# the shares of time of confirmed failure while the truth is not (false) and of truth failure not
# confirmed (missed), and the median failure onset to confirmation.
#
# Usage: scripts/reproduce_skating.sh OUT [--episodes N] [--rollouts N] [--seed S]
#          [--epochs N]   (every estimator that many epochs: smoke runs)
# On 2 CPU cores the whole run takes about 7 minutes. Stages whose output exists in OUT are kept.
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
name=reproduce_skating.sh
usage() { sed -n '2,19p' "$0"; }
episodes=100
rollouts=10
seed=300
source "$repo/scripts/reproduce_common.sh"
parse_reproduce_args "$@"
configs=$repo/configs
export EGL_PLATFORM=surfaceless
mkdir -p "$out"
report=$out/skating.txt
tmp_report=$(mktemp "$out/.skating.XXXXXX")
trap 'rm -f "$tmp_report"' EXIT
printf '%-12s %-12s %-13s %-9s %s\n' demos plant torque recovery "$(perception_header)" \
  >"$tmp_report"

for demos in plain seat_losses; do
  dir=$out/$demos
  sim=$configs/sim_unscrew.json
  [[ $demos == plain ]] || sim=$configs/skating/sim_demonstrations.json
  if [[ ! -f $dir/data/dataset.json ]]; then
    "$craft" generate --config "$sim" --out "$dir/data" --episodes "$episodes" --seed 0 \
      --workers 2 --no-images
  fi
  if [[ ! -f $dir/estimator/eval.json ]]; then
    rm -rf "$dir/estimator"
    "$craft" train --config "$configs/estimator_cwt_cnn.json" --data "$dir/data" --out "$dir/estimator" \
      "${epoch_sets[@]}"
    "$craft" eval --run "$dir/estimator"
  fi
  [[ -d $dir/bundle ]] || "$craft" export --estimator "$dir/estimator" --out "$dir/bundle"
  for condition in seat_losses:sufficient:on seat_losses:sufficient:off \
    seat_losses:insufficient:on plain:sufficient:on; do
    IFS=: read -r plant torque recovery <<<"$condition"
    rollout_dir=$dir/rollouts/${plant}_${torque}_$recovery
    plant_config=$configs/sim_unscrew.json
    [[ $plant == plain ]] || plant_config=$configs/skating/sim_rollouts.json
    flags=()
    [[ $recovery == on ]] || flags+=(--no-recovery)
    if [[ ! -f $rollout_dir/summary.json ]]; then
      "$craft" rollout --bundle "$dir/bundle" --config "$plant_config" --torque "$torque" \
        --rollouts "$rollouts" --seed "$seed" --workers 2 --no-timeline --out "$rollout_dir" \
        "${flags[@]}"
    fi
    row=$(perception_columns "$rollout_dir/summary.json")
    printf '%-12s %-12s %-13s %-9s %s\n' "$demos" "$plant" "$torque" "$recovery" "$row" \
      >>"$tmp_report"
  done
done
mv "$tmp_report" "$report"
cat "$report"
