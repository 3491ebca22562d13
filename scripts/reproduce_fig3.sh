#!/usr/bin/env bash
# Reproduces the paper's Fig. 3 in the simulator with the recipe of docs/results.md's fourteenth
# to seventeenth runs, on the plant of its tenth and thirteenth runs (a recess on the screw head,
# a firm grip for the right pads). One demonstration set, with drive noise and a hold before the
# right arm's close; the CWT+CNN estimator trained on it. ACT trained from scratch in one stage
# with full-resolution crops of the global camera around the screw and of the left wrist camera
# (seventeenth run). CACT(SA+RA) trained in two stages (from scratch, then at half the learning
# rate) with crops of both wrist cameras and the estimator's filtered z as its input. CACT(SA)
# starts from CACT(SA+RA)'s weights without the z token (craft train --init-partial). One bundle
# per policy with a chunk queue of 25 whose next query runs in the background
# (policy.prefetch_steps 5), rollouts under both torques paced at 50 Hz (craft rollout
# --realtime). ACT and CACT(SA) have no hierarchical switch, so they are exported with
# --no-recovery; CACT(SA+RA) recovers.
# Writes OUT/fig3.png (the bar chart) and OUT/fig3.txt (the numbers).
#
# Usage: scripts/reproduce_fig3.sh OUT [--episodes N] [--rollouts N] [--seed S] [--size cpu|full]
#          [--act-steps N] [--steps N] [--polish-steps N] [--finetune-steps N]
#          [--set key=value]...       (goes to every policy config)
#          [--export-set key=value]...  (goes to every craft export in place of the chunk queue
#                                      above, e.g. policy.temporal_ensemble=true with
#                                      policy.n_action_steps=1; existing bundles and rollouts
#                                      in OUT are kept, so use a new OUT)
#          [--sim-set key=value]...   (SimConfig overrides for generate and rollout; the first
#                                      replaces the defaults below)
# --act-steps is ACT's one stage, --steps the first stage of CACT(SA+RA), --polish-steps its
# second, and --finetune-steps CACT(SA)'s training from CACT(SA+RA). On 2 CPU cores
# (docs/results.md): ACT's 12000 steps take 55 min, 8000 steps of CACT(SA+RA) 50-55 min, 3000
# steps 22 min, the paced rollouts 1-3 min per 10; in all about 3.5 h. Full size is for a GPU.
set -euo pipefail
cd "$(dirname "$0")/.."
if [[ $# -lt 1 || $1 == -* ]]; then
  sed -n '2,28p' "$0" >&2
  exit 2
fi
out=$1
shift
episodes=100
rollouts=10
seed=100
size=cpu
act_steps=12000
steps=8000
finetune_steps=3000
polish_steps=3000
sets=()
# A query of the CPU configs takes about 30 ms, longer than the 20 ms control period: the
# prefetch runs it beside the loop (docs/results.md, fifteenth run).
export_sets=(--set policy.temporal_ensemble=false --set policy.n_action_steps=25
  --set policy.prefetch_steps=5)
export_default=1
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
    --act-steps) act_steps=$2; shift 2 ;;
    --steps) steps=$2; shift 2 ;;
    --finetune-steps) finetune_steps=$2; shift 2 ;;
    --polish-steps) polish_steps=$2; shift 2 ;;
    --set) sets+=(--set "$2"); shift 2 ;;
    --export-set)
      if [[ $export_default == 1 ]]; then export_sets=(); export_default=0; fi
      export_sets+=(--set "$2"); shift 2 ;;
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

data_sets=("${sim_sets[@]}" --set demo.drive_perturbation_mm=0.5 --set demo.grasp_settle_s=0.3)
[[ -f $out/data/dataset.json ]] ||
  "$craft" generate --out "$out/data" --episodes "$episodes" --seed 0 --workers "$(nproc)" \
    "${data_sets[@]}"
[[ -f $out/runs/estimator/best.pt ]] ||
  "$craft" train --config configs/estimator_cwt_cnn.json --data "$out/data" \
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
# ACT has no tactile input: a native-resolution crop of the global camera around the screw, the
# tray and the close lets it see the screw come out (sixteenth run): at 64 x 80 for the whole
# frame the screw's 8 mm rise is about a pixel. Trained from scratch with it in one stage, ACT
# scored 45 / 50 where three stages (the crop only in the last) scored 31 / 50 (seventeenth run).
global_crop='"global":[0.1333,0.225,0.6667,0.725]'
train act "$out/data" "$out/runs/act" "$act_steps" 4 \
  --set "model.image_crops={$global_crop,$left_crop}"
# CACT(SA+RA) learns from the z its bundle will feed it: the estimator's state after the same
# 400 ms filter as the export below, not the labels (docs/results.md, ninth run). The right
# wrist crop holds the head between the fingers before the close (eleventh run). After the
# first 8000 steps its closes still sat 7-12 mm off the axis (median 9.7 mm); the polish at
# half the learning rate brought the median to 7.2 mm (thirteenth and fourteenth runs).
right_crop='"right_wrist":[0.15,0.25,0.6833,0.75]'
both_crops=(--set "model.image_crops={$left_crop,$right_crop}")
sa_ra_sets=("${both_crops[@]}" --set data.affordance_from=estimator
  --set data.estimator="$out/runs/estimator" --set 'data.estimator_online={"duration_ms":400}')
train cact_sa_ra "$out/data" "$out/runs/cact_sa_ra_first" "$steps" 4 "${sa_ra_sets[@]}"
train cact_sa_ra "$out/data" "$out/runs/cact_sa_ra" "$polish_steps" 2 "${sa_ra_sets[@]}" \
  --init "$out/runs/cact_sa_ra_first" --set train.lr=5e-5
# CACT(SA) is CACT(SA+RA) without the z token: its weights start from CACT(SA+RA)'s, the token's
# position row fresh (sixteenth run).
train cact_sa "$out/data" "$out/runs/cact_sa" "$finetune_steps" 2 "${both_crops[@]}" \
  --init "$out/runs/cact_sa_ra" --init-partial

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
        --seed "$seed" --workers "$(nproc)" --realtime --out "$dir" "${sim_sets[@]}" \
        "${duration[@]}"
    chart+=(--summary "$label=$dir/summary.json")
  done
done
"$craft" chart "${chart[@]}" --title "Fig. 3: task success in the simulator ($rollouts rollouts)" \
  --out "$out/fig3.png" | tee "$out/fig3.txt"
