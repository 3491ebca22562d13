#!/usr/bin/env python3
"""Makes the fuzz harnesses' seed corpora (fuzz/corpus/<harness>/, committed) from valid files:
episodes the simulator generates, .npy files numpy writes, the shipped configs, and a bundle that
`craft export` writes from a tiny trained estimator. docs/fuzzing.md.

Usage: /usr/bin/python3 scripts/fuzz_corpus.py [--craft build/bin/craft] [--out fuzz/corpus]
Needs numpy and a built craft (scripts/build.sh). Rewrites the output folders it makes.
"""
import argparse
import io
import json
import os
import shutil
import struct
import subprocess
import sys
import tempfile

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# fuzz_config's first byte picks the kind, in the harness's order (fuzz/fuzz_config.cpp).
CONFIG_KINDS = ["estimator", "policy", "sim", "sweep", "export", "split", "trainer", "norm_stats",
                "mode_switch", "policy_init", "tensor_shapes", "recovery", "sensor_health",
                "override"]


def write(folder, name, data):
    os.makedirs(folder, exist_ok=True)
    with open(os.path.join(folder, name), "wb") as f:
        f.write(data)


def run(*args, cwd=None):
    subprocess.run(args, check=True, cwd=cwd, stdout=subprocess.DEVNULL)


def pack_bundle(bundle_dir, fix_checksums):
    """A bundle folder as one fuzz_bundle input (fuzz/fuzz_util.h PackedBundle)."""
    out = bytearray([1 if fix_checksums else 0])
    for base, _, files in sorted(os.walk(bundle_dir)):
        for name in sorted(files):
            path = os.path.join(base, name)
            rel = os.path.relpath(path, bundle_dir).encode()
            data = open(path, "rb").read()
            out += bytes([len(rel)]) + rel + struct.pack("<I", len(data)) + data
    return bytes(out)


def npy_seeds(out):
    arrays = {
        "f4_2x3": np.arange(6, dtype="<f4").reshape(2, 3),
        "f8_vector": np.linspace(-1, 1, 5).astype("<f8"),
        "u1_image": np.arange(4 * 5 * 3, dtype="u1").reshape(4, 5, 3),
        "f4_scalar": np.array(3.5, dtype="<f4"),
        "f4_empty": np.zeros((0, 3), dtype="<f4"),
        "f8_special": np.array([np.nan, np.inf, -np.inf, 1e308], dtype="<f8"),
    }
    for name, array in arrays.items():
        for version in [(1, 0), (2, 0), (3, 0)]:
            buffer = io.BytesIO()
            np.lib.format.write_array(buffer, array, version=version)
            write(out, "%s_v%d.npy" % (name, version[0]), buffer.getvalue())


def config_seeds(out, bundle_dir):
    def add(kind, name, text):
        write(out, "%s_%s" % (kind, name), bytes([CONFIG_KINDS.index(kind)]) + text.encode())

    def shipped(path):
        return open(os.path.join(ROOT, path)).read()

    configs = sorted(os.listdir(os.path.join(ROOT, "configs"))) + sorted(
        "fig3/" + f for f in os.listdir(os.path.join(ROOT, "configs/fig3")))
    for rel in configs:
        if not rel.endswith(".json"):
            continue
        text = shipped("configs/" + rel)
        data = json.loads(text)
        kind = data.get("kind") or ("sweep" if "variants" in data else "sim")
        add(kind, rel.replace("/", "_"), text)
        if kind == "estimator":
            add("trainer", rel.replace("/", "_"), json.dumps(data["train"]))
    add("override", "estimator", "train.lr=0.01\n" + shipped("configs/estimator_cwt_cnn.json"))
    add("override", "list", 'model.channels=[4, 8]\n{"model": {"type": "cwt_cnn"}}')
    add("split", "two", json.dumps({"seed": 3, "val_fraction": 0.5,
                                    "train": ["a.hdf5", "b.hdf5"], "val": ["c.hdf5"]}))
    add("norm_stats", "small", json.dumps({
        "qpos": {"mean": [0.0, 1.0], "std": [1.0, 2.0]}, "qvel": {"mean": [], "std": []},
        "action": {"mean": [0.5, 0.5], "std": [0.1, 0.2]}, "sa": {"mean": [0.0], "std": [1.0]}}))
    add("policy_init", "full", json.dumps({"checkpoint": "run/best.pt", "step": 100}))
    add("policy_init", "partial", json.dumps({
        "checkpoint": "run/last.pt", "step": 7, "partial": True, "loaded": ["a"],
        "grown": ["b"], "fresh": ["c"], "unused": ["d"]}))
    add("recovery", "left_arm", shipped("assets/recovery_left_arm.json"))
    manifest = json.load(open(os.path.join(bundle_dir, "manifest.json")))
    add("mode_switch", "bundle", json.dumps(manifest["mode_switch"]))
    add("sensor_health", "bundle", json.dumps(manifest.get("sensor_health", {})))
    add("tensor_shapes", "bundle", json.dumps(manifest["models"]["estimator"]["tensors"]))


