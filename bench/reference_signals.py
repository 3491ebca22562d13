#!/usr/bin/python3
"""Times the PyWavelets / scipy equivalents of bench/bench_signals.cpp, optionally runs
craft_bench in the same session, and prints both with their ratios (docs/benchmarks.md).

Usage:
  /usr/bin/python3 bench/reference_signals.py [--craft-bench BUILD/bin/craft_bench] [--repeat 30]

Run with Debian's /usr/bin/python3 (python3-pywt 1.1.1, python3-scipy 1.10.1). Python is
pinned to one thread (OMP/OPENBLAS/MKL_NUM_THREADS=1) like craft_bench.
"""
import argparse
import json
import os
import subprocess
import sys
import time

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import numpy as np  # noqa: E402
import pywt  # noqa: E402
from scipy import signal  # noqa: E402


def median_us(fn, repeat, number):
    """Median over `repeat` runs of the mean CPU time of `number` calls, in microseconds.

    CPU time (time.process_time, one thread) rather than wall time, so that a shared, loaded
    machine does not charge other processes' time slices to the measurement; craft_bench's
    cpu_time is compared with it."""
    fn()
    runs = []
    for _ in range(repeat):
        start = time.process_time()
        for _ in range(number):
            fn()
        runs.append((time.process_time() - start) / number * 1e6)
    return float(np.median(runs))


def python_references(repeat):
    rng = np.random.default_rng(1)
    fs = 1000.0
    out = {}
    for n, s in ((1024, 64), (512, 32), (4096, 128)):
        x = np.sin(0.25 * np.arange(n)) + 0.3 * rng.standard_normal(n)
        freqs = np.geomspace(5.0, 150.0, s)
        # cmor1.5-1.0 has centre frequency 1.0, so scale = fs / f.
        scales = 1.0 * fs / freqs
        out[f"pywt.cwt cmor1.5-1.0 fft {n}x{s}"] = median_us(
            lambda: pywt.cwt(x, scales, "cmor1.5-1.0", method="fft"), repeat, 3)
        widths = 6.0 * fs / (2 * np.pi * freqs)
        out[f"scipy.signal.cwt morlet2 {n}x{s}"] = median_us(
            lambda: np.abs(signal.cwt(x, signal.morlet2, widths, w=6.0)), max(3, repeat // 5), 1)
    x = rng.standard_normal(1024)
    sos = signal.butter(4, [5, 150], "bandpass", fs=fs, output="sos")
    out["scipy sosfiltfilt 1024"] = median_us(lambda: signal.sosfiltfilt(sos, x), repeat, 50)
    out["scipy sosfilt 1024"] = median_us(lambda: signal.sosfilt(sos, x), repeat, 50)
    pos = np.array([[0, 0], [4, 0], [-4, 0], [0, 4], [0, -4]], dtype=np.float64)
    val = np.array([1.0, 0.5, 0.25, 2.0, 0.3])
    for g in (32, 64):
        c = -10 + (np.arange(g) + 0.5) * 20 / g
        xx, yy = np.meshgrid(c, c)

        def kde_formula():
            d2 = (xx[None] - pos[:, 0, None, None]) ** 2 + (yy[None] - pos[:, 1, None, None]) ** 2
            return np.tensordot(val, np.exp(-d2 / 18.0), 1) / (2 * np.pi * 9.0)

        out[f"numpy KDE formula 5 -> {g}x{g}"] = median_us(kde_formula, repeat, 20)
        kde = __import__("scipy.stats", fromlist=["gaussian_kde"]).gaussian_kde(pos.T, weights=val)
        grid = np.vstack([xx.ravel(), yy.ravel()])
        out[f"scipy gaussian_kde 5 -> {g}x{g}"] = median_us(lambda: kde(grid), repeat, 20)
    return out


def craft_results(path):
    result = subprocess.run(
        [path, "--benchmark_filter=BM_(Cwt|CwtPlainFft|CwtFrameColumns|Bandpass|BandpassCausal|Kde|TactileStep|TactileStepFrame)/?",
         "--benchmark_repetitions=5", "--benchmark_report_aggregates_only=true",
         "--benchmark_format=json"],
        check=True, capture_output=True, text=True)
    data = json.loads(result.stdout)
    medians = {}
    for b in data["benchmarks"]:
        if b.get("aggregate_name") == "median":
            scale = {"ns": 1e-3, "us": 1.0, "ms": 1e3}[b["time_unit"]]
            medians[b["run_name"]] = b["cpu_time"] * scale
    return medians, data.get("context", {})


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--craft-bench", help="path to craft_bench; run it in the same session")
    parser.add_argument("--repeat", type=int, default=30)
    args = parser.parse_args()
    print(f"pywt {pywt.__version__}, scipy {__import__('scipy').__version__}, numpy {np.__version__}")
    craft = {}
    if args.craft_bench:
        craft, context = craft_results(args.craft_bench)
        print(f"craft_bench: {context.get('num_cpus')} cpus at {context.get('mhz_per_cpu')} MHz")
        for name, us in craft.items():
            print(f"  {name:32s} {us:10.2f} us (CPU time, median of 5)")
    py = python_references(args.repeat)
    print("python references (CPU time, median):")
    for name, us in py.items():
        print(f"  {name:40s} {us:10.2f} us")
    if craft:
        print("ratios (python / craft):")
        pairs = [
            ("BM_Cwt/1024/64", "pywt.cwt cmor1.5-1.0 fft 1024x64"),
            ("BM_Cwt/512/32", "pywt.cwt cmor1.5-1.0 fft 512x32"),
            ("BM_Cwt/4096/128", "pywt.cwt cmor1.5-1.0 fft 4096x128"),
            ("BM_CwtPlainFft/1024/64", "pywt.cwt cmor1.5-1.0 fft 1024x64"),
            ("BM_Bandpass/1024", "scipy sosfiltfilt 1024"),
            ("BM_BandpassCausal/1024", "scipy sosfilt 1024"),
            ("BM_Kde/64", "numpy KDE formula 5 -> 64x64"),
        ]
        for c, p in pairs:
            if c in craft and p in py:
                print(f"  {p:40s} / {c:24s} = {py[p] / craft[c]:8.1f}x")
        if "BM_Cwt/1024/64" in craft and "BM_CwtPlainFft/1024/64" in craft:
            print(f"  plain FFTW / band-limited CWT 1024x64 = "
                  f"{craft['BM_CwtPlainFft/1024/64'] / craft['BM_Cwt/1024/64']:.2f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
