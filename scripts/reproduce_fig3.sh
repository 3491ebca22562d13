#!/usr/bin/env bash
# Reproduces the paper's Fig. 3 in the simulator from the recipe in configs/fig3/ (its files
# say what each stage is and which run of docs/lab-notebook.md it comes from):
#   demonstrations.json   the plant and the scripted demonstrations     -> OUT/data
#   estimator.json        the CWT+CNN affordance estimator               -> OUT/runs/estimator
#   act.json              ACT, one stage                                 -> OUT/runs/act
#   cact_sa_ra_first.json CACT(SA+RA), first stage                       -> OUT/runs/cact_sa_ra_first
#   cact_sa_ra.json       CACT(SA+RA), second stage (init from the first) -> OUT/runs/cact_sa_ra
#   cact_sa.json          CACT(SA) (init from CACT(SA+RA), partial)      -> OUT/runs/cact_sa
#   export_*.json         one bundle per policy                          -> OUT/bundles/*
#   rollouts.json         the plant of the rollouts, paced at 50 Hz      -> OUT/rollouts/*/*
# The config paths inside (runs/estimator, runs/cact_sa_ra ...) are relative to OUT: the stages
# run there, so `cd OUT && craft train --config configs/fig3/act.json --data data --out runs/act`
# is the whole recipe of a policy. Writes OUT/fig3.png (the chart) and OUT/fig3.txt (the numbers).
#
# Usage: scripts/reproduce_fig3.sh OUT [--episodes N] [--rollouts N] [--seed S] [--steps N]
#          [--max-duration S] [--pace realtime|unpaced] [--demonstrations FILE]
#          [--set key=value]...            (every policy stage)
#          [--estimator-set key=value]...  (the estimator)
#          [--export-set key=value]...     (every bundle)
#          [--sim-set key=value]...        (the demonstrations and the rollouts)
# --demonstrations replaces demonstrations.json (configs/fig3/demonstrations_seat_losses.json adds
# the expert's seat losses, docs/simulator.md).
# --steps trains every policy stage that many steps and --max-duration ends every rollout after
# S seconds, and --pace unpaced runs the rollouts as fast as they go instead of at the control
# rate (smoke runs); the configs' own counts, the rollouts' full length and their pace are the
# published ones. On 2 CPU cores the whole chain takes about 3.5 h; full size is for a GPU.
# A rerun continues where the last one stopped: a stage whose output is newer than its inputs
# is kept, and an interrupted training continues from its last checkpoint.
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
name=reproduce_fig3.sh
source "$repo/scripts/reproduce_common.sh"  # json_value, train_run, fresh, fig3_label, fig3_duration, set_pace
if [[ $# -lt 1 || $1 == -* ]]; then
  sed -n '2,29p' "$0" >&2
  exit 2
fi
out=$1
shift
episodes=100
rollouts=10
seed=100
steps=
max_duration=
pace=--realtime
demonstrations=
sets=()
estimator_sets=()
export_sets=()
sim_sets=()
while [[ $# -gt 0 ]]; do
  [[ $# -ge 2 ]] || { echo "$name: $1: expected a value" >&2; exit 2; }
  case $1 in
    --episodes) episodes=$2 ;;
    --rollouts) rollouts=$2 ;;
    --seed) seed=$2 ;;
    --steps) steps=$2 ;;
    --max-duration) max_duration=$2 ;;
    --pace) set_pace "$2" ;;
    --demonstrations) demonstrations=$2 ;;
    --set) sets+=(--set "$2") ;;
    --estimator-set) estimator_sets+=(--set "$2") ;;
    --export-set) export_sets+=(--set "$2") ;;
    --sim-set) sim_sets+=(--set "$2") ;;
    *) echo "$name: unknown argument '$1'" >&2; exit 2 ;;
  esac
  shift 2
done
craft=${CRAFT_BIN:-$repo/build/bin/craft}
[[ $craft == /* ]] || craft=$PWD/$craft
[[ -x $craft ]] || { echo "$name: $craft: expected the craft program (scripts/build.sh)" >&2; exit 1; }
configs=$repo/configs/fig3
demonstrations=${demonstrations:-$configs/demonstrations.json}
[[ $demonstrations == /* ]] || demonstrations=$PWD/$demonstrations
[[ -f $demonstrations ]] || { echo "$name: --demonstrations $demonstrations: no such file" >&2; exit 2; }
export EGL_PLATFORM=surfaceless
mkdir -p "$out"
cd "$out"
ln -sfn "$repo/configs" configs  # so that the configs' commands run as written inside OUT

# A kept OUT/data must come from a demonstrations file with the same contents (a copy in
# another checkout is the same recipe).
if [[ -f data/dataset.json ]]; then
  made_from=$(json_value data/dataset.json "j['config_source']")
  [[ -f $made_from ]] && cmp -s "$made_from" "$demonstrations" || {
    echo "$name: $out/data: made from $made_from, expected the contents of --demonstrations $demonstrations; use another OUT" >&2
    exit 1
  }
fi
[[ -f data/dataset.json ]] ||
  "$craft" generate --config "$demonstrations" --out data --episodes "$episodes" \
    --seed 0 --workers "$(nproc)" "${sim_sets[@]}"
train_run runs/estimator --config "$configs/estimator.json" --data data "${estimator_sets[@]}"

# One training at a time on every core: side by side, their intra-op threads oversubscribe the
# cores and each step took several times as long. STAGE [DEP]: DEP is the run it starts from
# (its z or its weights), so a retrained DEP retrains STAGE.
train() {
  local smoke=() after=()
  [[ -n $steps ]] && smoke=(--set train.steps="$steps" --set train.eval_every="$steps")
  [[ -n ${2:-} ]] && after=(--after "runs/$2")
  train_run "${after[@]}" "runs/$1" --config "$configs/$1.json" --data data "${smoke[@]}" \
    "${sets[@]}"
}
train act
train cact_sa_ra_first estimator
train cact_sa_ra cact_sa_ra_first
train cact_sa cact_sa_ra

chart=()
for variant in act cact_sa cact_sa_ra; do
  label=$(fig3_label "$variant")
  bundle=bundles/$variant
  fresh "$bundle/manifest.json" runs/estimator/run.json "runs/$variant/run.json" || {
    rm -rf "$bundle"
    "$craft" export --config "$configs/export_$variant.json" --estimator runs/estimator \
      --policy "runs/$variant" "${export_sets[@]}" --out "$bundle"
  }
  for torque in sufficient insufficient; do
    dir=rollouts/$variant/$torque
    fig3_duration "$variant" "$torque" "$max_duration"
    fresh "$dir/summary.json" "$bundle/manifest.json" || {
      rm -rf "$dir"
      "$craft" rollout --config "$configs/rollouts.json" --bundle "$bundle" --torque "$torque" \
        --rollouts "$rollouts" --seed "$seed" --workers "$(nproc)" ${pace:+"$pace"} --out "$dir" \
        "${sim_sets[@]}" "${duration[@]}"
    }
    chart+=(--summary "$label=$dir/summary.json")
  done
done
"$craft" chart "${chart[@]}" --title "Fig. 3: task success in the simulator ($rollouts rollouts)" \
  --out fig3.png | tee fig3.txt
