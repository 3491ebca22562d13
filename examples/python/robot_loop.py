#!/usr/bin/env python3
"""The skeleton of your own 50 Hz control loop around craft.Runtime.step.

    PYTHONPATH=build/python python3 examples/python/robot_loop.py BUNDLE [--seconds 2]

Replace the FakeRobot with your robot's drivers: read_joints() returns qpos and qvel (rad,
rad/s, in the bundle's joint order: runtime.info.joint_names), read_tactile() the samples that
arrived since the last call ([n] + runtime.info.tactile_sample_shape: [n, 2, 5] field magnitudes
for the paper's skin, uT), read_cameras() one uint8 RGB frame per camera in
runtime.info.cameras, and command() sends the commands (runtime.info.action_names). For a
bundle whose recovery is external (runtime.info.recovery), your controller runs its own in the
'recovery' mode and reports it done; the operator's torque reset ends 'await_reset'. Here it
makes up signals, so that the loop runs anywhere.
"""
import argparse
import sys
import time

import numpy as np

import craft


class FakeRobot:
    """Stands in for the drivers: a still arm, the bundle's skin humming at 90 Hz, a grey
    camera."""

    def __init__(self, info, tactile_rate_hz):
        self.info = info
        self.rate_hz = tactile_rate_hz
        self.qpos = np.zeros(len(info.joint_names), dtype=np.float32)
        self.samples_sent = 0
        self.start = time.monotonic()

    def read_joints(self):
        if not self.info.joint_names:  # a bundle without joints takes none
            return None, None
        return self.qpos, np.zeros_like(self.qpos)

    def read_tactile(self):
        due = int((time.monotonic() - self.start) * self.rate_hz)
        n = np.arange(self.samples_sent, due)
        self.samples_sent = due
        hum = 40.0 + 3.0 * np.sin(2 * np.pi * 90.0 * n / self.rate_hz)
        shape = self.info.tactile_sample_shape
        values = np.repeat(hum[:, None], int(np.prod(shape)), axis=1)
        return values.reshape(-1, *shape).astype(np.float32)

    def read_cameras(self):
        sizes = {c.name: (c.height, c.width) for c in self.info.robot_cameras}
        return {name: np.full((*sizes.get(name, (48, 64)), 3), 128, dtype=np.uint8)
                for name in self.info.cameras}

    def command(self, action):
        """The joints follow the commands of their name at once (a perfect position servo)."""
        for i, name in enumerate(self.info.action_names):
            if name in self.info.joint_names:
                self.qpos[self.info.joint_names.index(name)] = action[i]


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("bundle")
    parser.add_argument("--seconds", type=float, default=2.0)
    args = parser.parse_args()
    try:
        runtime = craft.Runtime(args.bundle, threads=1, deadline_ms=20.0)
    except craft.BundleError as e:
        sys.exit(f"robot_loop.py: {e}")
    info = runtime.info
    robot = FakeRobot(info, info.tactile_rate_hz)
    period_s = 1.0 / info.control_rate_hz
    runtime.reset()
    # The stand-in controller's command: hold where the joints are.
    holds = info.action_names == info.joint_names and info.joint_names
    steps, late, modes = 0, 0, {}
    mode, mode_since = "policy", time.monotonic()
    next_tick = time.monotonic()
    while steps * period_s < args.seconds:
        now = time.monotonic()
        qpos, qvel = robot.read_joints()
        # Your recovery (external bundles) and the operator's torque reset, 1 s into each.
        waited = mode != "policy" and now - mode_since >= 1.0
        result = runtime.step(now, qpos, qvel=qvel, tactile=robot.read_tactile(),
                              images=robot.read_cameras(),
                              nominal_action=qpos if holds else None,
                              recovery_done=waited and mode == "recovery",
                              torque_reset=waited and mode == "await_reset")
        if result.mode != mode:
            mode, mode_since = result.mode, now
        robot.command(result.action)  # also on a held step: the runtime repeats the last one
        if "safe_stop" in result.flags:
            print("safe stop: a tactile sensor failed; stopping the loop")
            break
        modes[result.mode] = modes.get(result.mode, 0) + 1
        steps += 1
        next_tick += period_s
        sleep_s = next_tick - time.monotonic()
        if sleep_s > 0:
            time.sleep(sleep_s)
        else:  # overran the period: do not try to catch up, start the next period now
            late += 1
            next_tick = time.monotonic()
    print(f"{steps} steps at {info.control_rate_hz:g} Hz, modes {modes}, last z "
          f"{craft.AFFORDANCES[result.z]}, late periods {late}, runtime deadline misses "
          f"{runtime.deadline_misses}")


if __name__ == "__main__":
    main()
