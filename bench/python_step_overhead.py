#!/usr/bin/env python3
"""What Python adds to a robot runtime step: craft.Runtime.step's wall time in Python minus the
C++ step's own (StepResult.latency_ms), per step, over a recorded episode.

    PYTHONPATH=build/python /usr/bin/python3 bench/python_step_overhead.py BUNDLE EPISODE.hdf5 \
        [--repeats 5] [--replay build/bin/craft_runtime_replay]

Prints the median overhead of each repeat, and the median of those medians; with --replay, also
craft_runtime_replay's own step p50 on the same bundle and episode, measured in the same run.
"""
import argparse
import re
import statistics
import subprocess
import time

import craft


def one_pass(runtime, episode, ends, frames):
    """Per-step (Python wall - C++ latency) and C++ latency, in microseconds."""
    runtime.reset()
    overhead, native = [], []
    for t in range(episode.num_steps):
        tactile = episode.tactile[(ends[t - 1] if t else 0):ends[t]]
        images = {name: f[t] for name, f in frames.items()}
        start = time.perf_counter_ns()
        r = runtime.step(episode.t[t], episode.qpos[t], qvel=episode.qvel[t], tactile=tactile,
                         images=images, nominal_action=episode.action[t])
        wall_us = (time.perf_counter_ns() - start) / 1e3
        overhead.append(wall_us - r.latency_ms * 1e3)
        native.append(r.latency_ms * 1e3)
    return overhead, native


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("bundle")
    parser.add_argument("episode")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--replay", help="craft_runtime_replay, to time the C++ loop alongside")
    args = parser.parse_args()
    runtime = craft.Runtime(args.bundle, threads=1)
    episode = craft.read_episode(args.episode, cameras=runtime.info.cameras)
    ends = episode.tactile_step_ends()
    one_pass(runtime, episode, ends, episode.images)  # warm up: first-step allocations
    medians, natives = [], []
    for _ in range(args.repeats):
        overhead, native = one_pass(runtime, episode, ends, episode.images)
        medians.append(statistics.median(overhead))
        natives.append(statistics.median(native))
    print(f"bundle {args.bundle} (policy {runtime.info.policy}), {episode.num_steps} steps x "
          f"{args.repeats} repeats")
    print("python overhead per step, median of each repeat (us): " +
          " ".join(f"{m:.1f}" for m in medians))
    print(f"python overhead per step: median {statistics.median(medians):.1f} us; "
          f"C++ step() median {statistics.median(natives):.1f} us")
    if args.replay:
        out = subprocess.run([args.replay, args.bundle, args.episode], capture_output=True,
                             text=True, check=True).stdout
        p50 = re.search(r"step\(\)\s+p50\s+([\d.]+) ms", out).group(1)
        print(f"craft_runtime_replay step() p50 on the same episode: {float(p50) * 1e3:.1f} us")


if __name__ == "__main__":
    main()
