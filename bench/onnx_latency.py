#!/usr/bin/python3
"""ONNX Runtime's CPU latency against the C++ libtorch forward, in the same run, at one thread:
the policy of configs/act_cpu.json (BM_PolicyQuery's configuration; the network alone,
BM_PolicyForward) and the CWT+CNN estimator of configs/estimator_cwt_cnn.json
(BM_EstimatorStep), both at batch 1.

  /usr/bin/python3 bench/onnx_latency.py [--build build] [--rounds 5]

The ONNX files are traced by the export's own path (python/craft/onnx_export.py) from the
PyTorch mirrors with seeded random weights: latency does not depend on the weights' values.
Each round runs craft_bench's benchmark, then ONNX Runtime (scripts/ort_run.mjs, 1 intra-op
thread, 30 timed runs after a warm-up); the table gives the medians over the rounds.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

import numpy as np
import torch

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "python", "craft"))
import onnx_export  # noqa: E402
import torch_nets  # noqa: E402


def model_section(name):
    with open(os.path.join(ROOT, "configs", name)) as f:
        return json.load(f)["model"]


def policy_graph():
    c = model_section("act_cpu.json")
    net = torch_nets.DETRVAE(c)
    names = ["qpos"] + ["image_" + cam for cam in c["cameras"]]
    inputs = [torch.randn(1, c["qpos_dim"])] + [
        torch.randn(1, 3, c["image_height"], c["image_width"]) for _ in c["cameras"]]
    return onnx_export.PolicyGraph(net, names, c["cameras"]), names, inputs, ["actions"]


def estimator_graph():
    c = model_section("estimator_cwt_cnn.json")
    # [16, 32, 16]: 2 sensors x 2 bands x 4 frames, 32 scales, 16 columns (the default transform).
    net = torch_nets.CwtCnn(16, 32, c["channels"], c["stem_stride"], 3)
    return net, ["scalograms"], [torch.randn(1, 16, 32, 16)], ["logits"]


def export(make, folder):
    torch.manual_seed(0)
    graph, names, inputs, outputs = make()
    graph.eval()
    with torch.no_grad():
        expected = graph(*inputs)
    path = os.path.join(folder, outputs[0] + ".onnx")
    onnx_export.export_graph(graph, names, inputs, outputs, expected, path, 17, 1e-4, "bench")
    in_dir = os.path.join(folder, outputs[0] + "_in")
    os.makedirs(in_dir)
    for name, x in zip(names, inputs):
        np.save(os.path.join(in_dir, name + ".npy"), x.numpy())
    return path, in_dir


def craft_bench_ms(build, benchmark):
    out = subprocess.run([os.path.join(build, "bin", "craft_bench"),
                          f"--benchmark_filter=^{benchmark}(/|$)", "--benchmark_format=json",
                          "--benchmark_min_time=2"],
                         check=True, capture_output=True, text=True,
                         env={**os.environ, "CRAFT_NUM_THREADS": "1"})
    run = json.loads(out.stdout)["benchmarks"][0]
    scale = {"ms": 1.0, "us": 1e-3, "ns": 1e-6}[run["time_unit"]]
    return run["real_time"] * scale


def ort_ms(model, in_dir, folder):
    out = subprocess.run(["node", os.path.join(ROOT, "scripts", "ort_run.mjs"), model, in_dir,
                          os.path.join(folder, "ort_out"), "--threads", "1", "--repeat", "30"],
                         check=True, capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])["median_ms"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    torch.set_num_threads(1)
    rows = [("policy (act_cpu, BM_PolicyForward)", policy_graph, "BM_PolicyForward"),
            ("estimator (cwt_cnn, BM_EstimatorStep)", estimator_graph, "BM_EstimatorStep")]
    with tempfile.TemporaryDirectory(prefix="craft-onnx-bench-") as folder:
        print("| model | C++ libtorch, ms | ONNX Runtime, ms | ORT / libtorch |")
        print("|---|---|---|---|")
        for label, make, benchmark in rows:
            sub = os.path.join(folder, benchmark)
            os.makedirs(sub)
            model, in_dir = export(make, sub)
            cpp, ort = [], []
            for _ in range(args.rounds):
                cpp.append(craft_bench_ms(args.build, benchmark))
                ort.append(ort_ms(model, in_dir, sub))
            c, o = statistics.median(cpp), statistics.median(ort)
            print(f"| {label} | {c:.3f} | {o:.3f} | {o / c:.2f} |", flush=True)


if __name__ == "__main__":
    main()
