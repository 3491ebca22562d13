"""The Python examples run as a user runs them, on the conftest's bundles."""
import os
import subprocess
import sys

import matplotlib.image
import pytest

from conftest import CLI, run

EXAMPLES = os.path.join(os.environ.get("CRAFT_SOURCE_DIR", "."), "examples", "python")


def example(*args):
    r = subprocess.run([sys.executable, os.path.join(EXAMPLES, args[0]), *map(str, args[1:])],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    return r.stdout


@pytest.mark.parametrize("kind", ["external", "act"])
def test_replay_plots_z_and_the_mode(bundles, dataset, tmp_path, kind):
    out = tmp_path / "replay.png"
    printed = example("replay.py", bundles[kind], dataset / "episode_1.hdf5", "--out", out)
    assert "120 steps" in printed and "wrote" in printed
    image = matplotlib.image.imread(out)
    assert image.shape[0] > 400 and image.shape[1] > 800


def test_robot_loop_runs_at_the_control_rate(bundles):
    printed = example("robot_loop.py", bundles["act"], "--seconds", "1")
    assert printed.startswith("50 steps at 50 Hz"), printed


def test_replay_names_a_missing_bundle(tmp_path, dataset):
    r = subprocess.run([sys.executable, os.path.join(EXAMPLES, "replay.py"), tmp_path / "none",
                        dataset / "episode_1.hdf5"], capture_output=True, text=True)
    assert r.returncode == 1 and "none" in r.stderr


def test_the_onnx_example_reproduces_a_runtime_step_from_a_recorded_episode(bundles, dataset,
                                                                             tmp_path):
    root = bundles["act"].parent
    bundle = tmp_path / "onnx"
    run(CLI, "export", "--estimator", root / "estimator", "--policy", root / "policy", "--onnx",
        "--set", "policy.n_action_steps=1", "--set", "policy.temporal_ensemble=false",
        "--out", bundle)
    script = os.path.join(os.path.dirname(EXAMPLES), "onnx", "step_from_episode.py")
    for step in ("60", "119"):
        r = subprocess.run([sys.executable, script, bundle, dataset / "episode_1.hdf5", "--step",
                            step], capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stdout + r.stderr
        assert r.stdout.startswith(f"step {step}: ONNX action vs the runtime's"), r.stdout
    # A bundle that queues several actions per chunk is refused with what to export instead.
    r = subprocess.run([sys.executable, script, bundles["act"], dataset / "episode_1.hdf5"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 1 and "expected a bundle exported with --onnx" in r.stderr