def runtime_step_seeds(out):
    """Records of (control, tactile count, extras) bytes: fuzz/fuzz_runtime_step.cpp."""
    nominal = 0x04
    for tone in (0, 12, 31):  # the tactile tone the estimator hears, as extras >> 3
        write(out, "nominal_tone%d" % tone, bytes([nominal, 20, tone << 3]) * 60)
    faults = bytearray()
    for t in range(90):
        control, count, extra = nominal, 20, 5 << 3
        if t % 17 == 5:
            count = 0  # a missing packet
        if t % 23 == 7:
            control |= 0x80  # a NaN in the tactile samples
            faults += bytes([control, count, extra, 1, 3]) + struct.pack("<f", float("nan"))
            continue
        if t % 29 == 9:
            extra |= 0x02  # the clock jumps back
            faults += bytes([control, count, extra]) + struct.pack("<d", -1.0)
            continue
        if t % 31 == 11:
            control |= 0x08  # an early torque reset
        faults += bytes([control, count, extra])
    write(out, "faults", bytes(faults))


def make_bundle(craft, work):
    data, run_dir, bundle = (os.path.join(work, n) for n in ("data", "run", "bundle"))
    run(craft, "-q", "generate", "--out", data, "--episodes", "4", "--no-images", "--torque",
        "both", "--set", "episode_s=4")
    run(craft, "-q", "--threads", "1", "train", "--config",
        os.path.join(ROOT, "configs/estimator_cwt_cnn.json"), "--data", data, "--out", run_dir,
        "--set", "train.epochs=1", "--set", "data.windows_per_class=8", "--set", "data.val_fraction=0.5",
        "--set", "model.channels=[4,8]",
        # A short history and few scales: fuzz_runtime_step reaches the estimator after about
        # 20 steps, and each step is cheap under the sanitizers.
        "--set", "signals.num_scales=8", "--set", "signals.cwt_window_s=0.4",
        "--set", "signals.frame_length_s=0.064", "--set", "signals.frame_hop_s=0.032",
        "--set", "signals.image_height=8", "--set", "signals.image_width=8")
    run(craft, "-q", "export", "--estimator", run_dir, "--out", bundle)
    return bundle


def episode_edit_seeds(out):
    """Edit lists for fuzz_episode (fuzz/fuzz_episode.cpp): none (the valid base), deleting
    each object, a dataset replaced, attributes set."""
    write(out, "valid", b"")
    for i in range(12):
        write(out, "delete_%d" % i, bytes([0, i]))
    write(out, "tactile_f64", bytes([1, 3, 1, 3, 24, 2, 5, 0]))
    write(out, "qpos_nan", bytes([1, 0, 0, 2, 6, 4, 1]) + struct.pack("<d", float("nan")))
    write(out, "labels_i64", bytes([1, 8, 5, 1, 6, 2]) + struct.pack("<dd", 3.0, -1.0))
    write(out, "torque_vlen", bytes([2, 4, 3, 6]) + b"slip!!" + struct.pack("<d", 0.0) + b"\0")
    write(out, "rate_nan", bytes([2, 3, 0, 0]) + struct.pack("<d", float("nan")) + b"\0")
    write(out, "sim_enum", bytes([2, 1, 2, 1]) + b"\1" + struct.pack("<d", 0.0) + b"\0")
    write(out, "format_two", bytes([2, 0, 1, 0]) + struct.pack("<d", 0.0) + b"\2")
    write(out, "rate_pair", bytes([2, 2, 5, 0]) + struct.pack("<d", 50.0) + b"\0")


def episode_seeds(craft, work, out):
    """Short episodes (small seeds mutate faster): tactile only, and one with small images."""
    for name, extra in (("tactile", ["--no-images"]),
                        ("images", ["--set", "image_height=8", "--set", "image_width=8",
                                    "--set", "cameras=[\"global\"]"])):
        data = os.path.join(work, "episodes_" + name)
        run(craft, "-q", "generate", "--out", data, "--episodes", "2", "--torque", "both",
            "--set", "episode_s=0.3", *extra)
        for f in sorted(os.listdir(data)):
            if f.endswith(".hdf5"):
                shutil.copy(os.path.join(data, f), os.path.join(out, name + "_" + f))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--craft", default=os.path.join(ROOT, "build/bin/craft"))
    parser.add_argument("--out", default=os.path.join(ROOT, "fuzz/corpus"))
    args = parser.parse_args()
    harnesses = ["fuzz_episode", "fuzz_episode_file", "fuzz_npy", "fuzz_config", "fuzz_bundle", "fuzz_runtime_step"]
    for h in harnesses:
        shutil.rmtree(os.path.join(args.out, h), ignore_errors=True)
        os.makedirs(os.path.join(args.out, h))
    with tempfile.TemporaryDirectory(prefix="craft-fuzz-corpus-") as work:
        bundle = make_bundle(args.craft, work)
        for fixed in (True, False):
            name = "bundle_fixed" if fixed else "bundle_as_exported"
            write(os.path.join(args.out, "fuzz_bundle"), name, pack_bundle(bundle, fixed))
        episode_seeds(args.craft, work, os.path.join(args.out, "fuzz_episode_file"))
        config_seeds(os.path.join(args.out, "fuzz_config"), bundle)
    npy_seeds(os.path.join(args.out, "fuzz_npy"))
    runtime_step_seeds(os.path.join(args.out, "fuzz_runtime_step"))
    episode_edit_seeds(os.path.join(args.out, "fuzz_episode"))
    for h in harnesses:
        folder = os.path.join(args.out, h)
        size = sum(os.path.getsize(os.path.join(folder, f)) for f in os.listdir(folder))
        print("%s: %d seeds, %d bytes" % (h, len(os.listdir(folder)), size))


if __name__ == "__main__":
    sys.exit(main())
