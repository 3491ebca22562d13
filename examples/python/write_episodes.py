#!/usr/bin/env python3
"""Write recordings from any tactile skin as CRAFT episodes (docs/episode-format.md), with h5py.

    python3 examples/python/write_episodes.py --out DATA rec_000.npz rec_001.npz ...

Each recording is a .npz of the arrays your robot logged, each stream with its own clock:

    tactile    [N, S, M] or [N, S, M, 3]  S sensors x M taxels (x 3 field axes), as read
    tactile_t  [N]      seconds           when each tactile sample was taken
    qpos       [T, D]   rad               joint angles at each control step
    t          [T]      seconds           when each control step ran (same clock as tactile_t)
    action     [T, A]                     the commands sent at each step
    qvel       [T, D]   rad/s             optional (zeros when absent)
    labels     [T]      0, 1, 2           optional affordance per step (needed to train z)
    layout_mm  [M, 2] or [S, M, 2]        optional taxel (x, y) on the pad; needed unless M is 1 or 5
    names      [S]      str               optional sensor names
    joint_names  [D]    str               optional names of qpos's joints (default joint_0, ...)
    action_names [A]    str               optional names of the commands (default: the joints')
    image_<cam>  [T, H, W, 3] uint8       optional RGB frames of camera <cam>, one per step

The rates are the timestamps' mean rates unless --tactile-rate-hz or --control-rate-hz gives
the nominal ones. Each episode is written to a temporary file and renamed, so a
failed conversion leaves no partial episode. Check the result with `craft inspect DATA`.
"""
import argparse
import os
import sys

import h5py
import numpy as np

# The oldest version that holds a recording, so that older readers still take it: version 2
# for skins other than 2 x 5, per-sensor layouts and names; version 3 for joint or action names.
SKIN_VERSION, NAMES_VERSION = 2, 3
IMAGE_PREFIX = "image_"


def mean_rate_hz(times, what):
    """Samples per second over the whole recording: jitter averages out (a median interval
    would keep it), though dropped samples lower it; give the nominal rate if you know it."""
    times = np.asarray(times, dtype=np.float64)
    if times.ndim != 1 or times.size < 2:
        raise ValueError(f"{what}: expected at least 2 timestamps [N], found shape {times.shape}")
    if not np.all(np.diff(times) > 0):
        raise ValueError(f"{what}: expected strictly increasing times")
    return float((times.size - 1) / (times[-1] - times[0]))


def load_recording(path):
    """The recording's arrays, checked for the shapes an episode needs."""
    with np.load(path, allow_pickle=False) as npz:
        arrays = {key: npz[key] for key in npz.files}
    for key in ("tactile", "tactile_t", "qpos", "t", "action"):
        if key not in arrays:
            raise ValueError(f"{path}: {key}: expected an array, found none "
                             f"(arrays here: {', '.join(sorted(arrays)) or 'none'})")
    tactile = arrays["tactile"]
    if tactile.ndim not in (3, 4) or (tactile.ndim == 4 and tactile.shape[3] != 3):
        raise ValueError(f"{path}: tactile: expected [N, S, M] or [N, S, M, 3], "
                         f"found {list(tactile.shape)}")
    steps = arrays["qpos"].shape[0]
    images = [key for key in arrays if key.startswith(IMAGE_PREFIX)]
    for key in ("t", "action", "qvel", "labels", *images):
        if key in arrays and arrays[key].shape[0] != steps:
            raise ValueError(f"{path}: {key}: expected {steps} steps (as qpos), "
                             f"found {arrays[key].shape[0]}")
    for key in images:
        frames = arrays[key]
        if frames.dtype != np.uint8 or frames.ndim != 4 or frames.shape[3] != 3:
            raise ValueError(f"{path}: {key}: expected uint8 [T, H, W, 3] RGB frames, "
                             f"found {frames.dtype} {list(frames.shape)}")
    for key, width in (("joint_names", arrays["qpos"].shape[1]),
                       ("action_names", arrays["action"].shape[1])):
        if key in arrays and arrays[key].shape != (width,):
            raise ValueError(f"{path}: {key}: expected {width} names (one per column), "
                             f"found shape {list(arrays[key].shape)}")
    if arrays["tactile_t"].shape != (tactile.shape[0],):
        raise ValueError(f"{path}: tactile_t: expected [{tactile.shape[0]}] (one per sample), "
                         f"found {list(arrays['tactile_t'].shape)}")
    return arrays


