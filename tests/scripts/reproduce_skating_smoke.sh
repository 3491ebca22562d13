#!/usr/bin/env bash
# scripts/reproduce_skating.sh at smoke size: both demonstration sets, both estimators, both
# bundles and every rollout condition run from configs/skating, the seat-loss demonstrations
# skate, and skating.txt has a row per bundle and condition.
# Usage: reproduce_skating_smoke.sh CRAFT_BIN
set -euo pipefail
craft=$1
repo=$(cd "$(dirname "$0")/../.." && pwd)
out=$(mktemp -d "${TMPDIR:-/tmp}/craft-skating-XXXXXX")
trap 'rm -rf "$out"' EXIT
CRAFT_BIN=$craft bash "$repo/scripts/reproduce_skating.sh" "$out" --episodes 8 --rollouts 1 \
  --epochs 1
/usr/bin/python3 - "$out" <<'PY'
import json, os, sys
out = sys.argv[1]
def load(path):
    with open(os.path.join(out, path)) as f:
        return json.load(f)
rows = open(os.path.join(out, "skating.txt")).read().splitlines()
assert len(rows) == 1 + 2 * 4, rows
for demos, probability in (("plain", 0.0), ("seat_losses", 0.3)):
    dataset = load(f"{demos}/data/dataset.json")
    assert dataset["config"]["seat_loss"]["probability"] == probability, dataset["config"]
    skated = [e["skating_s"] for e in dataset["episodes_detail"] if e["skating_s"] > 0.5]
    assert (len(skated) > 0) == (demos == "seat_losses"), (demos, skated)
    for plant in ("seat_losses_sufficient_on", "seat_losses_sufficient_off",
                  "seat_losses_insufficient_on", "plain_sufficient_on"):
        summary = load(f"{demos}/rollouts/{plant}/summary.json")
        assert "perception" in summary and len(summary["rollouts"]) == 1, summary.keys()
print("reproduce_skating smoke: both demonstration sets, bundles and rollouts from configs/skating")
PY
