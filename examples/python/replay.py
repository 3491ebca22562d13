#!/usr/bin/env python3
"""Drive an exported bundle over a recorded episode and plot what the runtime perceived.

    PYTHONPATH=build/python python3 examples/python/replay.py BUNDLE EPISODE.hdf5 [--out z.png]

The recording does not react to the commands (open loop), as with craft_runtime_replay: the
recorded actions stand in for an external controller, a learned policy gets the recorded frames.
The picture shows the estimator's probabilities, the confirmed z against the episode's labels,
and the runtime's mode.
"""
import argparse
import sys

import matplotlib

matplotlib.use("Agg")  # files, not windows: runs on a robot computer or in CI
import matplotlib.pyplot as plt
import numpy as np

import craft


def replay(runtime, episode, reset_after_s=1.0):
    """Steps the runtime once per recorded control step; returns the StepResults."""
    runtime.reset()
    ends = episode.tactile_step_ends()
    results, await_since = [], None
    for t in range(episode.num_steps):
        time_s = episode.t[t] if episode.t is not None else t / runtime.info.control_rate_hz
        torque_reset = False
        if results and results[-1].mode == "await_reset":  # the operator resets after a while
            await_since = time_s if await_since is None else await_since
            torque_reset = time_s - await_since >= reset_after_s
        else:
            await_since = None
        results.append(runtime.step(
            time_s, episode.qpos[t],
            qvel=None if episode.qvel is None else episode.qvel[t],
            tactile=episode.tactile[(ends[t - 1] if t else 0):ends[t]],
            images={name: frames[t] for name, frames in episode.images.items()},
            nominal_action=episode.action[t], torque_reset=torque_reset))
    return results


def plot(results, episode, info, out):
    t = np.arange(len(results)) / info.control_rate_hz
    fig, axes = plt.subplots(3, 1, figsize=(10, 6.5), sharex=True)
    probabilities = np.stack([r.z_probabilities for r in results])
    for k, name in enumerate(info.class_names):
        axes[0].plot(t, probabilities[:, k], label=name)
    axes[0].set_ylabel("p(z)")
    axes[0].legend(loc="upper right", fontsize=8)
    axes[1].step(t, [r.z for r in results], where="post", label="confirmed z")
    if episode.labels is not None:
        axes[1].step(t, episode.labels, where="post", ls="--", label="label (truth)")
    axes[1].set_yticks(range(len(info.class_names)), info.class_names)
    axes[1].legend(loc="upper right", fontsize=8)
    modes = ["policy", "recovery", "await_reset"]
    axes[2].step(t, [modes.index(r.mode) for r in results], where="post", color="k")
    axes[2].set_yticks(range(3), modes)
    axes[2].set_xlabel("time (s)")
    fig.suptitle(f"{info.bundle_dir}: estimator {info.estimator}, policy {info.policy}")
    fig.tight_layout()
    fig.savefig(out, dpi=110)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("bundle")
    parser.add_argument("episode")
    parser.add_argument("--out", default="replay.png", help="the picture (PNG)")
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    try:
        runtime = craft.Runtime(args.bundle, threads=args.threads)
        episode = craft.read_episode(args.episode, cameras=runtime.info.cameras)
    except (craft.Error, ValueError) as e:
        sys.exit(f"replay.py: {e}")
    results = replay(runtime, episode)
    plot(results, episode, runtime.info, args.out)
    latency = np.array([r.latency_ms for r in results])
    z = np.array([r.z for r in results])
    agree = np.mean(z == episode.labels) if episode.labels is not None else float("nan")
    print(f"{args.episode}: {len(results)} steps, recoveries {results[-1].recoveries}, "
          f"z agrees with the labels on {100 * agree:.1f} % of steps, step p50 "
          f"{np.median(latency):.2f} ms; wrote {args.out}")


if __name__ == "__main__":
    main()
