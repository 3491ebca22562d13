"""scripts/unfastening_report.py and bench/unfastening_baseline.py on tiny episodes made here.

The report's fixture cycles are built so that every number is known by hand: 50 control steps
at 50 Hz, engagement at step 5, the spindle angle rising 10 deg per step from there (so half a
revolution ends at step 23, the first revolution at step 41), and hand-written states. The
baseline's cycles are synthetic torque at an uneven ~55 Hz: smooth for a detachable screw,
oscillating for a stripped drive.

    /usr/bin/python3 -m pytest tests/python/test_unfastening_report.py
"""
import importlib.util
import json
import math
import os
import subprocess
import sys

import h5py
import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
REPORT = os.path.join(ROOT, "scripts", "unfastening_report.py")
BASELINE = os.path.join(ROOT, "bench", "unfastening_baseline.py")


def load(path):
    """The script as a module, for its functions."""
    spec = importlib.util.spec_from_file_location(os.path.basename(path)[:-3], path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


report = load(REPORT)
baseline = load(BASELINE)


def run(script, *args):
    return subprocess.run([sys.executable, script, *map(str, args)], capture_output=True,
                          text=True, timeout=120)


def write_episode(path, t, qpos, tactile_t, torque, labels):
    """An episode file with the layout of examples/unfastening/convert.py's, labelled."""
    with h5py.File(path, "w") as f:
        f.attrs["control_rate_hz"] = 50.0
        f.attrs["tactile_rate_hz"] = 55.0
        f.attrs["labels_source"] = "test"
        obs = f.create_group("observations")
        obs["t"] = np.asarray(t, np.float64)
        obs["qpos"] = np.asarray(qpos, np.float32).reshape(-1, 1)
        obs["tactile"] = np.asarray(torque, np.float32).reshape(-1, 1, 1)
        obs["tactile_t"] = np.asarray(tactile_t, np.float64)
        f.create_group("labels")["affordance"] = np.asarray(labels, np.uint8)


def uneven_times(duration_s, seed, rate_hz=55.0, jitter_s=0.003):
    """Sample times at about rate_hz with a few ms of seeded jitter, as the tool's angle-
    triggered samples come."""
    rng = np.random.default_rng(seed)
    steps = 1.0 / rate_hz + rng.uniform(-jitter_s, jitter_s, int(duration_s * rate_hz) + 10)
    times = 0.003 + np.cumsum(steps)
    return times[times <= duration_s]


# ------------------------------------------------------------------------- the report

ENGAGE, STEPS = 5, 50
# name: (steps, outcome (0 never engaged), first step of each confirmed state)
CYCLES = {
    "fail_detect.hdf5": (STEPS, 2, {ENGAGE: 1, 12: 2}),   # called at 70 deg
    "fail_late.hdf5": (STEPS, 2, {7: 1, 30: 2}),          # called at 250 deg
    "fail_missed.hdf5": (STEPS, 2, {7: 1}),               # never called
    "success_clean.hdf5": (STEPS, 1, {7: 1}),
    "success_late_alarm.hdf5": (STEPS, 1, {7: 1, 45: 2}),  # a false alarm after the revolution
    "short.hdf5": (30, 1, {7: 1}),                        # turns 240 deg only
    "never.hdf5": (STEPS, 0, {}),                         # never engaged: not scored
}
EVAL = {"labels": ["no-contact", "success", "failure"],
        "confusion": [[10, 0, 0], [1, 20, 2], [0, 3, 30]], "accuracy": 60 / 66,
        "num_samples": 66, "model": "cwt_cnn"}


def cycle_arrays(steps, outcome, changes):
    """(t, angle rad, truth, states) of one fixture cycle. The angle is 10 deg per step from
    engagement; float32 rounds 2 pi and pi up, so the revolution ends exactly at step 41."""
    t = np.arange(steps) * 0.02
    angle = np.radians(10.0 * np.maximum(np.arange(steps) - ENGAGE, 0))
    truth = np.where(np.arange(steps) >= ENGAGE, outcome, 0)
    states = np.zeros(steps, int)
    for start, state in sorted(changes.items()):
        states[start:] = state
    return t, angle, truth, states


def steps_line(name, t, truth, states):
    p_failure = np.where(states == 2, 0.9, 0.05)
    probabilities = np.stack([0.05 * np.ones_like(p_failure), 0.95 - p_failure, p_failure], 1)
    return json.dumps({"name": name, "torque_condition": "", "t_s": t.tolist(),
                       "truth": truth.tolist(), "states": states.tolist(),
                       "probabilities": probabilities.tolist(), "first_complete_step": 3})


def make_out(root):
    """OUT/data/dataset1/test episodes and OUT/runs/dataset1/{cwt_cnn,baseline}/test, plus a
    model folder without a test run (ignored)."""
    data = root / "data" / "dataset1" / "test"
    data.mkdir(parents=True)
    runs = root / "runs" / "dataset1"
    lines = {"cwt_cnn": [], "baseline": []}
    for name, (steps, outcome, changes) in CYCLES.items():
        t, angle, truth, states = cycle_arrays(steps, outcome, changes)
        tactile_t = uneven_times(t[-1], seed=steps)
        torque = 2.0 + (np.sin(2 * np.pi * 8 * tactile_t) if outcome == 2 else 0.5 * tactile_t)
        write_episode(data / name, t, angle, tactile_t, torque, truth)
        lines["cwt_cnn"].append(steps_line(name, t, truth, states))
        lines["baseline"].append(steps_line(name, t, truth, np.zeros_like(states)))
    for model, model_lines in lines.items():
        folder = runs / model / "test"
        folder.mkdir(parents=True)
        (folder / "online_steps.jsonl").write_text("\n".join(model_lines) + "\n")
        (folder / "eval.json").write_text(json.dumps(dict(EVAL, model=model)))
    (runs / "cwt_cnn" / "config.json").write_text(json.dumps(
        {"signals": {"ra1_low_hz": 4.0, "ra1_high_hz": 12.0, "ra2_low_hz": 10.0,
                     "ra2_high_hz": 24.0}}))
    (runs / "seq_mlp").mkdir()  # trained but not evaluated: no row
    return root


@pytest.fixture(scope="module")
def reported(tmp_path_factory):
    out = make_out(tmp_path_factory.mktemp("unfastening"))
    result = run(REPORT, out)
    assert result.returncode == 0, result.stderr
    return out, result


def test_report_numbers(reported):
    out, _ = reported
    summary = json.loads((out / "unfastening.json").read_text())
    assert summary["data"] == "AAAipa/dataset_unfastening (Fraunhofer IPA), CC BY 4.0"
    assert summary["published"] == {"cycle_accuracy": 0.98, "within": "one revolution",
                                    "source": "Al Assadi et al. 2022"}
    models = summary["splits"]["dataset1"]
    assert list(models) == ["cwt_cnn", "baseline"]
    cnn = models["cwt_cnn"]
    assert {k: cnn[k] for k in ("cycles", "failure_cycles", "never_engaged",
                                "shorter_than_a_revolution", "missed")} == {
        "cycles": 6, "failure_cycles": 3, "never_engaged": 1, "shorter_than_a_revolution": 1,
        "missed": 1}
    # Half a revolution (step 23): only fail_detect is called; the first revolution (step 41,
    # short's last step 29): fail_late too; the end: success_late_alarm's false alarm too.
    assert cnn["half_revolution"] == {"cycle_accuracy": 4 / 6, "failure_recall": 1 / 3,
                                      "failure_precision": 1.0}
    assert cnn["first_revolution"] == {"cycle_accuracy": 5 / 6, "failure_recall": 2 / 3,
                                       "failure_precision": 1.0}
    assert cnn["end"] == {"cycle_accuracy": 4 / 6, "failure_recall": 2 / 3,
                          "failure_precision": 2 / 3}
    # Latencies 70, 250 and inf deg: p50 250, p90 between 250 and inf, so missed (null).
    assert cnn["latency_deg"]["p50"] == pytest.approx(250.0, abs=1e-4)
    assert cnn["latency_deg"]["p90"] is None
    assert cnn["latency_s"]["p50"] == pytest.approx(0.5, abs=1e-12)
    assert cnn["latency_s"]["p90"] is None
    assert cnn["step_accuracy"] == 60 / 66
    assert cnn["step_confusion"] == {"labels": EVAL["labels"], "counts": EVAL["confusion"]}
    never_called = models["baseline"]
    for point in ("half_revolution", "first_revolution", "end"):
        assert never_called[point] == {"cycle_accuracy": 0.5, "failure_recall": 0.0,
                                       "failure_precision": None}
    assert never_called["missed"] == 3
    assert never_called["latency_deg"] == {"p50": None, "p90": None}


def test_report_table_and_figure(reported):
    out, result = reported
    table = (out / "unfastening.md").read_text()
    cnn_row = ("| dataset1 | cwt_cnn | 6 (3) | 0.833 | 0.667 | 1.000 | 0.667 | 0.667 | "
               "250° (0.50 s) / missed | 0.909 |")
    assert cnn_row in table.splitlines()
    assert ("| dataset1 | baseline | 6 (3) | 0.500 | 0.000 | – | 0.500 | 0.500 | "
            "missed / missed | 0.909 |") in table.splitlines()
    assert "Published: cycle accuracy 0.98 within one revolution (Al Assadi et al. 2022)" in table
    assert cnn_row in result.stdout
    figure = out / "unfastening_dataset1.png"
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for path in ("unfastening.json", "unfastening.md", "unfastening_dataset1.png"):
        assert str(out / path) in result.stdout
    # The median-length cycle of each class: success_clean (30, 50, 50 steps), fail_late.
    shown = json.loads((out / "unfastening.json").read_text())["figure"]
    assert shown == {"path": "unfastening_dataset1.png", "split": "dataset1", "model": "cwt_cnn",
                     "success": "success_clean.hdf5", "failure": "fail_late.hdf5"}
    assert not [p for p in os.listdir(out) if p.startswith(".")]  # no temporaries left


def test_report_deterministic(reported):
    out, _ = reported
    names = ("unfastening.json", "unfastening.md", "unfastening_dataset1.png")
    before = {name: (out / name).read_bytes() for name in names}
    assert report.main([str(out)]) == 0
    assert {name: (out / name).read_bytes() for name in names} == before


def test_report_cycle_rules():
    angle = np.radians(10.0 * np.maximum(np.arange(50) - 5, 0)).astype(np.float32)
    truth = np.where(np.arange(50) >= 5, 2, 0)
    assert report.cycle_points(truth, angle.astype(np.float64)) == {
        "engagement": 5, "short": False, "first_revolution": 41, "half_revolution": 23,
        "end": 49}
    short = report.cycle_points(truth[:30], angle[:30].astype(np.float64))
    assert short["short"] and short["first_revolution"] == 29 and short["half_revolution"] == 23
    assert report.cycle_points(np.zeros(10, int), np.zeros(10)) is None
    assert report.percentile_linear([70.0, 250.0, math.inf], 50) == 250.0
    assert report.percentile_linear([70.0, 250.0, math.inf], 90) == math.inf
    assert report.percentile_linear([1.0, math.inf], 0) == 1.0
    assert report.percentile_linear([], 50) is None
    values = [3.0, 1.0, 7.5, 2.0]
    assert report.percentile_linear(values, 90) == float(np.percentile(values, 90))


def test_report_missing_file_exits_1(tmp_path):
    out = make_out(tmp_path)
    missing = out / "runs" / "dataset1" / "baseline" / "test" / "eval.json"
    missing.unlink()
    result = run(REPORT, out)
    assert result.returncode == 1
    assert result.stderr.startswith(f"unfastening_report.py: {missing}: expected ")
    assert "found no such file" in result.stderr
    missing.write_text(json.dumps(EVAL))
    episode = out / "data" / "dataset1" / "test" / "short.hdf5"
    episode.unlink()
    assert report.main([str(out)]) == 1
    assert report.main([str(out), "--splits", "dataset9"]) == 1
    assert not (out / "unfastening.json").exists()


def test_report_usage_error_exits_2():
    assert run(REPORT).returncode == 2


# ------------------------------------------------------------------------- the baseline

CONFIG = {"kind": "estimator",
          "signals": {"ra1_low_hz": 4.0, "ra1_high_hz": 12.0, "ra2_low_hz": 10.0,
                      "ra2_high_hz": 24.0, "frame_length_s": 0.1, "frame_hop_s": 0.0,
                      "num_frames": 4},
          "data": {"val_stride_s": 0.1},
          "online": {"ema_alpha": 0.3, "duration_ms": 60}}
HISTORY_S = 0.4


def synthetic_cycle(path, seed, failed, duration_s=3.0):
    """A cycle engaging at 0.8-1.2 s: before it a small smooth torque (no contact), then a ramp
    to 4-6 Nm that stays smooth for a detachable screw and oscillates at 7-11 Hz for a
    stripped one. Labels 0 before engagement, then the outcome."""
    rng = np.random.default_rng(seed)
    engage = rng.uniform(0.8, 1.2)
    tactile_t = uneven_times(duration_s, seed)
    after = np.clip(tactile_t - engage, 0, None)
    torque = 0.1 + 0.05 * np.sin(2 * np.pi * 0.3 * tactile_t)
    torque = torque + rng.uniform(4, 6) * np.minimum(after / 0.3, 1.0)
    if failed:
        torque += (after > 0) * 1.5 * np.sin(2 * np.pi * rng.uniform(7, 11) * after)
    t = np.arange(int(duration_s * 50)) / 50.0
    labels = np.where(t >= engage, 2 if failed else 1, 0)
    write_episode(path, t, np.radians(300.0) * t, tactile_t, torque, labels)


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory):
    root = tmp_path_factory.mktemp("baseline")
    for part, seeds in (("train", range(8)), ("test", range(100, 104))):
        (root / part).mkdir()
        for seed in seeds:
            synthetic_cycle(root / part / f"cycle_{seed:03d}.hdf5", seed, failed=seed % 2 == 1)
    (root / "config.json").write_text(json.dumps(CONFIG))
    return root


