#!/usr/bin/env bash
# scripts/reproduce_fig3.sh at smoke size: every stage of the Fig. 3 recipe runs from its file in
# configs/fig3 (a few demonstrations, two steps per policy stage, one rollout per cell), and the
# run folders show that each stage trained the config it names; the demonstrations are those of
# --demonstrations (the seat-loss recipe).
# Usage: reproduce_fig3_smoke.sh CRAFT_BIN
set -euo pipefail
craft=$1
repo=$(cd "$(dirname "$0")/../.." && pwd)
out=$(mktemp -d "${TMPDIR:-/tmp}/craft-fig3-XXXXXX")
trap 'rm -rf "$out"' EXIT
CRAFT_BIN=$craft bash "$repo/scripts/reproduce_fig3.sh" "$out" --episodes 6 --rollouts 1 \
  --steps 2 --max-duration 4 --set data.max_val_samples=16 --estimator-set train.epochs=1 \
  --estimator-set data.windows_per_class=16 \
  --demonstrations "$repo/configs/fig3/demonstrations_seat_losses.json"
/usr/bin/python3 - "$out" <<'PY'
import json, os, sys
out = sys.argv[1]
def load(path):
    with open(os.path.join(out, path)) as f:
        return json.load(f)
assert os.path.getsize(os.path.join(out, "fig3.png")) > 1000, "fig3.png is missing or empty"
table = open(os.path.join(out, "fig3.txt")).read()
for label in ("ACT", "CACT(SA)", "CACT(SA+RA)"):
    assert label in table, f"fig3.txt lacks {label}: {table}"
assert load("data/dataset.json")["config"]["seat_loss"]["probability"] == 0.3
act = load("runs/act/config.json")
assert act["policy"]["action_frame"] == "relative", act["policy"]
assert sorted(act["model"]["image_crops"]) == ["global", "left_wrist"], act["model"]
sa_ra = load("runs/cact_sa_ra/config.json")
assert sa_ra["data"]["affordance_from"] == "estimator", sa_ra["data"]
init = load("runs/cact_sa_ra/run.json")["init_from"]
assert init["checkpoint"].endswith("runs/cact_sa_ra_first/last.pt"), init
init = load("runs/cact_sa/run.json")["init_from"]
assert init["partial"] and init["checkpoint"].endswith("runs/cact_sa_ra/last.pt"), init
manifest = load("bundles/cact_sa_ra/manifest.json")
assert manifest["mode_switch"]["recovery_enabled"] is True, manifest["mode_switch"]
assert load("bundles/act/manifest.json")["mode_switch"]["recovery_enabled"] is False
for variant in ("act", "cact_sa", "cact_sa_ra"):
    for torque in ("sufficient", "insufficient"):
        summary = load(f"rollouts/{variant}/{torque}/summary.json")
        assert "success_rate" in summary, summary.keys()
print("reproduce_fig3 smoke: every stage ran from configs/fig3")
PY
