"""examples/python/write_episodes.py, as a user of another skin runs it: arrays recorded from a
Xela-class grid (1 x 16 three-axis taxels at a jittered 400 Hz, its own clock) become episodes
that `craft inspect` and craft.read_episode take."""
import os
import re
import subprocess
import sys

import h5py
import numpy as np

import craft
from conftest import CLI

WRITER = os.path.join(os.environ.get("CRAFT_SOURCE_DIR", "."), "examples", "python",
                      "write_episodes.py")


def recording(path, steps=100, rate_hz=400.0, seed=0):
    rng = np.random.default_rng(seed)
    n = int(steps / 50.0 * rate_hz)
    tactile_t = (np.arange(n) + rng.uniform(-0.3, 0.3, n)) / rate_hz
    grid = np.stack(np.meshgrid(np.arange(4), np.arange(4)), -1).reshape(16, 2) * 4.7
    arrays = dict(tactile=rng.normal(size=(n, 1, 16, 3)).astype(np.float32),
                  tactile_t=tactile_t, qpos=rng.normal(size=(steps, 7)),
                  t=np.arange(steps) / 50.0 + 0.001, action=rng.normal(size=(steps, 7)),
                  labels=(np.arange(steps) * 3 // steps).astype(np.uint8),
                  layout_mm=grid.astype(np.float32), names=np.array(["left_pad"]))
    np.savez(path, **arrays)
    return arrays


def test_recordings_of_another_skin_become_valid_episodes(tmp_path):
    sources = [tmp_path / f"rec_{i}.npz" for i in range(2)]
    recorded = [recording(p, seed=i) for i, p in enumerate(sources)]
    data = tmp_path / "data"
    r = subprocess.run([sys.executable, WRITER, "--out", data, *sources], capture_output=True,
                       text=True)
    assert r.returncode == 0, r.stderr
    rates = re.findall(r"samples at ([0-9.]+) Hz, 100 steps at ([0-9.]+) Hz", r.stdout)
    assert len(rates) == 2, r.stdout
    assert all(abs(float(t) - 400) < 1 and abs(float(c) - 50) < 0.1 for t, c in rates), rates
    inspect = subprocess.run([CLI, "inspect", data], capture_output=True, text=True)
    assert inspect.returncode == 0, inspect.stderr
    assert "2 valid, 0 invalid" in inspect.stdout
    assert "1 sensor (left_pad) x 16 taxels, 3 axes (2)" in inspect.stdout, inspect.stdout
    back = craft.read_episode(data / "episode_000001.hdf5")
    np.testing.assert_array_equal(back.tactile, recorded[1]["tactile"])
    np.testing.assert_array_equal(back.tactile_t, recorded[1]["tactile_t"])
    np.testing.assert_array_equal(back.labels, recorded[1]["labels"])
    assert back.tactile_names == ["left_pad"] and back.attrs["craft_format"] == 2
    assert back.tactile_step_ends()[-1] <= back.tactile.shape[0]
    with h5py.File(data / "episode_000000.hdf5", "r") as f:
        assert f["/observations/tactile_layout_mm"].shape == (16, 2)


def test_joint_names_and_camera_frames_are_written_as_the_robot_names_them(tmp_path):
    source = tmp_path / "rec.npz"
    arrays = recording(source, steps=20)
    arrays["joint_names"] = np.array(["j1", "j2", "j3", "j4", "j5", "j6", "gripper"])
    frames = (np.arange(20 * 6 * 8 * 3) % 251).astype(np.uint8).reshape(20, 6, 8, 3)
    arrays["image_wrist"] = frames
    np.savez(source, **arrays)
    data = tmp_path / "data"
    r = subprocess.run([sys.executable, WRITER, "--out", data, source], capture_output=True,
                       text=True)
    assert r.returncode == 0, r.stderr
    inspect = subprocess.run([CLI, "inspect", data], capture_output=True, text=True)
    assert inspect.returncode == 0, inspect.stderr
    assert ("robot      7 joints (j1, j2, j3, j4, j5, j6, gripper), 7 actions (the joints); "
            "cameras wrist 6x8 (1)") in inspect.stdout, inspect.stdout
    back = craft.read_episode(data / "episode_000000.hdf5")
    assert back.joint_names == list(arrays["joint_names"]) and back.action_names is None
    np.testing.assert_array_equal(back.images["wrist"], frames)
    arrays["image_wrist"] = frames[:, :, :, :2]
    np.savez(source, **arrays)
    r = subprocess.run([sys.executable, WRITER, "--out", tmp_path / "bad", source],
                       capture_output=True, text=True)
    assert r.returncode == 1
    assert f"{source}: image_wrist: expected uint8 [T, H, W, 3] RGB frames, found uint8 " \
           "[20, 6, 8, 2]" in r.stderr


def test_a_recording_without_timestamps_is_refused_naming_it(tmp_path):
    source = tmp_path / "rec.npz"
    arrays = recording(source)
    del arrays["tactile_t"]
    np.savez(source, **arrays)
    r = subprocess.run([sys.executable, WRITER, "--out", tmp_path / "data", source],
                       capture_output=True, text=True)
    assert r.returncode == 1
    assert f"{source}: tactile_t: expected an array, found none" in r.stderr
    assert not (tmp_path / "data" / "episode_000000.hdf5").exists()
