"""Three robots other than the simulator's, from recordings to the runtime, as their users would
take them: a 14-joint ALOHA with four 480 x 640 cameras, a 7-joint arm with a wrist camera and its
own recovery, and a 6-joint arm without cameras. Each is recorded (synthetic streams of its own
skin), written with examples/python/write_episodes.py, inspected, trained (an estimator and,
with cameras, a CACT policy; no --set names the robot), exported, replayed through
craft_runtime_replay and stepped from craft.Runtime. A size that is not the bundle's is refused
naming its joints."""
import json
import os
import re
import subprocess
import sys

import numpy as np
import pytest

import craft
from conftest import CLI, REPLAY, run

SOURCE = os.environ.get("CRAFT_SOURCE_DIR", ".")
WRITER = os.path.join(SOURCE, "examples", "python", "write_episodes.py")
CONFIGS = os.path.join(SOURCE, "configs")

STEPS = 100  # 2 s at 50 Hz: no-contact to 0.9 s, then success, and failure from 1.4 s

ROBOTS = {
    "aloha": dict(joints=[f"{side}_{j}" for side in ("left", "right")
                          for j in ("waist", "shoulder", "elbow", "forearm_roll", "wrist_angle",
                                    "wrist_rotate", "gripper")],
                  cameras={"cam_high": (480, 640), "cam_low": (480, 640),
                           "cam_left_wrist": (480, 640), "cam_right_wrist": (480, 640)},
                  skin=(1, 16, 3), rate_hz=400.0, episodes=4,
                  # The policy's SA images come from a transform whose bands must fit 400 Hz too.
                  policy_sets=["data.tactile.ra2_high_hz=190"]),
    # Its commands are its joints and the screwdriver's motor, which no joint reports.
    "arm7": dict(joints=["j1", "j2", "j3", "j4", "j5", "j6", "gripper"],
                 actions=["j1", "j2", "j3", "j4", "j5", "j6", "gripper", "screwdriver"],
                 cameras={"wrist": (96, 128)}, skin=(2, 5), rate_hz=1000.0, episodes=6),
    "arm6": dict(joints=["shoulder_pan", "shoulder_lift", "elbow", "wrist_1", "wrist_2",
                         "wrist_3"],
                 cameras={}, skin=(1, 1), rate_hz=2000.0, episodes=6),
}

# An estimator that fits 2 s episodes: short frames and CWT window, bands under every Nyquist.
ESTIMATOR_SETS = ["signals.ra1_low_hz=20", "signals.ra1_high_hz=150", "signals.ra2_low_hz=40",
                  "signals.ra2_high_hz=190", "signals.frame_length_s=0.08",
                  "signals.cwt_window_s=0.32", "signals.num_scales=16", "signals.image_height=16",
                  "signals.image_width=16", "data.windows_per_class=32", "train.epochs=2",
                  "data.val_stride_s=0.1", "compute.threads=1"]
# The shipped CACT(SA) config, small and short: training settings only, the robot from the data.
POLICY_SETS = ["model.image_height=32", "model.image_width=32", "model.d_model=32",
               "model.dim_feedforward=64", "model.nheads=2", "model.enc_layers=1",
               "model.vae_enc_layers=1", "model.chunk_size=5", "policy.n_action_steps=1",
               "model.latent_dim=4", "train.steps=3", "train.batch_size=2", "train.eval_every=3",
               "train.log_every=1", "train.warmup_steps=0", "data.max_val_samples=4",
               "compute.threads=1"]


def labels_of(failure):
    labels = np.zeros(STEPS, np.uint8)
    labels[45:] = 1
    if failure:
        labels[70:] = 2
    return labels


