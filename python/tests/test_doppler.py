"""doppler: the chain on the shipped day, as the CLI computes it."""

import numpy as np
import pytest

import armlock
from conftest import load_json


def test_shipped_day_matches_the_cli(cli, tmp_path):
    cli("doppler", "--out", tmp_path)
    d = armlock.doppler()
    assert d.rate == 10.0 and len(d) > 800_000
    assert d.summary == load_json(tmp_path / "summary.json")["summary"]
    with np.load(tmp_path / "doppler.npz") as z:
        np.testing.assert_array_equal(d.one_way, z["doppler_one_way"])
        np.testing.assert_array_equal(d.stages["range_rate_m_s"], z["range_rate"])
    # Round trip is twice one way; its RMS is the summary's.
    rms = np.sqrt(np.mean(d.round_trip**2))
    assert abs(rms - d.summary["round_trip_rms_hz"]) < 1e-9 * rms
    np.testing.assert_allclose(np.diff(d.t), d.dt, rtol=1e-9)


def test_bad_chain_settings():
    with pytest.raises(ValueError, match="fir_taps"):
        armlock.doppler(fir_taps=1)
    with pytest.raises(ValueError, match="format"):
        armlock.doppler(format="netcdf")
    with pytest.raises(FileNotFoundError):
        armlock.doppler("/nonexistent/range.csv")
