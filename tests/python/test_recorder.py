"""craft.Recorder from Python threads, examples/python/record_robot.py as a user runs it, and a
recording killed with SIGKILL at a random moment, which `craft inspect` names unfinished and
`craft inspect --recover` closes losing at most its last second."""
import os
import random
import signal
import subprocess
import sys
import threading
import time

import h5py
import numpy as np
import pytest

import craft
from conftest import CLI

EXAMPLE = os.path.join(os.environ.get("CRAFT_SOURCE_DIR", "."), "examples", "python",
                       "record_robot.py")
JOINTS = ["a", "b", "c"]


def test_streams_from_threads_become_one_valid_episode(tmp_path):
    path = tmp_path / "e.hdf5"
    skin = {"sensors": 2, "taxels": 3, "axes": 1, "rate_hz": 200.0, "names": ["left", "right"],
            "layout_mm": [[-5.0, 0.0], [0.0, 0.0], [5.0, 0.0]]}
    recorder = craft.Recorder(path, JOINTS, cameras={"top": (6, 8)}, skin=skin)

    def tactile():
        for i in range(0, 400, 4):  # batches of 4 samples, 2 s at 200 Hz
            times = np.arange(i, i + 4) / 200.0
            recorder.append_tactile(times, np.full((4, 2, 3), i, dtype=np.float32))

    def camera():
        for i in range(20):  # 10 fps
            recorder.append_frame("top", i / 10.0, np.full((6, 8, 3), i, dtype=np.uint8))

    threads = [threading.Thread(target=tactile), threading.Thread(target=camera)]
    for t in threads:
        t.start()
    for k in range(100):
        q = np.array([k, 0.5, -0.5], dtype=np.float32)
        recorder.append_step(k / 50.0, q, np.zeros(3), q + 1)
    for t in threads:
        t.join()
    report = recorder.close(outcome="success", labels=np.ones(100, dtype=np.uint8),
                            labels_source="observed", attributes={"operator": "ana"})
    assert report["steps"] == 100 and report["warnings"] == []
    assert [s["samples"] for s in report["streams"]] == [400, 100, 20]
    assert report["frames_repeated"] == 80

    ep = craft.read_episode(path)
    assert ep.attrs["outcome"] == "success"
    assert ep.tactile.shape == (400, 2, 3) and ep.tactile_names == ["left", "right"]
    assert np.array_equal(ep.images["top"][:, 0, 0, 0], np.arange(100) // 5)
    assert ep.action[99, 0] == 100
    with h5py.File(path, "r") as f:  # as any HDF5 reader sees it
        assert f["metadata"].attrs["operator"] == "ana"
        assert f.attrs["labels_source"] == "observed"
    with pytest.raises(craft.Error):
        recorder.append_step(3.0, np.zeros(3), np.zeros(3), np.zeros(3))


def test_bad_appends_are_refused_naming_the_stream_and_the_shape(tmp_path):
    with craft.Recorder(tmp_path / "e.hdf5", JOINTS) as recorder:
        recorder.append_step(0.0, np.zeros(3), np.zeros(3), np.zeros(3))
        with pytest.raises(ValueError, match="control: time 0 s is not after"):
            recorder.append_step(0.0, np.zeros(3), np.zeros(3), np.zeros(3))
        with pytest.raises(ValueError, match="qpos: expected 3 numbers, found 2"):
            recorder.append_step(0.02, np.zeros(2), np.zeros(3), np.zeros(3))
        with pytest.raises(ValueError, match="not a camera of this recording"):
            recorder.append_frame("top", 0.0, np.zeros((2, 2, 3), dtype=np.uint8))
        with pytest.raises(ValueError, match="the recording has no skin"):
            recorder.append_tactile([0.0], np.zeros((1, 1, 1), dtype=np.float32))
    assert craft.read_episode(tmp_path / "e.hdf5").num_steps == 1
    bad = craft.Recorder(tmp_path / "g.hdf5", JOINTS)
    bad.append_step(0.0, np.zeros(3), np.zeros(3), np.zeros(3))
    with pytest.raises(ValueError, match=r"labels: expected 0 .* found -1 at \[0\]"):
        bad.close(labels=[-1])
    bad.close()
    with pytest.raises(ValueError, match="skin: expected taxels >= 1"):
        craft.Recorder(tmp_path / "f.hdf5", JOINTS,
                       skin={"sensors": 1, "taxels": 0, "rate_hz": 100.0})
    with pytest.raises(ValueError, match="skin.layout_mm: .* required for 3 taxels per sensor"):
        craft.Recorder(tmp_path / "f.hdf5", JOINTS,
                       skin={"sensors": 1, "taxels": 3, "rate_hz": 100.0})


def test_the_example_records_the_stand_in_robot(tmp_path):
    out = tmp_path / "recordings"
    r = subprocess.run([sys.executable, EXAMPLE, "--out", out, "--seconds", "2"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "100 steps (2.0 s); tactile" in r.stdout, r.stdout
    r = subprocess.run([CLI, "inspect", out], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "7 joints (j1, j2, j3, j4, j5, j6, gripper)" in r.stdout
    assert "outcome    success (1)" in r.stdout, r.stdout
    ep = craft.read_episode(out / "episode_000.hdf5")
    assert ep.images["wrist"].shape == (100, 480, 640, 3)
    assert ep.tactile.shape[1:] == (1, 16, 3)


def test_a_killed_recording_is_recovered_losing_at_most_its_last_second(tmp_path):
    out = tmp_path / "recordings"
    child = subprocess.Popen([sys.executable, EXAMPLE, "--out", out, "--seconds", "60"],
                             stdout=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().startswith("recording ")
        started = time.monotonic()
        time.sleep(random.Random(47).uniform(1.5, 4.0))
        os.kill(child.pid, signal.SIGKILL)
        recorded_s = time.monotonic() - started
    finally:
        child.kill()
        child.wait()
    path = out / "episode_000.hdf5"
    r = subprocess.run([CLI, "inspect", out], capture_output=True, text=True)
    assert r.returncode == 1
    assert "UNFINISHED recording (craft inspect --recover)" in r.stdout, r.stdout
    assert "found an unfinished one" in r.stderr and "--recover" in r.stderr
    r = subprocess.run([CLI, "inspect", "--recover", path], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "complete control steps" in r.stdout and "written without labels" in r.stdout
    ep = craft.read_episode(path)
    kept_s = ep.num_steps / 50.0
    assert recorded_s - 1.0 <= kept_s <= recorded_s + 0.1, (recorded_s, kept_s)
    assert subprocess.run([CLI, "inspect", out], capture_output=True).returncode == 0