def record(path, robot, seed, failure):
    """One episode as the robot logs it: the skin's stream on its own jittered clock (a 60 Hz
    hum while the tool turns the screw, 110 + 170 Hz chatter when it slips), joints that move,
    commands one step ahead, and camera frames whose brightness follows the task."""
    spec = ROBOTS[robot]
    rng = np.random.default_rng(seed)
    labels = labels_of(failure)
    rate = spec["rate_hz"]
    n = int(STEPS / 50.0 * rate)
    tactile_t = (np.arange(n) + rng.uniform(-0.2, 0.2, n)) / rate
    label = labels[np.minimum((tactile_t * 50.0).astype(int), STEPS - 1)]
    hum = np.where(label == 1, 2.0 * np.sin(2 * np.pi * 60 * tactile_t), 0.0)
    chatter = np.where(label == 2, 1.5 * np.sin(2 * np.pi * 110 * tactile_t)
                       + 1.5 * np.sin(2 * np.pi * 170 * tactile_t), 0.0)
    values = int(np.prod(spec["skin"]))
    signal = (50 + 5 * (label != 0) + hum + chatter)[:, None]
    tactile = (signal + 0.3 * rng.standard_normal((n, values))).reshape(n, *spec["skin"])
    joints = len(spec["joints"])
    phase = np.arange(STEPS)[:, None] / 50.0 + np.arange(joints)[None, :]
    qpos = 0.3 * np.sin(phase + seed)
    action = np.vstack([qpos[1:], qpos[-1:]])
    arrays = dict(tactile=tactile.astype(np.float32), tactile_t=tactile_t, qpos=qpos,
                  t=np.arange(STEPS) / 50.0 + 0.001, labels=labels,
                  joint_names=np.array(spec["joints"]), names=np.array(["pad"] * spec["skin"][0])
                  if spec["skin"][0] == 1 else np.array(["left", "right"]))
    if "actions" in spec:  # the motor runs while the tool is engaged
        action = np.hstack([action, (labels != 0).astype(np.float64)[:, None]])
        arrays["action_names"] = np.array(spec["actions"])
    arrays["action"] = action
    if spec["skin"][1] not in (1, 5):
        grid = np.stack(np.meshgrid(np.arange(4), np.arange(4)), -1).reshape(16, 2) * 4.7 - 7.0
        arrays["layout_mm"] = grid.astype(np.float32)
    for camera, (height, width) in spec["cameras"].items():
        level = (40 + 60 * labels).astype(np.uint8)
        frames = np.broadcast_to(level[:, None, None, None], (STEPS, height, width, 3))
        arrays["image_" + camera] = np.ascontiguousarray(frames)
    np.savez(path, **arrays)


def replay_latency(output):
    found = re.search(r"step\(\)\s+p50\s+([0-9.]+) ms\s+p99\s+([0-9.]+) ms", output)
    assert found, output
    return float(found.group(1)), float(found.group(2))


@pytest.fixture(scope="module")
def robots(tmp_path_factory):
    """Each robot's data folder, estimator run and (with cameras) policy run."""
    made = {}
    for robot, spec in ROBOTS.items():
        root = tmp_path_factory.mktemp(robot)
        recordings = []
        for i in range(spec["episodes"]):
            recordings.append(root / f"rec_{i}.npz")
            record(recordings[-1], robot, seed=i, failure=i % 2 == 1)
        run(sys.executable, WRITER, "--out", root / "data", *recordings)
        sets = [a for s in ESTIMATOR_SETS for a in ("--set", s)]
        run(CLI, "-q", "train", "--config", os.path.join(CONFIGS, "estimator_cwt_cnn.json"),
            "--data", root / "data", "--out", root / "estimator", *sets)
        if spec["cameras"]:
            sets = [a for s in POLICY_SETS + spec.get("policy_sets", []) for a in ("--set", s)]
            run(CLI, "-q", "train", "--config", os.path.join(CONFIGS, "cact_sa_cpu.json"),
                "--data", root / "data", "--out", root / "policy", *sets)
        made[robot] = root
    return made


def test_inspect_reports_each_robot(robots):
    for robot, spec in ROBOTS.items():
        r = run(CLI, "inspect", robots[robot] / "data")
        line = next(l for l in r.stdout.splitlines() if l.startswith("  robot"))
        joints = len(spec["joints"])
        assert f"{joints} joints ({spec['joints'][0]}, " in line, line
        if "actions" in spec:
            assert f"{len(spec['actions'])} actions ({spec['actions'][0]}, " in line, line
        else:
            assert f"{joints} actions (the joints)" in line, line
        for camera, (h, w) in spec["cameras"].items():
            assert f"{camera} {h}x{w}" in line, line
        if not spec["cameras"]:
            assert "cameras none" in line, line


def test_runs_record_the_robot_and_policies_take_it_from_the_data(robots):
    for robot, spec in ROBOTS.items():
        record_ = json.loads((robots[robot] / "estimator" / "run.json").read_text())
        assert record_["robot"]["joint_names"] == spec["joints"]
        if not spec["cameras"]:
            continue
        policy = json.loads((robots[robot] / "policy" / "config.json").read_text())["model"]
        assert policy["qpos_dim"] == policy["qvel_dim"] == len(spec["joints"])
        assert policy["action_dim"] == len(spec.get("actions", spec["joints"]))
        assert policy["cameras"] == sorted(spec["cameras"])
        assert policy["sa_sensors"] == (spec["skin"][0] if len(spec["skin"]) == 2 else 1)
        run_ = json.loads((robots[robot] / "policy" / "run.json").read_text())
        assert [c["name"] for c in run_["robot"]["cameras"]] == sorted(spec["cameras"])


