#!/usr/bin/python3
"""scipy references for tests/signals: Butterworth band-pass design and filtering.

Usage: signals_scipy.py butter ORDER LOW_HZ HIGH_HZ FS_HZ INPUT.npy OUT_DIR
Writes OUT_DIR/{sos,zi,sosfilt,sosfiltfilt}.npy (float64) for scipy.signal's
butter(ORDER, [LOW, HIGH], 'bandpass', fs=FS, output='sos'), sosfilt_zi, sosfilt and
sosfiltfilt (default odd padding) of the 1-D signal in INPUT.npy.
Run with Debian's /usr/bin/python3 (python3-scipy 1.10).
"""
import os
import sys

import numpy as np
from scipy import signal


def main(argv):
    if len(argv) != 8 or argv[1] != "butter":
        sys.exit(__doc__)
    order, low, high, fs = int(argv[2]), float(argv[3]), float(argv[4]), float(argv[5])
    x = np.load(argv[6]).astype(np.float64)
    out = argv[7]
    sos = signal.butter(order, [low, high], "bandpass", fs=fs, output="sos")
    np.save(os.path.join(out, "sos.npy"), sos)
    np.save(os.path.join(out, "zi.npy"), signal.sosfilt_zi(sos))
    np.save(os.path.join(out, "sosfilt.npy"), signal.sosfilt(sos, x))
    np.save(os.path.join(out, "sosfiltfilt.npy"), signal.sosfiltfilt(sos, x))


if __name__ == "__main__":
    main(sys.argv)
