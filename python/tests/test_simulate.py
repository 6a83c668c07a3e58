"""simulate and Run.load: bit-identity with the CLI, and the loop's suppression."""

import hashlib
import math

import numpy as np
import pytest

import armlock
from conftest import load_json, load_npz


def same_bits(a, b):
    """Bit-identical (NaN channels included: the econ model has no repeater)."""
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def test_econ_run_is_bit_identical_to_the_cli(cli, tmp_path):
    cli("simulate", "--model", "econ", "--duration", "300", "--seed", "4", "--out", tmp_path)
    ref = load_npz(tmp_path / "run.npz")
    run = armlock.simulate("grace-fo", model="econ", duration=300.0, seed=4)
    assert run.completed and run.status == "complete"
    assert set(ref) == {"t", *run.names}
    assert same_bits(run.t, ref["t"])
    for name in run.names:
        assert same_bits(run[name], ref[name]), name
    m = load_json(tmp_path / "manifest.json")
    for k in ("save_rate_hz", "decimator_delay_s", "samples_simulated", "samples_saved",
              "sample_rate_hz", "lock_time_s", "guard_hz", "doppler", "design"):
        assert run.manifest[k] == m[k], k
    # The master statistics agree to rounding (the writer sums in another order).
    for k, v in m["master"].items():
        assert math.isclose(run.manifest["master"][k], v, rel_tol=1e-9, abs_tol=1e-9), k


def test_hifi_full_rate_and_loaded_run_match_the_cli(cli, tmp_path):
    cli("simulate", "--model", "hifi", "--duration", "0.05", "--seed", "5", "--out", tmp_path)
    ref = load_npz(tmp_path / "run.npz")
    run = armlock.simulate("grace-fo", model="hifi", duration=0.05, seed=5)
    assert run.save_rate == 100e3 and len(run) == 5000
    loaded = armlock.Run.load(tmp_path)
    for name in ["t", *run.names]:
        assert same_bits(run[name], ref[name]), name
        assert same_bits(loaded[name], ref[name]), name
    assert loaded.manifest == load_json(tmp_path / "manifest.json")


def test_out_writes_the_cli_files(cli, tmp_path):
    cli("simulate", "--model", "econ", "--duration", "50", "--seed", "2", "--out", tmp_path / "cli")
    armlock.simulate("grace-fo", model="econ", duration=50.0, seed=2, out=tmp_path / "py")
    digest = lambda p: hashlib.sha256(p.read_bytes()).hexdigest()
    assert digest(tmp_path / "py" / "run.npz") == digest(tmp_path / "cli" / "run.npz")


def test_ensemble_matches_cli_seeds(cli, tmp_path):
    cli("simulate", "--model", "econ", "--duration", "40", "--seeds", "1..3", "--out", tmp_path)
    runs = armlock.simulate("grace-fo", model="econ", duration=40.0, seeds=[1, 2, 3])
    assert [r.seed for r in runs] == [1, 2, 3]
    loaded = armlock.Run.load_ensemble(tmp_path)
    for r, l in zip(runs, loaded):
        ref = load_npz(tmp_path / f"seed-{r.seed:04d}" / "run.npz")
        assert same_bits(r["master"], ref["master"]) and same_bits(l["master"], ref["master"])
    # Different seeds, different noise.
    assert not np.array_equal(runs[0]["master_free"], runs[1]["master_free"])
    with pytest.raises(ValueError, match="ensemble"):
        armlock.Run.load(tmp_path)


def test_econ_suppression_follows_the_closed_loop():
    """Master laser noise only, no Doppler: the locked master is the free-running noise
    through 1/(1+L), so the ratio of their ASDs is |1/(1+L_econ)|."""
    run = armlock.simulate("grace-fo", model="econ", duration=4000.0, seed=7,
                           master_noise_only=True, doppler=None, save_rate=10.0)
    keep = run.t > 200.0  # well after the lock at 5 ms and its transient
    nperseg = 1 << 12
    locked = armlock.asd(run["master"][keep], run.save_rate, "welch", nperseg=nperseg, full=True)
    free = armlock.asd(run["master_free"][keep], run.save_rate, "welch", nperseg=nperseg, full=True)
    f = locked["f"]
    band = (f >= 0.05) & (f <= 2.0)
    measured = locked["asd"][band] / free["asd"][band]
    expected = np.abs(armlock.analyze("grace-fo", f[band], doppler=False).econ.sensitivity)
    # Band averages over octaves; per bin the PSD's relative sd is 1/sqrt(K) for each
    # estimate, so the ratio of ASDs has at most sd 1/sqrt(K) (uncorrelated worst case).
    k = locked["eff_averages"][band]
    edges = 0.05 * 2.0 ** np.arange(0, 6)
    fb = f[band]
    checked = 0
    for lo, hi in zip(edges[:-1], edges[1:]):
        sel = (fb >= lo) & (fb < hi)
        if sel.sum() < 4:
            continue
        r = np.mean(measured[sel] / expected[sel])
        tol = 5.0 * math.sqrt(np.mean(1.0 / k[sel]) / sel.sum() * 1.5)
        assert abs(r - 1.0) < tol, (lo, hi, r, tol)
        checked += 1
    assert checked >= 4
    # The loop suppresses: the locked master is far below the free-running laser.
    assert np.median(measured) < 0.1


