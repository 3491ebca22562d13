"""docs/your-robot.md, run as a user of a 7-joint arm runs it: its robot file saved as robot.json,
its bash blocks in order, then its Python block, on synthetic recordings of the arm with a wrist
camera and a Xela-class grid (1 x 16 three-axis taxels at a jittered 400 Hz) whose failure
chatter is shear. A command the page gets wrong fails here."""
import os
import re
import subprocess
import sys

import numpy as np

from conftest import CLI

SOURCE = os.environ.get("CRAFT_SOURCE_DIR", ".")
PAGE = os.path.join(SOURCE, "docs", "your-robot.md")


def blocks(language):
    with open(PAGE) as f:
        return re.findall(r"```" + language + r"\n(.*?)```", f.read(), re.S)


JOINTS = ["j1", "j2", "j3", "j4", "j5", "j6", "gripper"]
# Where each joint moves about: inside the page's robot file.
CENTRES = np.array([0.0, 0.3, 0.0, -1.5, 0.0, 1.5, 0.04])
SWINGS = np.array([0.2, 0.2, 0.2, 0.2, 0.2, 0.2, 0.02])


def record(path, seed, failure, steps=200, rate_hz=400.0):
    """One episode as the 7-joint arm logs it: no-contact, then success (30 Hz on the normal
    axis), then for a failure 110 + 170 Hz shear on x and y; joints swaying about their
    centres, commands one step ahead, a 48 x 64 wrist camera."""
    rng = np.random.default_rng(seed)
    labels = np.zeros(steps, np.uint8)
    labels[50:] = 1
    if failure:
        labels[110:] = 2
    n = int(steps / 50.0 * rate_hz)
    tactile_t = (np.arange(n) + rng.uniform(-0.3, 0.3, n)) / rate_hz
    label = labels[np.minimum((tactile_t * 50.0).astype(int), steps - 1)]
    phase = rng.uniform(0, 2 * np.pi, 3)
    hum = np.where(label == 1, 2.0 * np.sin(2 * np.pi * 30 * tactile_t + phase[0]), 0.0)
    chatter = np.where(label == 2, 1.5 * np.sin(2 * np.pi * 110 * tactile_t + phase[1])
                       + 1.5 * np.sin(2 * np.pi * 170 * tactile_t + phase[2]), 0.0)
    gain = 0.8 + 0.02 * np.arange(16)
    tactile = np.empty((n, 1, 16, 3), np.float32)
    tactile[:, 0, :, 0] = 2 + gain * chatter[:, None] + 0.3 * rng.standard_normal((n, 16))
    tactile[:, 0, :, 1] = -1 - gain * chatter[:, None] + 0.3 * rng.standard_normal((n, 16))
    tactile[:, 0, :, 2] = (50 + 5 * (label != 0)[:, None] + gain * hum[:, None]
                           + 0.3 * rng.standard_normal((n, 16)))
    grid = np.stack(np.meshgrid(np.arange(4), np.arange(4)), -1).reshape(16, 2) * 4.7 - 7.0
    t = np.arange(steps) / 50.0 + 0.001
    qpos = CENTRES + SWINGS * np.sin(0.5 * t[:, None] + np.arange(7) + seed)
    frames = np.broadcast_to((40 + 60 * labels).astype(np.uint8)[:, None, None, None],
                             (steps, 48, 64, 3))
    np.savez(path, tactile=tactile, tactile_t=tactile_t, qpos=qpos, t=t,
             action=np.vstack([qpos[1:], qpos[-1:]]), labels=labels,
             layout_mm=grid.astype(np.float32), names=np.array(["xela"]),
             joint_names=np.array(JOINTS), image_wrist=np.ascontiguousarray(frames))


def test_the_page_takes_a_seven_joint_arm_from_recordings_to_the_control_loop(tmp_path):
    build = os.path.dirname(os.path.dirname(os.path.abspath(CLI)))
    for name, target in (("build", build), ("examples", os.path.join(SOURCE, "examples")),
                         ("configs", os.path.join(SOURCE, "configs"))):
        os.symlink(target, tmp_path / name)
    shim = tmp_path / "shim"
    shim.mkdir()
    os.symlink(sys.executable, shim / "python3")  # the page's python3: this test's interpreter
    (tmp_path / "recordings").mkdir()
    for i in range(10):
        record(tmp_path / "recordings" / f"rec_{i:03d}.npz", seed=i, failure=i % 2 == 1)
    (robot_file,) = blocks("json")  # the page's robot file, as the user saves it
    (tmp_path / "robot.json").write_text(robot_file)
    script = "set -euo pipefail\n" + "\n".join(blocks("bash"))
    env = dict(os.environ, PATH=f"{shim}:{os.environ['PATH']}")
    r = subprocess.run(["bash", "-c", script], cwd=tmp_path, env=env, capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    assert "1 sensor (xela) x 16 taxels, 3 axes (10)" in r.stdout, r.stdout
    assert ("robot      7 joints (j1, j2, j3, j4, j5, j6, gripper), 7 actions (the joints); "
            "cameras wrist 48x64 (10)") in r.stdout, r.stdout
    accuracy = float(re.search(r"accuracy ([0-9.]+)%", r.stdout).group(1))
    assert accuracy > 90, r.stdout
    assert "wrote recovery.json: 40 waypoints at 50 Hz over j1, j2, j3, j4, j5, j6" in r.stdout
    assert "recovery trajectory, safety limits from robot.json" in r.stdout, r.stdout
    assert "z = failure" in r.stdout and "steps at 50 Hz" in r.stdout, r.stdout
    assert "safety limits clamp: 0 commands limited" in r.stdout, r.stdout
    (python_block,) = blocks("python")
    shown = subprocess.run([sys.executable, "-c", python_block], cwd=tmp_path, env=env,
                           capture_output=True, text=True, timeout=120)
    assert shown.returncode == 0, shown.stderr
    assert shown.stdout.strip() == f"{JOINTS} trajectory clamp", shown.stdout
