"""examples/unfastening/convert.py on cycles in the data set's own format (tests/python/
unfastening_fixture.py): the torque becomes a 1 x 1 stream on its own clock, the spindle angle
the one joint, outcomes.csv holds the folders' outcomes, nothing of the tool's metadata reaches
an episode, and `craft label` then marks the engagement."""
import csv
import json
import os
import subprocess
import sys

import h5py
import numpy as np
import pytest

from conftest import CLI
import unfastening_fixture

CONVERTER = os.path.join(os.environ.get("CRAFT_SOURCE_DIR", "."), "examples", "unfastening",
                         "convert.py")


def convert(source, out, *flags):
    return subprocess.run([sys.executable, CONVERTER, source, "--out", out, *flags],
                          capture_output=True, text=True)


def loosening(record):
    graph = record["tightening steps"][-1]["graph"]
    t = np.array(graph["time values"])
    keep = np.concatenate([[True], np.diff(t) > 0])
    return t[keep], np.array(graph["angle values"])[keep], np.array(graph["torque values"])[keep]


def test_cycles_become_episodes_with_the_published_split(tmp_path):
    archive = tmp_path / "cycles.tar.xz"
    records = unfastening_fixture.write_archive(archive, cycles=2)
    r = convert(archive, tmp_path / "data")
    assert r.returncode == 0, r.stderr
    assert "dataset1/train: 4 episodes (2 success, 2 failure)" in r.stdout, r.stdout
    for member, record in records.items():
        split, part, folder, name = member.split("/")
        path = tmp_path / "data" / split / part / name.replace(".json", ".hdf5")
        t, angle, torque = loosening(record)
        with h5py.File(path, "r") as f:
            assert f["observations/tactile"].shape == (t.size, 1, 1)
            np.testing.assert_allclose(f["observations/tactile"][:, 0, 0], torque, atol=1e-6)
            np.testing.assert_allclose(f["observations/tactile_t"][:], t)
            step_t = f["observations/t"][:]
            np.testing.assert_allclose(np.diff(step_t), 0.02, atol=1e-9)  # 50 Hz control
            qpos = f["observations/qpos"][:, 0]
            np.testing.assert_allclose(qpos, np.radians(np.interp(step_t, t, angle)), atol=1e-5)
            np.testing.assert_allclose(f["action"][:-1, 0], qpos[1:])
            assert [n.decode() if isinstance(n, bytes) else n
                    for n in f["observations/joint_names"][:]] == ["spindle"]
            assert "labels" not in f or "affordance" not in f["labels"]  # craft label's job
            assert not any(k in f.attrs for k in ("result", "prg name", "speed"))
        assert unfastening_fixture.PROGRAM.encode() not in path.read_bytes()
        with open(path.parent / "outcomes.csv") as f:
            outcomes = dict(list(csv.reader(f))[1:])
        assert outcomes[path.name] == ("success" if folder == "loesbar" else "failure")
    # The unpacked folder converts the same, and craft takes the episodes as they are.
    unpacked = tmp_path / "unpacked"
    for member, record in records.items():
        (unpacked / member).parent.mkdir(parents=True, exist_ok=True)
        (unpacked / member).write_text(json.dumps(record))
    assert convert(unpacked, tmp_path / "again").returncode == 0
    first = sorted((tmp_path / "data" / "dataset1" / "test").glob("*.hdf5"))[0]
    with h5py.File(first) as a, h5py.File(tmp_path / "again" / "dataset1" / "test" / first.name) as b:
        np.testing.assert_array_equal(a["observations/tactile"][:], b["observations/tactile"][:])
    inspect = subprocess.run([CLI, "inspect", tmp_path / "data" / "dataset1" / "train"],
                             capture_output=True, text=True)
    assert inspect.returncode == 0 and "4 valid, 0 invalid" in inspect.stdout, inspect.stdout
    assert "1 joint (spindle)" in inspect.stdout, inspect.stdout


def test_craft_label_marks_the_engagement(tmp_path):
    archive = tmp_path / "cycles.tar.xz"
    records = unfastening_fixture.write_archive(archive, cycles=3)
    assert convert(archive, tmp_path / "data").returncode == 0
    train = tmp_path / "data" / "dataset1" / "train"
    r = subprocess.run([CLI, "label", train, "--outcomes", train / "outcomes.csv",
                        "--baseline-s", "0.03", "--level", "0.03"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "6 episodes labelled (3 success, 3 failure)" in r.stdout, r.stdout
    for member, record in records.items():
        if "/train/" not in member:
            continue
        t, _, torque = loosening(record)
        engaged = t[np.argmax(np.abs(torque) > 0.03)]  # the first sample past the level
        with h5py.File(train / os.path.basename(member).replace(".json", ".hdf5")) as f:
            labels = f["labels/affordance"][:]
            onset = f["observations/t"][np.argmax(labels > 0)]
        assert abs(onset - engaged) <= 0.04, (member, onset, engaged)  # 2 control steps
        assert labels[-1] == (1 if "/loesbar/" in member else 2)
    inspect = subprocess.run([CLI, "inspect", train], capture_output=True, text=True)
    assert "made by craft label from outcomes.csv" in inspect.stdout, inspect.stdout


def test_a_broken_cycle_is_named_and_leaves_no_episode(tmp_path):
    folder = tmp_path / "cycles" / "dataset1" / "train" / "loesbar"
    folder.mkdir(parents=True)
    (folder / "Cycle_1.json").write_text('{"tightening steps": [{"name": "Lösen"}]}')
    r = convert(tmp_path / "cycles", tmp_path / "data")
    assert r.returncode == 1
    assert "dataset1/train/Cycle_1.json: tightening steps[-1].graph" in r.stderr, r.stderr
    assert not list((tmp_path / "data").rglob("*.hdf5"))
    (folder / "Cycle_1.json").write_text("{not json")
    r = convert(tmp_path / "cycles", tmp_path / "data")
    assert r.returncode == 1 and "expected JSON" in r.stderr, r.stderr
    r = convert(tmp_path / "cycles", tmp_path / "data", "--splits", "dataset9")
    assert r.returncode == 1 and "found none" in r.stderr, r.stderr


REAL_ARCHIVE = os.environ.get("CRAFT_UNFASTENING_ARCHIVE", os.path.join(
    os.environ.get("CRAFT_SOURCE_DIR", "."), "..", "shared", "data", "unfastening",
    "unfastening_json.tar.xz"))


@pytest.mark.skipif(not os.path.exists(REAL_ARCHIVE),
                    reason="the data set's archive is not beside the repository "
                           "(CRAFT_UNFASTENING_ARCHIVE names it)")
def test_real_cycles_convert_and_label(tmp_path):
    """Two cycles per class of the published dataset1, as the tool wrote them."""
    r = convert(REAL_ARCHIVE, tmp_path / "data", "--splits", "dataset1", "--limit", "2")
    assert r.returncode == 0, r.stderr
    for part in ("train", "test"):
        folder = tmp_path / "data" / "dataset1" / part
        r = subprocess.run([CLI, "label", folder, "--outcomes", folder / "outcomes.csv",
                            "--baseline-s", "0.03", "--level", "0.03"],
                           capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        assert "4 episodes labelled (2 success, 2 failure)" in r.stdout, r.stdout
        assert "no onset found in 0" in r.stdout, r.stdout
        inspect = subprocess.run([CLI, "inspect", folder], capture_output=True, text=True)
        assert "4 valid, 0 invalid" in inspect.stdout, inspect.stdout