def export_replay_step(root, bundle, *export_args):
    """Exports, replays the first episode and steps craft.Runtime on it; the replay's latencies."""
    exported = run(CLI, "export", "--estimator", root / "estimator", *export_args, "--out", bundle)
    replay = run(REPLAY, bundle, root / "data" / "episode_000001.hdf5")
    assert "z = failure" in replay.stdout, replay.stdout
    episode = craft.read_episode(root / "data" / "episode_000001.hdf5")
    rt = craft.Runtime(bundle)
    ends = episode.tactile_step_ends()
    rt.reset()
    for t in range(episode.num_steps):
        images = {name: frames[t] for name, frames in episode.images.items()}
        joints = dict(qpos=episode.qpos[t], qvel=episode.qvel[t]) if rt.info.joint_names else {}
        if rt.info.policy == "external" and rt.info.action_dim:  # a learned policy needs none
            joints["nominal_action"] = episode.action[t]
        result = rt.step(episode.t[t], tactile=episode.tactile[(ends[t - 1] if t else 0):ends[t]],
                         images=images, **joints)
        assert result.action.shape == (rt.info.action_dim,)
    return exported, rt, replay_latency(replay.stdout)


def test_aloha_with_four_cameras(robots, tmp_path):
    root, spec = robots["aloha"], ROBOTS["aloha"]
    exported, rt, latency = export_replay_step(root, tmp_path / "bundle", "--policy", root / "policy")
    assert "the recovery is external" in exported.stderr, exported.stderr
    assert rt.info.joint_names == spec["joints"] == rt.info.action_names
    assert rt.info.cameras == sorted(spec["cameras"])
    assert [(c.name, c.height, c.width) for c in rt.info.robot_cameras] == \
        [(name, 480, 640) for name in sorted(spec["cameras"])]
    assert rt.info.policy == "act" and rt.info.recovery == "external" and rt.info.safety == "clamp"
    with pytest.raises(ValueError, match=r"qpos: expected \[14\] \(the bundle's joints: left_waist, "
                                         r"left_shoulder, .*, right_gripper\), found \[16\]"):
        rt.step(0.0, qpos=np.zeros(16, np.float32))
    print(f"aloha replay step p50 {latency[0]} ms, p99 {latency[1]} ms")


def test_seven_joint_arm_with_its_own_recovery(robots, tmp_path):
    root, spec = robots["arm7"], ROBOTS["arm7"]
    # The retreat at the end of a good episode, by the arm's joints (the gripper holds).
    cut = run(CLI, "recovery", "--episode", root / "data" / "episode_000000.hdf5", "--from", "1.5",
              "--to", "1.9", "--joints", "j1,j2,j3,j4,j5,j6", "--out", tmp_path / "recovery.json")
    assert "wrote" in cut.stdout and "20 waypoints at 50 Hz" in cut.stdout, cut.stdout
    exported, rt, latency = export_replay_step(root, tmp_path / "bundle", "--policy",
                                               root / "policy", "--recovery",
                                               tmp_path / "recovery.json")
    assert rt.info.recovery == "trajectory" and rt.info.joint_names == spec["joints"]
    assert rt.info.action_names == spec["actions"]
    manifest = json.loads((tmp_path / "bundle" / "manifest.json").read_text())
    assert [j["name"] for j in manifest["safety"]["joints"]] == spec["actions"]
    assert manifest["safety"]["source"] == "data"
    bad = subprocess.run([CLI, "recovery", "--episode", root / "data" / "episode_000000.hdf5",
                          "--from", "1.5", "--to", "1.9", "--joints", "j1,elbow", "--out",
                          tmp_path / "bad.json"], capture_output=True, text=True)
    assert bad.returncode == 1 and "joints: expected names of the episode's action entries (j1, " \
        "j2, j3, j4, j5, j6, gripper, screwdriver), found 'elbow'" in bad.stderr, bad.stderr
    print(f"arm7 replay step p50 {latency[0]} ms, p99 {latency[1]} ms")


def test_six_joint_arm_without_cameras(robots, tmp_path):
    root, spec = robots["arm6"], ROBOTS["arm6"]
    exported, rt, latency = export_replay_step(root, tmp_path / "bundle")
    assert rt.info.policy == "external" and rt.info.cameras == [] and rt.info.robot_cameras == []
    assert rt.info.joint_names == spec["joints"]
    with pytest.raises(ValueError, match=r"nominal_action: expected \[6\] \(the bundle's actions: "
                                         r"shoulder_pan, .*wrist_3\), found \[7\]"):
        rt.step(0.0, qpos=np.zeros(6, np.float32), nominal_action=np.zeros(7, np.float32))
    # Perception and the mode switch alone: no joints, no command.
    _, alone, alone_latency = export_replay_step(root, tmp_path / "alone", "--perception-only")
    assert alone.info.joint_names == [] and alone.info.action_dim == 0
    assert alone.info.recovery == "external" and alone.info.safety == "off"
    print(f"arm6 replay step p50 {latency[0]} ms, p99 {latency[1]} ms; perception only "
          f"p50 {alone_latency[0]} ms, p99 {alone_latency[1]} ms")
