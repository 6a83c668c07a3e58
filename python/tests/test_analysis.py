"""analyze: agreement with the CLI's summary.json and with the loop's closed forms."""

import math

import numpy as np
import pytest

import armlock
from conftest import load_json


@pytest.fixture(scope="module")
def grace():
    return armlock.analyze(armlock.Design.preset("grace-fo"))


def test_lower_ugf_and_margin_equal_the_cli(grace, cli, tmp_path):
    cli("analyze", "--design", "grace-fo", "--out", tmp_path)
    s = load_json(tmp_path / "summary.json")
    for k in ("lower_ugf", "upper_ugf", "min_phase_margin", "gain_margin", "modulus_margin"):
        assert grace.margins[k] == s["delayed"]["margins"][k], k
    assert grace.lower_ugf["phase_margin_deg"] == s["delayed"]["margins"]["lower_ugf"]["phase_margin_deg"]
    # The whole summary: the same content as summary.json.
    assert grace.to_dict() == s


def test_response_arrays_obey_the_loop_algebra(grace):
    f, tau = grace.f, grace.tau_s
    assert grace.L.dtype == np.complex128 and grace.L.shape == f.shape
    # The arm of the delayed loop is 1 - exp(-s tau), s = 2 pi i f.
    arm = 1.0 - np.exp(-2j * math.pi * f * tau)
    np.testing.assert_allclose(grace.T, arm, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(grace.L, grace.G * grace.T, rtol=1e-12)
    np.testing.assert_allclose(grace.sensitivity * (1.0 + grace.L), 1.0, rtol=1e-9)
    np.testing.assert_allclose(grace.G_closed, grace.G * grace.sensitivity, rtol=1e-9)


def test_the_lower_ugf_is_where_abs_l_is_one(grace):
    u = grace.lower_ugf
    a = armlock.analyze("grace-fo", [u["f"]], doppler=False)
    assert abs(abs(a.L[0]) - 1.0) < 1e-6
    # Phase margin: 180 deg minus the distance of arg L from -180 deg.
    pm = 180.0 - abs(np.degrees(np.angle(a.L[0])))
    assert abs(pm - u["phase_margin_deg"]) < 1e-6
    # Delay margin: an extra delay d lowers arg L by 2 pi f d; the margin is the drop that
    # brings arg L down to -180 deg (mod 360).
    drop = math.radians((np.degrees(np.angle(a.L[0])) + 180.0) % 360.0)
    dm = drop / (2 * math.pi * u["f"])
    assert abs(u["delay_margin_s"] - dm) < 1e-6 * dm


def test_table2_is_unstable_with_a_growing_pair():
    a = armlock.analyze("table2", doppler=False)
    assert a.stable is False
    poles = a.growing_poles
    assert poles and all(p["re"] > 0 for p in poles)
    # The closed loop's poles are roots of 1 + L(s): |1 + L| is tiny there.
    assert a.nyquist["encirclements"] > 0


def test_budget_arrays(grace):
    b = grace.budget
    assert set(b) >= {"f", "free_running", "master_laser", "total", "doppler"}
    # The free-running laser noise is the design's power law 40 kHz/sqrt(Hz) / f.
    np.testing.assert_allclose(b["free_running"], 40e3 / b["f"], rtol=1e-12)
    # The total is the root-sum-square of the sources.
    parts = [b[k] for k in b if k not in ("f", "free_running", "total")]
    np.testing.assert_allclose(b["total"], np.sqrt(sum(p**2 for p in parts)), rtol=1e-9)


def test_bad_settings_raise_value_errors():
    with pytest.raises(ValueError, match="f_min"):
        armlock.analyze("grace-fo", f_min=10.0, f_max=1.0)
    with pytest.raises(ValueError, match=r"f\[1\]"):
        armlock.analyze("grace-fo", [1.0, -2.0])
    with pytest.raises(ValueError, match="no such design file"):
        armlock.analyze("no-such-design.toml")
