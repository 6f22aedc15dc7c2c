import numpy as np
import pytest

from diffwear_ti.physics.filters import contact_filter, moving_average

DX = 2e-4
X = np.arange(0, 1.0 + DX / 2, DX)
A0 = 7.1e-3
CUT = 2 * A0


def test_volume_kept_and_zero_phase():
    rng = np.random.default_rng(1)
    w = 1e-6 * (1 + 0.3 * np.sin(2 * np.pi * X / 0.07) + 0.2 * rng.standard_normal(X.size))
    f = contact_filter(w, DX, CUT)
    # the volume of the piecewise-linear row (the trapezoidal integral), to round-off
    assert np.trapezoid(f, dx=DX) == pytest.approx(np.trapezoid(w, dx=DX), rel=1e-12)
    long_wave = np.sin(2 * np.pi * (X - 0.5) / 0.1) * np.exp(-(((X - 0.5) / 0.1) ** 2))
    g = contact_filter(long_wave, DX, CUT)
    assert np.argmax(g) == np.argmax(long_wave)  # nothing shifts
    assert np.allclose(g, long_wave, atol=1e-3)


@pytest.mark.parametrize("wavelength", [0.5e-3, 1e-3, 2.5e-3, 5e-3, 10e-3, 0.99 * CUT])
def test_short_waves_removed_by_40_db(wavelength):
    w = np.sin(2 * np.pi * X / wavelength)
    out = contact_filter(w, DX, CUT)
    inner = slice(500, -500)
    assert np.max(np.abs(out[inner])) < 1e-2  # at least 40 dB down


def test_moving_average_leaks():
    # the side lobe of a moving average over 2 a0 at 1.43 times its length passes ~ a fifth
    wavelength = CUT / 1.43
    w = np.sin(2 * np.pi * X / wavelength)
    leak = np.max(np.abs(moving_average(w, DX, CUT)[500:-500]))
    assert 0.15 < leak < 0.25
    assert np.max(np.abs(contact_filter(w, DX, CUT)[500:-500])) < 1e-2


def test_long_waves_pass():
    for wavelength in (2.5 * CUT, 0.07, 0.2):
        w = np.sin(2 * np.pi * X / wavelength)
        out = contact_filter(w, DX, CUT)
        assert np.max(np.abs(out[1000:-1000] - w[1000:-1000])) < 1e-2