@pytest.fixture(scope="module")
def baseline_run(synthetic):
    out = synthetic / "out"
    result = run(BASELINE, "--train", synthetic / "train", "--test", synthetic / "test",
                 "--config", synthetic / "config.json", "--out", out)
    assert result.returncode == 0, result.stderr
    return out, result


def test_baseline_accuracy_and_eval(baseline_run, synthetic):
    out, result = baseline_run
    evaluation = json.loads((out / "eval.json").read_text())
    assert evaluation["accuracy"] > 0.9
    assert evaluation["model"] == "logistic_window_stats"
    assert evaluation["labels"] == ["no-contact", "success", "failure"]
    assert evaluation["num_episodes"] == 4
    assert evaluation["history_s"] == pytest.approx(HISTORY_S)
    assert evaluation["features"] == baseline.FEATURES and len(baseline.FEATURES) == 10
    assert evaluation["data_dir"] == str(synthetic / "test")
    assert np.asarray(evaluation["confusion"]).sum() == evaluation["num_samples"]
    assert result.stdout.count("\n") == 1 and "logistic_window_stats" in result.stdout


def test_baseline_steps_jsonl(baseline_run, synthetic):
    out, _ = baseline_run
    lines = (out / "online_steps.jsonl").read_text().splitlines()
    names = sorted(os.listdir(synthetic / "test"))
    assert [json.loads(line)["name"] for line in lines] == names
    for line in lines:
        episode = json.loads(line)
        assert set(episode) == {"name", "t_s", "truth", "states", "probabilities",
                                "first_complete_step", "torque_condition"}
        with h5py.File(synthetic / "test" / episode["name"], "r") as f:
            t, tactile_t = f["observations/t"][:], f["observations/tactile_t"][:]
            labels = f["labels/affordance"][:]
        assert episode["t_s"] == t.tolist() and episode["truth"] == labels.tolist()
        assert len(episode["states"]) == len(episode["probabilities"]) == len(t)
        p = np.asarray(episode["probabilities"])
        assert p.shape == (len(t), 3) and np.allclose(p.sum(1), 1.0)
        first = episode["first_complete_step"]
        assert first == int(np.nonzero(t - tactile_t[0] >= HISTORY_S)[0][0])
        assert episode["states"][:first] == [0] * first
        assert episode["states"] == baseline.online_filter(p, t, first, 0.3, 60.0)
        assert episode["torque_condition"] == ""


