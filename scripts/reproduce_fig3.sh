#!/usr/bin/env bash
# Reproduces the paper's Fig. 3 in the simulator with the recipe of docs/results.md's fourteenth
# run, on the plant of its tenth and thirteenth runs (a recess on the screw head, a firm grip for
# the right pads). Two demonstration sets: drive noise; the same plus a hold before the right
# arm's close. The CWT+CNN estimator on the second. CACT(SA) trained on the first and fine-tuned
# on the second, ACT trained on the second. CACT(SA+RA) trained on the second from scratch, with
# full-resolution crops of both wrist cameras and the estimator's filtered z as its input, then
# trained on at half the learning rate. One bundle per policy, temporal ensembling, rollouts
# under both torques. ACT and CACT(SA) have no hierarchical switch, so they are exported with
# --no-recovery; CACT(SA+RA) recovers. Writes OUT/fig3.png (the bar chart) and OUT/fig3.txt (the
# numbers).
#
# Usage: scripts/reproduce_fig3.sh OUT [--episodes N] [--rollouts N] [--seed S] [--size cpu|full]
#          [--steps N] [--finetune-steps N] [--polish-steps N]
#          [--set key=value]...       (goes to every policy config)
#          [--export-set key=value]...  (goes to every craft export: inference settings such as
#                                      policy.n_action_steps; existing bundles and rollouts in
#                                      OUT are kept, so use a new OUT)
#          [--sim-set key=value]...   (SimConfig overrides for generate and rollout; the first
#                                      replaces the defaults below)
# On 2 CPU cores (docs/results.md): 8000 steps take 50-55 min, the 2000-step fine-tune 16-24 min,
# the 3000-step polish 22 min, the rollouts with ensembling 4-7 min per 10; in all about 4 h.
# Full size is for a GPU.
set -euo pipefail
cd "$(dirname "$0")/.."
if [[ $# -lt 1 || $1 == -* ]]; then
  sed -n '2,23p' "$0" >&2
  exit 2
fi
out=$1
shift
episodes=100
rollouts=10
seed=100
size=cpu
steps=8000
finetune_steps=2000
polish_steps=3000
sets=()
export_sets=()
# The screw sits in a fixture: 1 mm of position jitter instead of the simulator's default 2 mm,
# because the bit seats within 1.5 mm and a CPU-sized policy sees the head at 64x80 pixels.
# DART-style perturbations of the approach and of the drive show the policies how to re-centre;
# the insufficient demonstrations retry after the torque reset, so that a policy resumed after
# a recovery knows what to do from the safe pose. The recess holds the bit in the seat, and the
# firm grip keeps a screw closed on off its axis in the fingers (docs/simulator.md).
sim_sets=(--set screw_jitter_mm=1.0 --set demo.perturbation_mm=2.0 --set demo.retry=true
  --set screw_recess=true --set firm_grip=true)
sim_default=1
while [[ $# -gt 0 ]]; do
  case $1 in
    --episodes) episodes=$2; shift 2 ;;
    --rollouts) rollouts=$2; shift 2 ;;
    --seed) seed=$2; shift 2 ;;
    --size) size=$2; shift 2 ;;
    --steps) steps=$2; shift 2 ;;
    --finetune-steps) finetune_steps=$2; shift 2 ;;
    --polish-steps) polish_steps=$2; shift 2 ;;
    --set) sets+=(--set "$2"); shift 2 ;;
    --export-set) export_sets+=(--set "$2"); shift 2 ;;
    --sim-set)
      if [[ $sim_default == 1 ]]; then sim_sets=(); sim_default=0; fi
      sim_sets+=(--set "$2"); shift 2 ;;
    *) echo "reproduce_fig3.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
case $size in
  cpu) suffix=_cpu ;;
  full) suffix= ;;
  *) echo "reproduce_fig3.sh: --size: expected cpu or full, found '$size'" >&2; exit 2 ;;
esac
craft=${CRAFT_BIN:-build/bin/craft}
export EGL_PLATFORM=surfaceless
mkdir -p "$out"

drive_sets=("${sim_sets[@]}" --set demo.drive_perturbation_mm=0.5)
[[ -f $out/data/dataset.json ]] ||
  "$craft" generate --out "$out/data" --episodes "$episodes" --seed 0 --workers "$(nproc)" \
    "${drive_sets[@]}"
