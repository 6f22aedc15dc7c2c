"""The contact filter applied to each wear increment (docs/model.md section 6).

Zero phase and volume preserving; it removes every wavelength shorter than the
cut-off (the nominal contact length 2 a0) completely and passes every wavelength
longer than twice the cut-off unchanged, with a raised-cosine transition between.
A moving average over 2 a0 would not do: its side lobes pass about a fifth of the
amplitude at wavelengths below 2 a0.

The increment is extended by its mirror image about its end points before the FFT
(w_0 .. w_{n-1}, w_{n-2} .. w_1: the whole-sample symmetric extension of the DCT-I),
so the section's ends are treated as continuing smoothly (no wrap-around jump). The
extended signal stays symmetric under filtering, and the mean of one period of it is
the trapezoidal integral of the row: the filter keeps exactly the volume of the
piecewise-linear profile that the wear deposits build on the grid's hat functions.
(The extension's length 2n - 2, 10000 for the default grid, is also a fast FFT size.)
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np


def contact_filter_response(wavenumber_1_m, cutoff_wavelength_m):
    """Amplitude response (real, 0..1) at wavenumbers 1/lambda (1/m)."""
    k = np.abs(np.asarray(wavenumber_1_m, dtype=np.float64))
    kc = 1.0 / cutoff_wavelength_m
    ramp = 0.5 * (1.0 + np.cos(np.pi * (k - 0.5 * kc) / (0.5 * kc)))
    return np.where(k <= 0.5 * kc, 1.0, np.where(k >= kc, 0.0, ramp))


def contact_filter(increment_m, dx_m, cutoff_wavelength_m):
    """Low-pass one grid row (or the last axis of an array) of wear depth."""
    if not np.isfinite(cutoff_wavelength_m) or cutoff_wavelength_m <= 0:
        raise ValueError(f"cutoff_wavelength_m: must be finite and > 0, got {cutoff_wavelength_m!r}")
    w = np.asarray(increment_m, dtype=np.float64)
    n = w.shape[-1]
    if n < 3:
        raise ValueError(f"increment_m: needs at least 3 grid points, got {n}")
    extended = np.concatenate([w, w[..., -2:0:-1]], axis=-1)
    period = 2 * n - 2
    spectrum = np.fft.rfft(extended, axis=-1)
    filtered = np.fft.irfft(
        spectrum * _period_response(period, float(dx_m), float(cutoff_wavelength_m)), n=period, axis=-1
    )
    return filtered[..., :n]


@lru_cache(maxsize=16)
def _period_response(period, dx_m, cutoff_wavelength_m):
    """The response at the wavenumbers of one extended row (read-only): a wear loop filters rows of the same
    grid at the same few cut-offs every step."""
    response = contact_filter_response(np.fft.rfftfreq(period, d=dx_m), cutoff_wavelength_m)
    response.flags.writeable = False
    return response


def moving_average(increment_m, dx_m, length_m):
    """A plain centred moving average (for comparison only: it leaks short wavelengths)."""
    points = max(1, round(length_m / dx_m))
    kernel = np.full(points, 1.0 / points)
    w = np.asarray(increment_m, dtype=np.float64)
    return np.convolve(np.pad(w, points, mode="reflect"), kernel, mode="same")[points:-points]
