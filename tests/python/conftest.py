"""Fixtures of the craft package's tests (run by ctest: tests/python/CMakeLists.txt).

ctest sets CRAFT_CLI and CRAFT_REPLAY to the built programs and PYTHONPATH to build/python. The
episodes are synthetic and written with craft.write_episode; the bundles are trained and exported
here by the `craft` CLI at toy size.
"""
import json
import os
import subprocess

import numpy as np
import pytest

import craft

CLI = os.environ.get("CRAFT_CLI", "craft")
REPLAY = os.environ.get("CRAFT_REPLAY", "craft_runtime_replay")

ESTIMATOR_CONFIG = {
    "kind": "estimator",
    "model": {"type": "cwt_cnn", "channels": [32, 64, 128, 128], "stem_stride": 2,
              "dropout": 0.2},
    "signals": {"ra1_low_hz": 5.0, "ra1_high_hz": 150.0, "ra2_low_hz": 20.0,
                "ra2_high_hz": 200.0, "num_scales": 32, "image_height": 32, "image_width": 16,
                "frame_length_s": 0.256, "frame_hop_s": 0.064, "num_frames": 4,
                "cwt_window_s": 1.024, "aggregation": "mean"},
    # The episodes' no-contact third ends inside the 1.3 s input history.
    "data": {"val_fraction": 0.2, "seed": 0, "windows_per_class": 64, "val_stride_s": 0.2,
             "classes": ["success", "failure"]},
    "train": {"epochs": 3, "batch_size": 64, "lr": 0.001, "weight_decay": 0.0001,
              "schedule": "cosine", "warmup_steps": 0, "log_every": 20, "seed": 0},
    "compute": {"threads": 1, "device": "cpu"},
    "online": {"ema_alpha": 0.3, "duration_ms": 120},
}

POLICY_CONFIG = {
    "kind": "policy",
    "model": {"type": "act", "cameras": ["global"], "image_height": 32, "image_width": 32,
              "qpos_dim": 16, "qvel_dim": 16, "action_dim": 16, "sa_sensors": 2,
              "sa_height": 32, "sa_width": 32, "affordance_token": True, "chunk_size": 5,
              "d_model": 32, "dim_feedforward": 64, "nheads": 2, "enc_layers": 1,
              "vae_enc_layers": 1, "dec_layers": 1, "latent_dim": 4},
    "policy": {"n_action_steps": 1, "temporal_ensemble": True},
    "train": {"steps": 4, "batch_size": 2, "lr": 1e-3, "log_every": 2, "eval_every": 4,
              "seed": 1},
    "compute": {"threads": 1, "device": "cpu"},
}

# The synthetic episodes are the simulator's (attrs sim, task "unscrew"): their 16 joints are
# the paper's robot's, left_j1 ... right_gripper.
RECOVERY = {"format": "craft-recovery-trajectory", "version": 2, "control_rate_hz": 50,
            "joints": [f"left_j{j}" for j in range(1, 8)] + ["left_gripper"],
            "waypoints": [[0.1 * i, 0, 0, 0, 0, 0, 0, 0.01] for i in range(4)]}


def synthetic_episode(steps=200, rate_hz=1000.0, seed=0, images=True, torque="sufficient"):
    """An episode whose tactile tone depends on the label (30, 90, 150 Hz), so that a toy
    estimator has something to learn; 16 joints; one 8 x 10 camera."""
    rng = np.random.default_rng(seed)
    per_step = int(round(rate_hz / 50.0))
    n = steps * per_step
    labels = (np.arange(steps) * 3 // steps).astype(np.uint8)
    tone_hz = 30.0 + 60.0 * np.repeat(labels, per_step)
    sample = np.arange(n)
    tactile = (40.0 + np.arange(10, dtype=np.float64)[None, :]
               + 3.0 * np.sin(2 * np.pi * tone_hz * sample / rate_hz)[:, None]
               + 0.2 * rng.standard_normal((n, 10)))
    qpos = 0.01 * (np.arange(steps * 16) % 97).reshape(steps, 16)
    episode = craft.Episode(
        qpos=qpos.astype(np.float32),
        qvel=(0.001 * (np.arange(steps * 16) % 13)).reshape(steps, 16).astype(np.float32),
        action=(qpos + 0.005).astype(np.float32),
        tactile=tactile.reshape(n, 2, 5).astype(np.float32),
        t=np.arange(steps) / 50.0,
        tactile_t=(sample + 1) / rate_hz - 1e-6,
        labels=labels,
        attrs={"sim": True, "control_rate_hz": 50.0, "tactile_rate_hz": rate_hz,
               "torque_condition": torque, "task": "unscrew"})
    if images:
        frames = (np.arange(steps * 8 * 10 * 3) * 7 % 251).astype(np.uint8)
        episode.images["global"] = frames.reshape(steps, 8, 10, 3)
    return episode


def run(*args, cwd=None):
    """Runs a program; fails the test with its stderr when it exits non-zero."""
    r = subprocess.run([str(a) for a in args], capture_output=True, text=True, cwd=cwd)
    if r.returncode != 0:
        pytest.fail(f"{' '.join(map(str, args))} exited {r.returncode}:\n{r.stderr}")
    return r


@pytest.fixture(scope="session")
def dataset(tmp_path_factory):
    """Ten synthetic episodes, half per torque setting."""
    root = tmp_path_factory.mktemp("data")
    for i in range(10):
        torque = "insufficient" if i % 2 else "sufficient"
        craft.write_episode(root / f"episode_{i}.hdf5",
                            synthetic_episode(steps=120, seed=i, torque=torque))
    return root


@pytest.fixture(scope="session")
def bundles(tmp_path_factory, dataset):
    """{"external": estimator + recovery bundle, "act": estimator + tiny CACT(SA) bundle}."""
    root = tmp_path_factory.mktemp("bundles")
    (root / "estimator.json").write_text(json.dumps(ESTIMATOR_CONFIG))
    (root / "policy.json").write_text(json.dumps(POLICY_CONFIG))
    (root / "recovery.json").write_text(json.dumps(RECOVERY))
    run(CLI, "-q", "--threads", "1", "train", "--config", root / "estimator.json", "--data",
        dataset, "--out", root / "estimator")
    run(CLI, "-q", "train", "--config", root / "policy.json", "--data", dataset, "--out",
        root / "policy")
    run(CLI, "export", "--estimator", root / "estimator", "--recovery", root / "recovery.json",
        "--out", root / "external")
    run(CLI, "export", "--estimator", root / "estimator", "--policy", root / "policy",
        "--recovery", root / "recovery.json", "--out", root / "act")
    return {"external": root / "external", "act": root / "act"}
