#!/usr/bin/env bash
# scripts/reproduce_unfastening.sh at smoke size, on cycles in the data set's own format
# (tests/python/unfastening_fixture.py): conversion, craft label, both estimators from
# configs/unfastening, the baseline, and unfastening.json with every figure per split and model.
# Usage: reproduce_unfastening_smoke.sh CRAFT_BIN
set -euo pipefail
craft=$1
repo=$(cd "$(dirname "$0")/../.." && pwd)
out=$(mktemp -d "${TMPDIR:-/tmp}/craft-unfastening-XXXXXX")
trap 'rm -rf "$out"' EXIT
/usr/bin/python3 "$repo/tests/python/unfastening_fixture.py" "$out/cycles.tar.xz" --cycles 6 \
  --splits dataset1,dataset2 >/dev/null
CRAFT_BIN=$craft bash "$repo/scripts/reproduce_unfastening.sh" "$out/repro" \
  --source "$out/cycles.tar.xz" --splits dataset1,dataset2 --epochs 2
/usr/bin/python3 - "$out/repro" <<'PY'
import json, os, sys
out = sys.argv[1]
j = json.load(open(os.path.join(out, "unfastening.json")))
assert sorted(j["splits"]) == ["dataset1", "dataset2"], j["splits"].keys()
for split, models in j["splits"].items():
    assert sorted(models) == ["baseline", "cwt_cnn", "seq_mlp"], (split, models.keys())
    for model, m in models.items():
        assert m["cycles"] == 12 and m["failure_cycles"] == 6, (split, model, m)
        for point in ("first_revolution", "end"):
            assert 0.0 <= m[point]["cycle_accuracy"] <= 1.0, (split, model, m[point])
        assert set(m["latency_deg"]) == {"p50", "p90"} and set(m["latency_s"]) == {"p50", "p90"}
    # The estimator was scored on its validation part before the test part, separately.
    for model in ("cwt_cnn", "seq_mlp"):
        run = os.path.join(out, "runs", split, model)
        val = json.load(open(os.path.join(run, "val", "eval.json")))
        test = json.load(open(os.path.join(run, "test", "eval.json")))
        assert test["data_dir"].endswith(os.path.join(split, "test")), test["data_dir"]
        assert val["num_episodes"] < 12 and test["num_episodes"] == 12, (val, test)
assert os.path.exists(os.path.join(out, "unfastening_dataset1.png"))
assert "0.98" in open(os.path.join(out, "unfastening.md")).read()
print("reproduce_unfastening smoke: two splits, three models, unfastening.json and the figure")
PY
