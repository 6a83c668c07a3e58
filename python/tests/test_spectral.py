"""asd: white-noise levels against sqrt(2 sigma^2 / fs) with chi-square tolerances."""

import math

import numpy as np
import pytest

import armlock

FS = 10.0
SIGMA = 3.0
LEVEL = math.sqrt(2.0 * SIGMA**2 / FS)  # one-sided white-noise ASD


@pytest.fixture(scope="module")
def white():
    return np.random.default_rng(20261215).normal(0.0, SIGMA, 1 << 18)


def test_welch_white_noise_level(white):
    s = armlock.asd(white, FS, "welch", nperseg=1024, full=True)
    # Bins 1 .. N/2-1 (DC and Nyquist carry the detrend and half the dof).
    psd, k = s["psd"][1:-1], s["eff_averages"][1:-1]
    ratio = psd / LEVEL**2
    # Each bin's PSD is chi-square with 2 K_eff dof about the level: relative sd 1/sqrt(K).
    # Hann bins overlap by the ENBW (1.5 bins), so M bins hold M/1.5 independent ones.
    m_indep = len(ratio) / s["enbw_hz"][0] * s["resolution_hz"][0]
    sd_mean = math.sqrt(np.mean(1.0 / k) / m_indep)
    assert abs(ratio.mean() - 1.0) < 5.0 * sd_mean, (ratio.mean(), sd_mean)
    # The bins' own scatter is the chi-square's.
    assert abs(ratio.std() - math.sqrt(np.mean(1.0 / k))) < 0.2 * math.sqrt(np.mean(1.0 / k))
    f, a = armlock.asd(white, FS, "welch", nperseg=1024)
    np.testing.assert_array_equal(f, s["f"])
    np.testing.assert_allclose(a**2, s["psd"], rtol=1e-15)


def test_lpsd_white_noise_level_per_bin(white):
    s = armlock.asd(white, FS, "lpsd", jdes=200, kdes=100, full=True)
    keep = s["eff_averages"] >= 20
    psd, k = s["psd"][keep], s["eff_averages"][keep]
    assert keep.sum() > 100
    # Each bin: nu = 2 K_eff dof. Wilson-Hilferty 99.9 % two-sided limits (z = 3.29).
    nu = 2.0 * k
    z = 3.29
    a = 2.0 / (9.0 * nu)
    hi = (1.0 - a + z * np.sqrt(a)) ** 3
    lo = (1.0 - a - z * np.sqrt(a)) ** 3
    r = psd / LEVEL**2
    outside = np.mean((r > hi) | (r < lo))
    # 0.1 % expected; neighbouring LPSD bins share data, so allow a generous count.
    assert outside < 0.02, outside
    # Averaged over bins (fully correlated bound: the mean sd is at most the mean of sds).
    assert abs(r.mean() - 1.0) < 5.0 * np.mean(1.0 / np.sqrt(k))
    assert np.all(np.diff(s["f"]) > 0)


def test_rate_and_series_errors():
    with pytest.raises(ValueError, match="sample rate"):
        armlock.asd(np.ones(100), -1.0)
    with pytest.raises(ValueError, match=r"series\[3\]"):
        armlock.asd(np.array([1.0, 2.0, 3.0, np.nan] * 64), 1.0)
    with pytest.raises(ValueError, match="method"):
        armlock.asd(np.ones(100), 1.0, "bartlett")
    with pytest.raises(ValueError, match="window"):
        armlock.asd(np.ones(100), 1.0, window="triangle")


def test_non_contiguous_input_is_accepted(white):
    x = white[: 1 << 14]
    f1, a1 = armlock.asd(x[::2], FS / 2, "welch", nperseg=256)
    f2, a2 = armlock.asd(np.ascontiguousarray(x[::2]), FS / 2, "welch", nperseg=256)
    np.testing.assert_array_equal(a1, a2)