[[ -f $out/data_hold/dataset.json ]] ||
  "$craft" generate --out "$out/data_hold" --episodes "$episodes" --seed 0 \
    --workers "$(nproc)" "${drive_sets[@]}" --set demo.grasp_settle_s=0.3
[[ -f $out/runs/estimator/best.pt ]] ||
  "$craft" train --config configs/estimator_cwt_cnn.json --data "$out/data_hold" \
    --out "$out/runs/estimator"

# One training at a time on every core: side by side, their intra-op threads oversubscribe
# the cores and each step took several times as long.
left_crop='"left_wrist":[0.25,0.25,0.7833,0.75]'
policy_sets=(--set policy.action_frame=relative --set "model.image_crops={$left_crop}")
# train VARIANT DATA RUN STEPS VALIDATIONS [craft train flags...]
train() {
  local variant=$1 data=$2 run=$3 n=$4 validations=$5
  shift 5
  [[ -f $run/best.pt ]] && return 0
  "$craft" --threads "$(nproc)" train --config "configs/$variant$suffix.json" --data "$data" \
    --out "$run" "${policy_sets[@]}" --set train.steps="$n" \
    --set train.eval_every=$(((n + validations - 1) / validations)) "${sets[@]}" "$@"
}
train cact_sa "$out/data" "$out/runs/cact_sa_drive" "$steps" 4
train cact_sa "$out/data_hold" "$out/runs/cact_sa" "$finetune_steps" 2 \
  --init "$out/runs/cact_sa_drive"
train act "$out/data_hold" "$out/runs/act" "$steps" 4
# CACT(SA+RA) learns from the z its bundle will feed it: the estimator's state after the same
# 400 ms filter as the export below, not the labels (docs/results.md, ninth run). The right
# wrist crop holds the head between the fingers before the close (eleventh run). After the
# first 8000 steps its closes still sat 7-12 mm off the axis (median 9.7 mm); the polish at
# half the learning rate brought the median to 7.2 mm (thirteenth and fourteenth runs).
right_crop='"right_wrist":[0.15,0.25,0.6833,0.75]'
sa_ra_sets=(--set "model.image_crops={$left_crop,$right_crop}"
  --set data.affordance_from=estimator --set data.estimator="$out/runs/estimator"
  --set 'data.estimator_online={"duration_ms":400}')
train cact_sa_ra "$out/data_hold" "$out/runs/cact_sa_ra_first" "$steps" 4 "${sa_ra_sets[@]}"
train cact_sa_ra "$out/data_hold" "$out/runs/cact_sa_ra" "$polish_steps" 2 "${sa_ra_sets[@]}" \
  --init "$out/runs/cact_sa_ra_first" --set train.lr=5e-5

chart=()
for variant in act cact_sa cact_sa_ra; do
  # The 400 ms duration filter keeps the estimator's brief failure blips during a good drive
  # from starting a recovery (docs/results.md, fifth run).
  case $variant in
    act) label=ACT export=(--no-recovery) ;;
    cact_sa) label="CACT(SA)" export=(--no-recovery) ;;
    cact_sa_ra) label="CACT(SA+RA)" export=(--set online.duration_ms=400) ;;
  esac
  # Without the switch the torque is never reset, so the screw cannot come out: 15 s (the
  # expert's whole task takes about 11 s) settles those rollouts at half the cost.
  limit=()
  [[ $variant != cact_sa_ra ]] && limit=(--max-duration 15)
  bundle=$out/bundles/$variant
  [[ -f $bundle/manifest.json ]] ||
    "$craft" export --estimator "$out/runs/estimator" --policy "$out/runs/$variant" \
      "${export[@]}" "${export_sets[@]}" --out "$bundle"
  for torque in sufficient insufficient; do
    dir=$out/rollouts/$variant/$torque
    duration=()
    [[ $torque == insufficient ]] && duration=("${limit[@]}")
    [[ -f $dir/summary.json ]] ||
      "$craft" rollout --bundle "$bundle" --torque "$torque" --rollouts "$rollouts" \
        --seed "$seed" --workers "$(nproc)" --out "$dir" "${sim_sets[@]}" "${duration[@]}"
    chart+=(--summary "$label=$dir/summary.json")
  done
done
"$craft" chart "${chart[@]}" --title "Fig. 3: task success in the simulator ($rollouts rollouts)" \
  --out "$out/fig3.png" | tee "$out/fig3.txt"
