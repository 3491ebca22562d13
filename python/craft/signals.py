"""The mechanoreceptor transforms of ``craft signal`` on numpy arrays (docs/signals.md).

Inputs are float32 or float64 arrays of any layout, converted once; outputs are float32 arrays of
the shapes ``craft signal`` writes. Bad settings (a band at or above Nyquist, fmin >= fmax, a bad
rate) raise ValueError with the CLI's message.
"""
from ._craft.signals import bandpass, cwt, cwt_frequencies, kde

__all__ = ["cwt", "cwt_frequencies", "bandpass", "kde"]
