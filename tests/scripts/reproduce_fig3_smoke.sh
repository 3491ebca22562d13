#!/usr/bin/env bash
# scripts/reproduce_fig3.sh at smoke size: every stage of the Fig. 3 recipe runs from its file in
# configs/fig3 (a few demonstrations, two steps of two samples per policy stage, one unpaced
# rollout per cell), and the run folders show that each stage trained the config it names; the
# demonstrations are those of --demonstrations (the seat-loss recipe). Then
# scripts/reproduce_fig3_perception.sh on the same folder scores two of its policies with both
# estimators, and a rerun after two interrupted stages resumes the one that has a checkpoint,
# starts the other again, and exports and rolls out both anew.
# Usage: reproduce_fig3_smoke.sh CRAFT_BIN
set -euo pipefail
craft=$1
repo=$(cd "$(dirname "$0")/../.." && pwd)
out=$(mktemp -d "${TMPDIR:-/tmp}/craft-fig3-XXXXXX")
trap 'rm -rf "$out"' EXIT
fig3() {
  CRAFT_BIN=$craft bash "$repo/scripts/reproduce_fig3.sh" "$out" --episodes 6 --rollouts 1 \
    --steps 2 --max-duration 2 --pace unpaced --set train.batch_size=2 \
    --set data.max_val_samples=4 --estimator-set train.epochs=1 \
    --estimator-set data.windows_per_class=16 \
    --demonstrations "$repo/configs/fig3/demonstrations_seat_losses.json"
}
fig3
CRAFT_BIN=$craft bash "$repo/scripts/reproduce_fig3_perception.sh" "$out" --rollouts 1 \
  --max-duration 2 --pace unpaced --policies scripted,cact_sa_ra
# Interrupted: cact_sa after its first checkpoint (it resumes in its folder), act before its
# first (it starts again in a new folder); each then gets a new bundle and new rollouts.
(cd "$out" && rm -rf runs/cact_sa &&
  "$craft" -q train --config configs/fig3/cact_sa.json --data data --out runs/cact_sa \
    --set train.steps=2 --set train.eval_every=2 --set train.batch_size=2 \
    --set data.max_val_samples=4 --stop-after 1)
touch "$out/runs/cact_sa/marker" "$out/runs/act/marker"
rm "$out/runs/act/last.pt" "$out/runs/act/best.pt"
/usr/bin/python3 - "$out/runs/act/run.json" <<'PY'
import json, sys
run = json.load(open(sys.argv[1]))
run["status"] = "running"
json.dump(run, open(sys.argv[1], "w"))
PY
fig3
[[ -f $out/runs/cact_sa/marker && ! -e $out/runs/act/marker ]] ||
  { echo "the rerun did not resume cact_sa and restart act" >&2; exit 1; }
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
for stage in ("act", "cact_sa"):
    run = load(f"runs/{stage}/run.json")
    assert run["status"] == "finished" and run["steps"] == 2, (stage, run)
    trained = os.path.getmtime(os.path.join(out, f"runs/{stage}/run.json"))
    exported = os.path.getmtime(os.path.join(out, f"bundles/{stage}/manifest.json"))
    rolled = os.path.getmtime(os.path.join(out, f"rollouts/{stage}/sufficient/summary.json"))
    assert trained < exported < rolled, (stage, trained, exported, rolled)
manifest = load("bundles/cact_sa_ra/manifest.json")
assert manifest["mode_switch"]["recovery_enabled"] is True, manifest["mode_switch"]
assert load("bundles/act/manifest.json")["mode_switch"]["recovery_enabled"] is False
for variant in ("act", "cact_sa", "cact_sa_ra"):
    for torque in ("sufficient", "insufficient"):
        summary = load(f"rollouts/{variant}/{torque}/summary.json")
        assert "success_rate" in summary, summary.keys()
assert load("data_plain/dataset.json")["config"]["seat_loss"]["probability"] == 0.0
assert os.path.getsize(os.path.join(out, "perception.png")) > 1000, "perception.png is missing"
rows = open(os.path.join(out, "perception.txt")).read().splitlines()
assert len(rows) == 1 + 2 * 2 * 2, rows
assert [r.split()[1] for r in rows[1:5]] == ["demonstrations_seat_losses"] * 2 + ["demonstrations"] * 2, rows
for policy in ("scripted", "cact_sa_ra"):
    for estimator in ("estimator", "estimator_plain"):
        bundle = load(f"perception/bundles/{policy}-{estimator}/manifest.json")
        assert bundle["models"]["estimator"]["checkpoint"] == f"runs/{estimator}/best.pt", bundle
        for torque in ("sufficient", "insufficient"):
            summary = load(f"perception/rollouts/{policy}-{estimator}/{torque}/summary.json")
            assert summary["torque"] == torque and "perception" in summary, summary.keys()
print("reproduce_fig3 smoke: every stage ran from configs/fig3, and the perception scores")
PY