def test_baseline_deterministic(baseline_run, synthetic):
    out, _ = baseline_run
    again = synthetic / "again"
    result = run(BASELINE, "--train", synthetic / "train", "--test", synthetic / "test",
                 "--config", synthetic / "config.json", "--out", again)
    assert result.returncode == 0, result.stderr
    for name in ("eval.json", "online_steps.jsonl"):
        assert (again / name).read_bytes() == (out / name).read_bytes()
    assert sorted(os.listdir(again)) == ["eval.json", "online_steps.jsonl"]


def test_baseline_split_and_absent_class(synthetic, tmp_path, capsys):
    split = tmp_path / "split.json"
    split.write_text(json.dumps({"train": ["cycle_000.hdf5", "cycle_002.hdf5"],
                                 "val": ["cycle_001.hdf5"]}))
    out = tmp_path / "out"
    assert baseline.main(["--train", str(synthetic / "train"), "--test", str(synthetic / "test"),
                          "--config", str(synthetic / "config.json"), "--out", str(out),
                          "--split", str(split)]) == 0
    evaluation = json.loads((out / "eval.json").read_text())
    assert evaluation["train_episodes"] == 2
    assert evaluation["trained_classes"] == ["no-contact", "success"]
    for line in (out / "online_steps.jsonl").read_text().splitlines():
        assert max(p[2] for p in json.loads(line)["probabilities"]) < 1e-9
    capsys.readouterr()