def write_episode(path, arrays, tactile_rate_hz, control_rate_hz, source):
    """One episode file, atomically: a temporary file beside it, then a rename."""
    temporary = f"{path}.tmp-{os.getpid()}"
    try:
        with h5py.File(temporary, "w") as f:
            f.attrs["sim"] = False
            named = "joint_names" in arrays or "action_names" in arrays
            f.attrs["craft_format"] = NAMES_VERSION if named else SKIN_VERSION
            f.attrs["control_rate_hz"] = control_rate_hz
            f.attrs["tactile_rate_hz"] = tactile_rate_hz
            f.attrs["task"] = os.path.basename(source)
            obs = f.create_group("observations")
            qpos = arrays["qpos"].astype(np.float32)
            obs["qpos"] = qpos
            obs["qvel"] = arrays.get("qvel", np.zeros_like(qpos)).astype(np.float32)
            images = obs.create_group("images")
            for key in sorted(k for k in arrays if k.startswith(IMAGE_PREFIX)):
                # One frame per chunk, as CRAFT writes them: a reader fetches single frames.
                frames = arrays[key]
                images.create_dataset(key[len(IMAGE_PREFIX):], data=frames, compression="gzip",
                                      compression_opts=1, chunks=(1, *frames.shape[1:]))
            obs["tactile"] = arrays["tactile"].astype(np.float32)
            obs["tactile_t"] = arrays["tactile_t"].astype(np.float64)
            obs["t"] = arrays["t"].astype(np.float64)
            if "layout_mm" in arrays:
                obs["tactile_layout_mm"] = arrays["layout_mm"].astype(np.float32)
            if "names" in arrays:
                obs["tactile_names"] = [str(n) for n in arrays["names"]]
            if "joint_names" in arrays:
                obs["joint_names"] = [str(n) for n in arrays["joint_names"]]
            if "action_names" in arrays:
                f["action_names"] = [str(n) for n in arrays["action_names"]]
            f["action"] = arrays["action"].astype(np.float32)
            if "labels" in arrays:
                f.create_group("labels")["affordance"] = arrays["labels"].astype(np.uint8)
        os.replace(temporary, path)
    finally:
        if os.path.exists(temporary):
            os.remove(temporary)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("recordings", nargs="+", help=".npz recordings, one per episode")
    parser.add_argument("--out", required=True, help="dataset folder to write")
    parser.add_argument("--tactile-rate-hz", type=float, default=0.0,
                        help="the skin's nominal rate (default: from tactile_t)")
    parser.add_argument("--control-rate-hz", type=float, default=0.0,
                        help="the control loop's rate (default: from t)")
    args = parser.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    for index, source in enumerate(args.recordings):
        try:
            arrays = load_recording(source)
            tactile_hz = args.tactile_rate_hz or mean_rate_hz(arrays["tactile_t"],
                                                                f"{source}: tactile_t")
            control_hz = args.control_rate_hz or mean_rate_hz(arrays["t"], f"{source}: t")
        except (OSError, ValueError) as error:
            print(f"write_episodes.py: error: {error}", file=sys.stderr)
            return 1
        path = os.path.join(args.out, f"episode_{index:06d}.hdf5")
        write_episode(path, arrays, tactile_hz, control_hz, source)
        print(f"{source} -> {path}: {arrays['tactile'].shape[0]} tactile samples at "
              f"{tactile_hz:.1f} Hz, {arrays['qpos'].shape[0]} steps at {control_hz:.1f} Hz")
    return 0


if __name__ == "__main__":
    sys.exit(main())
