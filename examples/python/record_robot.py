#!/usr/bin/env python3
"""Record episodes from a robot with craft.Recorder: each stream on its own thread and clock.

    PYTHONPATH=build/python python3 examples/python/record_robot.py --out recordings --seconds 5

It records from the stand-in robot of robot_loop.py (FakeRobot): a 7-joint arm (j1-j6 and a
gripper) with a wrist camera and a 1 x 16 x 3 skin at 400 Hz. Replace it with your drivers:
the skin thread appends each batch the driver gives with its sample times, the camera thread
each frame with the time it was taken, the control loop each step's joints and the commands it
sent. The file grows on disk while it records (a killed recording keeps all but its last half
second: `craft inspect --recover FILE`), and close() stores the outcome and prints what the
recorder noticed: a stream that stopped, a clock that jumped, samples refused.
"""
import argparse
import os
import sys
import threading
import time
import types

import numpy as np

import craft

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from robot_loop import FakeRobot  # noqa: E402

JOINTS = ["j1", "j2", "j3", "j4", "j5", "j6", "gripper"]
CAMERA = types.SimpleNamespace(name="wrist", height=480, width=640)
SKIN = {"sensors": 1, "taxels": 16, "axes": 3, "rate_hz": 400.0, "names": ["xela"],
        "layout_mm": np.array([[x * 4.7, y * 4.7] for y in range(4) for x in range(4)],
                              dtype=np.float32)}


def stand_in_robot():
    """robot_loop.py's FakeRobot, described as this arm instead of a bundle."""
    info = types.SimpleNamespace(joint_names=JOINTS, action_names=JOINTS,
                                 tactile_sample_shape=[1, 16, 3], robot_cameras=[CAMERA],
                                 cameras=[CAMERA.name])
    return FakeRobot(info, SKIN["rate_hz"])


def record(path, seconds, control_rate_hz, outcome):
    robot = stand_in_robot()
    recorder = craft.Recorder(path, JOINTS, cameras={CAMERA.name: (CAMERA.height, CAMERA.width)},
                              skin=SKIN, control_rate_hz=control_rate_hz, task="demo")
    start = robot.start
    stop = threading.Event()

    def skin_thread():  # the driver's batches, with the times their samples were taken
        while not stop.is_set():
            sent = robot.samples_sent
            values = robot.read_tactile()
            if len(values):
                times = np.arange(sent, sent + len(values)) / SKIN["rate_hz"]
                recorder.append_tactile(times, values)
            time.sleep(0.005)

    def camera_thread():  # 30 frames per second, each with the time it was taken
        frame = 0
        while not stop.is_set():
            image = robot.read_cameras()[CAMERA.name]
            recorder.append_frame(CAMERA.name, time.monotonic() - start, image)
            frame += 1
            time.sleep(max(0.0, start + frame / 30.0 - time.monotonic()))

    print(f"recording {path}", flush=True)
    threads = [threading.Thread(target=skin_thread), threading.Thread(target=camera_thread)]
    for t in threads:
        t.start()
    period_s = 1.0 / control_rate_hz
    steps = 0
    while steps * period_s < seconds:  # the control loop: read the joints, command, record
        qpos, qvel = robot.read_joints()
        command = qpos.copy()
        robot.command(command)
        recorder.append_step(time.monotonic() - start, qpos, qvel, command)
        steps += 1
        time.sleep(max(0.0, start + steps * period_s - time.monotonic()))
    stop.set()
    for t in threads:
        t.join()
    return recorder.close(outcome=outcome, attributes={"recorded_by": "record_robot.py"})


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", required=True, help="a folder for the episode files")
    parser.add_argument("--seconds", type=float, default=5.0, help="seconds per episode")
    parser.add_argument("--episodes", type=int, default=1)
    parser.add_argument("--control-rate-hz", type=float, default=50.0)
    parser.add_argument("--outcome", choices=["success", "failure"], default="success")
    args = parser.parse_args()
    os.makedirs(args.out, exist_ok=True)
    for i in range(args.episodes):
        path = os.path.join(args.out, f"episode_{i:03d}.hdf5")
        report = record(path, args.seconds, args.control_rate_hz, args.outcome)
        streams = ", ".join(f"{s['name']} {s['samples']}" for s in report["streams"])
        print(f"{path}: {report['steps']} steps ({report['duration_s']:.1f} s); {streams}")
        for warning in report["warnings"]:
            print(f"  warning: {warning}")


if __name__ == "__main__":
    main()
