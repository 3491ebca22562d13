#!/usr/bin/env python3
"""Reproduce one runtime step's action from a recorded episode with the bundle's policy.onnx.

    PYTHONPATH=build/python /usr/bin/python3 examples/onnx/step_from_episode.py \\
        BUNDLE EPISODE.hdf5 [--step T]

The bundle must be exported with --onnx and one fresh chunk per step, so that a step's action
is the first action of that step's query (docs/export.md):

    craft export ... --onnx --set policy.n_action_steps=1 --set policy.temporal_ensemble=false \\
        --set policy.prefetch_steps=0

It steps craft.Runtime (the libtorch weights) through the episode up to step T, then prepares
the ONNX inputs of step T by hand, exactly as the manifest's "onnx" entry says (qpos and qvel
standardised, the SA images per sensor, z from the runtime, each camera frame cropped, resized
with OpenCV and normalised), runs policy.onnx under ONNX Runtime, unnormalises the first action
and prints how far it is from the runtime's. ONNX Runtime runs through node here
(scripts/ort_run.mjs), as Debian has no python3-onnxruntime; with the onnxruntime wheel it is
`onnxruntime.InferenceSession(path).run(["actions"], feeds)[0]`.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

import cv2
import numpy as np

import craft

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def prepare_image(frame, spec):
    """uint8 [H0, W0, 3] -> float32 [3, H, W], as the manifest's image entry says."""
    h0, w0 = frame.shape[:2]

    def edge(fraction, size):  # C's llround: halves away from zero
        return int(min(max(np.floor(fraction * size + 0.5), 0), size))

    top, left, bottom, right = spec["crop"]
    crop = frame[edge(top, h0):edge(bottom, h0), edge(left, w0):edge(right, w0)]
    h, w = spec["resize_to"]
    if crop.shape[:2] != (h, w):
        shrink = h < crop.shape[0] and w < crop.shape[1]
        crop = cv2.resize(np.ascontiguousarray(crop), (w, h),
                          interpolation=cv2.INTER_AREA if shrink else cv2.INTER_LINEAR)
    x = crop.astype(np.float32) / np.float32(255.0)
    x = (x - np.float32(spec["mean"])) / np.float32(spec["std"])
    return x.transpose(2, 0, 1)


def standardize(x, spec):
    return (np.asarray(x, np.float32) - np.float32(spec["mean"])) / np.float32(spec["std"])


def run_until(runtime, episode, step, signals):
    """The runtime's results for steps 0..step, and the SA images of `step` from a stream with
    the bundle's transform settings (`signals`), fed the same samples."""
    ends = episode.tactile_step_ends()
    stream = craft.TactileStream(signals, runtime.info.tactile_rate_hz)
    runtime.reset()
    results, sa = [], None
    for t in range(step + 1):
        samples = episode.tactile[(ends[t - 1] if t else 0):ends[t]]
        sa = stream.step(samples).sa_images
        results.append(runtime.step(
            episode.t[t] if episode.t is not None else t / runtime.info.control_rate_hz,
            episode.qpos[t], qvel=None if episode.qvel is None else episode.qvel[t],
            tactile=samples, images={n: f[t] for n, f in episode.images.items()}))
    return results, sa


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("bundle")
    ap.add_argument("episode")
    ap.add_argument("--step", type=int, default=-1, help="control step (default: the last)")
    args = ap.parse_args()
    with open(os.path.join(args.bundle, "manifest.json")) as f:
        policy = json.load(f)["models"]["policy"]
    if not policy.get("onnx"):
        sys.exit(f"{args.bundle}: expected a bundle exported with --onnx and a learned policy")
    if policy["n_action_steps"] != 1 or policy["temporal_ensemble"] or policy["prefetch_steps"]:
        sys.exit(f"{args.bundle}: expected one fresh chunk per step (export with --set "
                 "policy.n_action_steps=1 --set policy.temporal_ensemble=false --set "
                 "policy.prefetch_steps=0), found "
                 f"n_action_steps {policy['n_action_steps']}, temporal_ensemble "
                 f"{policy['temporal_ensemble']}, prefetch_steps {policy['prefetch_steps']}")
    episode = craft.read_episode(args.episode)
    step = args.step if args.step >= 0 else episode.num_steps - 1
    # Offline: no deadline to keep, and no recovery to take the arm from the policy.
    runtime = craft.Runtime(args.bundle, deadline_ms=1e6, recovery=False)
    with open(os.path.join(args.bundle, "estimator", "config.json")) as f:
        signals = json.load(f)["signals"]
    results, sa = run_until(runtime, episode, step, signals)
    result = results[step]
    if result.mode != "policy" or result.flags:
        sys.exit(f"step {step}: the runtime did not query the policy (mode {result.mode}, "
                 f"flags {result.flags}); pick another --step")

    io = {entry["name"]: entry for entry in policy["onnx"]["inputs"]}
    feeds = {"qpos": standardize(episode.qpos[step], io["qpos"])}
    if "qvel" in io:
        feeds["qvel"] = standardize(episode.qvel[step], io["qvel"])
    if "sa" in io:
        s = io["sa"]
        x = (sa - np.float32(s["mean"])[:, None, None]) / np.float32(s["std"])[:, None, None]
        feeds["sa"] = x[:, None]  # [sa_sensors, sa_channels = 1, H, W]
    if "affordance" in io:
        from_ = {e["name"]: e for e in policy["inputs"]}["affordance"]["from"]
        one_hot = from_ == "one_hot"  # else the smoothed probabilities
        feeds["affordance"] = (np.eye(3, dtype=np.float32)[result.z] if one_hot
                               else np.asarray(result.z_smoothed, np.float32))
    for camera in policy["cameras"]:
        feeds["image_" + camera] = prepare_image(episode.images[camera][step],
                                                 io["image_" + camera])

    with tempfile.TemporaryDirectory() as tmp:
        os.makedirs(os.path.join(tmp, "in"))
        for name, x in feeds.items():  # add the batch dimension
            np.save(os.path.join(tmp, "in", name + ".npy"), np.ascontiguousarray(x[None], np.float32))
        subprocess.run(["node", os.path.join(ROOT, "scripts", "ort_run.mjs"),
                        os.path.join(args.bundle, policy["onnx"]["file"]),
                        os.path.join(tmp, "in"), os.path.join(tmp, "out")], check=True)
        chunk = np.load(os.path.join(tmp, "out", "actions.npy"))[0]  # [chunk_size, action_dim]

    out = policy["onnx"]["outputs"][0]  # "actions"
    action = chunk[0] * np.float32(out["std"]) + np.float32(out["mean"])
    if policy["action_frame"] == "relative":
        action = action + np.asarray(episode.qpos[step], np.float32)
    err = float(np.abs(action - result.action).max())
    print(f"step {step}: ONNX action vs the runtime's: max abs difference {err:.3g} rad")
    print("onnx   ", np.array2string(action[:4], precision=5), "...")
    print("runtime", np.array2string(np.asarray(result.action[:4]), precision=5), "...")
    return 0 if err <= 1e-4 else 1


if __name__ == "__main__":
    sys.exit(main())