def test_online_filter_by_hand():
    """alpha 0.5, 40 ms (two steps at 50 Hz), the filter fed from step 1."""
    p = [[0.9, 0.05, 0.05],  # before the first complete step: not fed
         [0.2, 0.7, 0.1], [0.1, 0.8, 0.1],      # success leads from t = 0.02
         [0.1, 0.1, 0.8],                       # smoothed (.125, .425, .45): failure leads
         [0.1, 0.8, 0.1], [0.0, 0.9, 0.1],      # success leads again from t = 0.08
         [0.0, 0.9, 0.1],                       # t = 0.12: 40 ms (39.99999 with rounding)
         [0.9, 0.05, 0.05], [0.9, 0.05, 0.05]]  # no-contact leads from 0.14: 20 ms only
    t = np.arange(len(p)) * 0.02
    assert baseline.online_filter(p, t, 1, 0.5, 40.0) == [0, 0, 0, 0, 0, 0, 1, 1, 1]
    # Without a duration the state is the leader of the smoothed probabilities at once.
    assert baseline.online_filter(p, t, 1, 0.5, 0.0) == [0, 1, 1, 2, 1, 1, 1, 0, 0]
    # alpha 1: no smoothing; the first fed step starts the candidate's clock.
    assert baseline.online_filter(p, t, 3, 1.0, 20.0) == [0, 0, 0, 0, 0, 1, 1, 1, 0]


