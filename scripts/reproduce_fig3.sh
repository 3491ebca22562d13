#!/usr/bin/env bash
# Reproduces the paper's Fig. 3 in the simulator: trains ACT, CACT(SA) and CACT(SA+RA) on scripted
# demonstrations (with images), trains the CWT+CNN estimator on the same episodes, exports one
# bundle per policy and runs closed-loop rollouts under both torques. ACT and CACT(SA) have no
# hierarchical switch, so their bundles are exported with --no-recovery; CACT(SA+RA) recovers.
# Writes OUT/fig3.png (the bar chart) and OUT/fig3.txt (the numbers).
#
# Usage: scripts/reproduce_fig3.sh OUT [--episodes N] [--rollouts N] [--size cpu|full]
#          [--set key=value]...       (goes to every policy config)
#          [--export-set key=value]...  (goes to every craft export: inference settings such as
#                                      policy.n_action_steps or online.duration_ms; existing
#                                      bundles and rollouts in OUT are kept, so use a new OUT)
#          [--sim-set key=value]...   (SimConfig overrides for generate and rollout; the first
#                                      replaces the defaults below)
# The three CPU trainings of 3200 steps took 64 min (ACT) and 81 min (each CACT) side by side on
# 2 cores (docs/results.md); the configs' 4500 steps take about 40 % longer. Full size is for a GPU.
set -euo pipefail
cd "$(dirname "$0")/.."
if [[ $# -lt 1 || $1 == -* ]]; then
  sed -n '2,16p' "$0" >&2
  exit 2
fi
out=$1
shift
episodes=100
rollouts=10
size=cpu
sets=()
export_sets=()
# The screw sits in a fixture: 1 mm of position jitter instead of the simulator's default 2 mm,
# because the bit seats within 1.5 mm and a CPU-sized policy sees the head at 64x80 pixels.
# The demonstrations carry DART-style perturbations of the approach, so that the policies see how
# to re-centre, and the insufficient ones retry after the torque reset, so that a policy resumed
# after a recovery knows what to do from the safe pose (docs/results.md, "Learned policies").
sim_sets=(--set screw_jitter_mm=1.0 --set demo.perturbation_mm=2.0 --set demo.retry=true)
sim_default=1
while [[ $# -gt 0 ]]; do
  case $1 in
    --episodes) episodes=$2; shift 2 ;;
    --rollouts) rollouts=$2; shift 2 ;;
    --size) size=$2; shift 2 ;;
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

[[ -f $out/data/dataset.json ]] ||
  "$craft" generate --out "$out/data" --episodes "$episodes" --seed 0 --workers "$(nproc)" \
    "${sim_sets[@]}"
[[ -f $out/runs/estimator/best.pt ]] ||
  "$craft" train --config configs/estimator_cwt_cnn.json --data "$out/data" \
    --out "$out/runs/estimator"

# The three trainings run side by side, one intra-op thread each (compute.threads in the
# *_cpu configs): on 2 cores that beats running them one after another.
pids=()
for variant in act cact_sa cact_sa_ra; do
  run=$out/runs/$variant
  if [[ ! -f $run/best.pt ]]; then
    "$craft" train --config "configs/$variant$suffix.json" --data "$out/data" --out "$run" \
      "${sets[@]}" > "$out/train_$variant.log" 2>&1 &
    pids+=($!)
  fi
done
for pid in "${pids[@]}"; do wait "$pid"; done

chart=()
for variant in act cact_sa cact_sa_ra; do
  case $variant in
    act) label=ACT recovery=(--no-recovery) ;;
    cact_sa) label="CACT(SA)" recovery=(--no-recovery) ;;
    cact_sa_ra) label="CACT(SA+RA)" recovery=() ;;
  esac
  # Without the switch the torque is never reset, so the screw cannot come out: 15 s (the
  # expert's whole task takes about 11 s) settles those rollouts at half the cost.
  limit=()
  [[ ${#recovery[@]} -gt 0 ]] && limit=(--max-duration 15)
  run=$out/runs/$variant
  bundle=$out/bundles/$variant
  [[ -f $bundle/manifest.json ]] ||
    "$craft" export --estimator "$out/runs/estimator" --policy "$run" "${recovery[@]}" \
      "${export_sets[@]}" --out "$bundle"
  for torque in sufficient insufficient; do
    dir=$out/rollouts/$variant/$torque
    duration=()
    [[ $torque == insufficient ]] && duration=("${limit[@]}")
    [[ -f $dir/summary.json ]] ||
      "$craft" rollout --bundle "$bundle" --torque "$torque" --rollouts "$rollouts" --seed 100 \
        --workers "$(nproc)" --out "$dir" "${sim_sets[@]}" "${duration[@]}"
    chart+=(--summary "$label=$dir/summary.json")
  done
done
"$craft" chart "${chart[@]}" --title "Fig. 3: task success in the simulator ($rollouts rollouts)" \
  --out "$out/fig3.png" | tee "$out/fig3.txt"
