"""The mechanoreceptor transforms of `craft signal` on numpy arrays (docs/signals.md)."""
from typing import Tuple

import numpy as np
import numpy.typing as npt

def cwt(x: npt.ArrayLike, fs_hz: float, fmin_hz: float, fmax_hz: float, num_scales: int,
        omega0: float = 6.0) -> npt.NDArray[np.float32]:
    """Complex Morlet CWT magnitude |W|: x [N] or [B, N] -> float32 [S, N] or [B, S, N].

    Rows are log-spaced frequencies fmin_hz..fmax_hz, ascending (cwt_frequencies()).
    Raises ValueError for fs_hz <= 0, fmin_hz <= 0, fmin_hz >= fmax_hz, fmax_hz >= fs_hz / 2,
    num_scales < 1, omega0 <= 0, or x of another rank or dtype.
    """

def cwt_frequencies(fs_hz: float, fmin_hz: float, fmax_hz: float, num_scales: int,
                    omega0: float = 6.0) -> npt.NDArray[np.float64]:
    """The row frequencies of cwt(), Hz [S], ascending."""

def bandpass(x: npt.ArrayLike, fs_hz: float, low_hz: float, high_hz: float, order: int = 4,
             mode: str = "causal") -> npt.NDArray[np.float32]:
    """Butterworth band-pass (scipy's butter(order, [low, high], 'bandpass', output='sos')).

    x: [N] or [B, N], rows filtered independently; the result has x's shape.
    mode: 'causal' (sosfilt from zero state) or 'zerophase' (sosfiltfilt, odd padding).
    Raises ValueError for order < 1, low_hz <= 0, low_hz >= high_hz, high_hz >= fs_hz / 2 or an
    unknown mode.
    """

def kde(positions_mm: npt.ArrayLike, values: npt.ArrayLike,
        grid: Tuple[int, int] = (32, 32),
        extent: Tuple[float, float, float, float] = (-10.0, 10.0, -10.0, 10.0),
        sigma_mm: float = 3.0) -> npt.NDArray[np.float32]:
    """SA image img(y, x) = sum_m v_m N((x, y); p_m, sigma_mm^2 I).

    positions_mm: [M, 2] (x, y) mm; values: [M] or [B, M]; grid: (H, W); extent: (xmin, xmax,
    ymin, ymax) mm, the pixel edges. Returns float32 [H, W] or [B, H, W], row 0 = ymin.
    """