def test_baseline_errors(synthetic, tmp_path, capsys):
    def fails(*args):
        code = baseline.main([str(a) for a in args])
        return code, capsys.readouterr().err

    train, test, config = synthetic / "train", synthetic / "test", synthetic / "config.json"
    empty = tmp_path / "empty"
    empty.mkdir()
    code, err = fails("--train", empty, "--test", test, "--config", config, "--out", tmp_path)
    assert code == 1 and err == (f"unfastening_baseline.py: {empty}: expected .hdf5 episode "
                                 "files, found none\n")
    no_signals = tmp_path / "policy.json"
    no_signals.write_text(json.dumps({"kind": "policy"}))
    code, err = fails("--train", train, "--test", test, "--config", no_signals, "--out", tmp_path)
    assert code == 1 and f"{no_signals}: expected an estimator config with a \"signals\"" in err
    missing = tmp_path / "nothing.json"
    code, err = fails("--train", train, "--test", test, "--config", missing, "--out", tmp_path)
    assert code == 1 and f"{missing}: expected an estimator config, found no such file" in err
    no_torque = tmp_path / "no_torque"
    no_torque.mkdir()
    with h5py.File(no_torque / "cycle.hdf5", "w") as f:
        f["observations/t"] = np.arange(10) / 50.0
        f["labels/affordance"] = np.zeros(10, np.uint8)
    code, err = fails("--train", train, "--test", no_torque, "--config", config, "--out", tmp_path)
    assert code == 1 and f"{no_torque / 'cycle.hdf5'}: expected a torque stream" in err
    assert not (tmp_path / "eval.json").exists()
    result = run(BASELINE, "--train", train)
    assert result.returncode == 2 and "required" in result.stderr