def test_doppler_array_and_bad_input():
    d = np.full(2000, 1e3)  # a constant 1 kHz one-way Doppler at 10 Hz
    run = armlock.simulate("grace-fo", duration=20.0, doppler=d, master_noise_only=True)
    # After the decimator has forgotten the step at t = 0 (its ringing).
    np.testing.assert_allclose(run["doppler"][run.t > 10.0], 2e3, rtol=1e-9)
    assert run.manifest["doppler"]["source"] == "numpy array"
    with pytest.raises(ValueError, match="model"):
        armlock.simulate("grace-fo", model="lisa")
    with pytest.raises(ValueError, match="duration"):
        armlock.simulate("grace-fo", duration=-1.0)
    with pytest.raises(ValueError, match="save_rate"):
        armlock.simulate("grace-fo", duration=1.0, save_rate="fast")
    with pytest.raises(ValueError, match="doppler"):
        armlock.simulate("grace-fo", duration=1.0, doppler=np.array([np.nan, 1.0]))
    with pytest.raises(FileNotFoundError):
        armlock.Run.load("/nonexistent/run")


def test_diverging_run_is_returned_partial_with_a_warning():
    with pytest.warns(RuntimeWarning):
        run = armlock.simulate("table2", model="econ", duration=3000.0, guard=1e7)
    assert not run.completed and "diverged" in run.status
    assert len(run) > 0


def test_the_gil_is_released_during_a_run():
    import threading
    import time

    ticks = []
    stop = threading.Event()

    def ticker():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.01)

    th = threading.Thread(target=ticker)
    th.start()
    t0 = time.perf_counter()
    armlock.simulate("grace-fo", model="econ", duration=2000.0, seed=1, doppler=None)
    wall = time.perf_counter() - t0
    stop.set()
    th.join()
    during = [t for t in ticks if t0 < t < t0 + wall]
    # A thread holding the GIL would have starved the ticker for the whole run.
    assert wall < 0.2 or len(during) > 0.3 * wall / 0.01


CTRL_C = """
import os, signal, sys, threading, time
import armlock
threading.Timer(1.0, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
t0 = time.perf_counter()
try:
    armlock.simulate("grace-fo", model="econ", duration=1e6, seed=1, doppler=None)
    print("not interrupted")
except KeyboardInterrupt as e:
    r = e.run
    print(time.perf_counter() - t0, r.completed, r.status, len(r), r.manifest["duration_simulated_s"])
"""


def test_ctrl_c_stops_the_run_and_keeps_what_was_simulated():
    import subprocess
    import sys

    p = subprocess.run([sys.executable, "-c", CTRL_C], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    wall, completed, *rest = p.stdout.split()
    assert completed == "False" and "interrupted" in p.stdout
    # Stopped within a second of the signal (the run alone would take minutes).
    assert float(wall) < 3.0
    simulated = float(rest[-1])
    assert 0 < simulated < 1e6 and int(rest[-2]) > 0


def test_progress_reports_samples_summed_over_seeds():
    calls = []
    armlock.simulate("grace-fo", model="econ", duration=500.0, seeds=[1, 2],
                     progress=lambda done, total: calls.append((done, total)))
    total = 2 * 500 * 4000
    assert calls and all(t == total for _, t in calls)
    done = [d for d, _ in calls]
    assert done == sorted(done) and done[-1] == total

    def boom(done, total):
        raise ValueError("stop here")

    with pytest.raises(ValueError, match="stop here"):
        armlock.simulate("grace-fo", model="econ", duration=1e5, doppler=None, progress=boom)
