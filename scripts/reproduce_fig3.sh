#!/usr/bin/env bash
# Reproduces the paper's Fig. 3 in the simulator: trains ACT, CACT(SA) and CACT(SA+RA) on scripted
# demonstrations (with images), trains the CWT+CNN estimator on the same episodes, exports one
# bundle per policy and runs closed-loop rollouts under both torques. ACT and CACT(SA) have no
# hierarchical switch, so their bundles are exported with --no-recovery; CACT(SA+RA) recovers.
# Writes OUT/fig3.png (the bar chart) and OUT/fig3.txt (the numbers).
#
# Usage: scripts/reproduce_fig3.sh OUT [--episodes N] [--rollouts N] [--size cpu|full]
#                                      [--set key=value]...   (--set goes to every policy config)
# The CPU configs train in about 2 h each on 2 cores; the full-size ones are for a GPU.
set -euo pipefail
cd "$(dirname "$0")/.."
if [[ $# -lt 1 || $1 == -* ]]; then
  sed -n '2,11p' "$0" >&2
  exit 2
fi
out=$1
shift
episodes=50
rollouts=10
size=cpu
sets=()
while [[ $# -gt 0 ]]; do
  case $1 in
    --episodes) episodes=$2; shift 2 ;;
    --rollouts) rollouts=$2; shift 2 ;;
    --size) size=$2; shift 2 ;;
    --set) sets+=(--set "$2"); shift 2 ;;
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
  "$craft" generate --out "$out/data" --episodes "$episodes" --seed 0 --workers "$(nproc)"
[[ -f $out/runs/estimator/best.pt ]] ||
  "$craft" train --config configs/estimator_cwt_cnn.json --data "$out/data" \
    --out "$out/runs/estimator"

chart=()
for variant in act cact_sa cact_sa_ra; do
  case $variant in
    act) label=ACT recovery=(--no-recovery) ;;
    cact_sa) label="CACT(SA)" recovery=(--no-recovery) ;;
    cact_sa_ra) label="CACT(SA+RA)" recovery=() ;;
  esac
  run=$out/runs/$variant
  [[ -f $run/best.pt ]] ||
    "$craft" train --config "configs/$variant$suffix.json" --data "$out/data" --out "$run" \
      "${sets[@]}"
  bundle=$out/bundles/$variant
  [[ -f $bundle/manifest.json ]] ||
    "$craft" export --estimator "$out/runs/estimator" --policy "$run" "${recovery[@]}" \
      --out "$bundle"
  for torque in sufficient insufficient; do
    dir=$out/rollouts/$variant/$torque
    [[ -f $dir/summary.json ]] ||
      "$craft" rollout --bundle "$bundle" --torque "$torque" --rollouts "$rollouts" --seed 100 \
        --workers "$(nproc)" --out "$dir"
    chart+=(--summary "$label=$dir/summary.json")
  done
done
"$craft" chart "${chart[@]}" --title "Fig. 3: task success in the simulator ($rollouts rollouts)" \
  --out "$out/fig3.png" | tee "$out/fig3.txt"
