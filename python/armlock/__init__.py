"""armlock: design and simulate arm-locking, with numpy arrays.

Arm-locking stabilises a laser's frequency against the light-travel time of an
inter-spacecraft link (Thorpe & McKenzie 2015, GRACE Follow-On). This package is the
armlock Rust library compiled as a Python extension: the same designs, analysis,
simulations and spectral estimators as the ``armlock`` command line, with numpy arrays
in and out.

>>> import armlock
>>> d = armlock.Design.preset("grace-fo")
>>> a = armlock.analyze(d)
>>> round(a.lower_ugf["f"], 4), a.stable
(0.0295, True)
>>> run = armlock.simulate(d, model="econ", duration=100.0, seed=3)
>>> f, x = armlock.asd(run["master"], run.save_rate)

Bad input raises :class:`InputError` (a ``ValueError``) with the CLI's message.
"""

from __future__ import annotations

import os
import warnings
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _armlock
from ._armlock import Design, InputError, RunError, __version__, presets

__all__ = [
    "Analysis",
    "Design",
    "Doppler",
    "InputError",
    "LoopResponse",
    "Run",
    "RunError",
    "analyze",
    "asd",
    "judge",
    "doppler",
    "presets",
    "simulate",
    "__version__",
]

PathLike = Union[str, "os.PathLike[str]"]
DesignLike = Union[Design, str, "os.PathLike[str]"]


class LoopResponse:
    """A loop's frequency response on a grid (complex128 arrays, one value per ``f``).

    ``G`` is the controller, ``T`` the arm (``1 - exp(-s tau)`` for the delayed loop),
    ``L = G T`` the open loop, ``sensitivity = 1/(1+L)`` the suppression of laser noise and
    ``G_closed = G/(1+L)`` the response to a Doppler or sensing error.
    """

    __slots__ = ("f", "G", "T", "L", "sensitivity", "G_closed")

    def __init__(self, d: Dict[str, np.ndarray]):
        self.f: np.ndarray = d["f"]
        self.G: np.ndarray = d["G"]
        self.T: np.ndarray = d["T"]
        self.L: np.ndarray = d["L"]
        self.sensitivity: np.ndarray = d["sensitivity"]
        self.G_closed: np.ndarray = d["G_closed"]

    def __repr__(self) -> str:
        return f"LoopResponse({len(self.f)} points, {self.f[0]:.3g}..{self.f[-1]:.3g} Hz)"


class Analysis:
    """The exact-delay analysis of a design (what ``armlock analyze`` computes).

    Arrays (delayed loop, on ``f``): ``f``, ``G``, ``T``, ``L``, ``sensitivity``,
    ``G_closed``; the economized loop's in ``econ`` (a :class:`LoopResponse`, or ``None``).
    Figures of merit: ``lower_ugf`` and ``upper_ugf`` (dicts with ``f``,
    ``phase_margin_deg``, ``delay_margin_s``, ...), ``crossings``, ``margins`` (every
    figure), ``stable`` (the Nyquist verdict; ``None`` if it was refused),
    ``growing_poles`` (right-half-plane closed-loop poles of an unstable loop), ``budget``
    (noise budget curves in Hz/sqrt(Hz), with their ``f``), ``doppler_pulling``.
    :meth:`to_dict` is the content of the CLI's summary.json.
    """

    def __init__(self, raw: Dict[str, Any]):
        self._summary: Dict[str, Any] = raw["summary"]
        self.delayed = LoopResponse(raw["delayed"])
        self.econ: Optional[LoopResponse] = (
            LoopResponse(raw["econ"]) if raw["econ"] is not None else None
        )
        self.budget: Dict[str, np.ndarray] = raw["budget"]

    # The delayed loop's arrays, the usual ones, directly on the analysis.
    @property
    def f(self) -> np.ndarray:
        """Frequencies of the response arrays, Hz."""
        return self.delayed.f

    @property
    def G(self) -> np.ndarray:
        """The master controller G(2 pi i f)."""
        return self.delayed.G

    @property
    def T(self) -> np.ndarray:
        """The arm, 1 - exp(-2 pi i f tau)."""
        return self.delayed.T

    @property
    def L(self) -> np.ndarray:
        """The open loop L = G T."""
        return self.delayed.L

    @property
    def sensitivity(self) -> np.ndarray:
        """The closed loop's noise suppression 1/(1+L)."""
        return self.delayed.sensitivity

    @property
    def G_closed(self) -> np.ndarray:
        """The response to a Doppler or sensing error, G/(1+L)."""
        return self.delayed.G_closed

    @property
    def design(self) -> str:
        """The design's name."""
        return self._summary["design"]

    @property
    def tau_s(self) -> float:
        """Round-trip delay, s."""
        return self._summary["tau_s"]

    @property
    def margins(self) -> Dict[str, Any]:
        """Every figure of merit of the delayed loop (as in summary.json)."""
        return self._summary["delayed"]["margins"]

    @property
    def lower_ugf(self) -> Optional[Dict[str, Any]]:
        """The lowest unity-gain crossing (``f``, ``phase_margin_deg``, ...), or None."""
        return self.margins["lower_ugf"]

    @property
    def upper_ugf(self) -> Optional[Dict[str, Any]]:
        """The highest unity-gain crossing, or None."""
        return self.margins["upper_ugf"]

    @property
    def crossings(self) -> List[Dict[str, Any]]:
        """Every unity-gain crossing |L| = 1 of the delayed loop."""
        return self.margins["crossings"]

    @property
    def stable(self) -> Optional[bool]:
        """The Nyquist verdict of the delayed loop (None if the criterion was refused)."""
        v = self._summary["delayed"]["nyquist"]
        return None if v is None else bool(v["stable"])

    @property
    def nyquist(self) -> Optional[Dict[str, Any]]:
        """The Nyquist count (encirclements, tail bound, ...)."""
        return self._summary["delayed"]["nyquist"]

    @property
    def growing_poles(self) -> List[Dict[str, Any]]:
        """Right-half-plane closed-loop poles (empty for a stable loop)."""
        return self._summary["delayed"]["growing_poles"]["poles"]

    @property
    def econ_report(self) -> Optional[Dict[str, Any]]:
        """The economized loop's report (margins, verdict, poles), if the design has one."""
        return self._summary["econ"]

    @property
    def doppler_pulling(self) -> Optional[Dict[str, Any]]:
        """Doppler pulling estimates (paper eq. 3), if the analysis included the Doppler."""
        return self._summary["doppler_pulling"]

    @property
    def requirements(self) -> List[Dict[str, Any]]:
        """The verdicts of the requirements judged (``analyze --json``'s ``requirements``:
        ``name``, ``key``, ``pass``, ``measured``, ``limit``, ``margin``, ``f``, ``note``);
        empty if none were stated."""
        return self._summary.get("requirements", [])

    def to_dict(self) -> Dict[str, Any]:
        """The analysis as plain data: the content of ``armlock analyze``'s summary.json."""
        import copy

        return copy.deepcopy(self._summary)

    def __repr__(self) -> str:
        u = self.lower_ugf
        ugf = f", lower UGF {u['f']:.4g} Hz, PM {u['phase_margin_deg']:.1f} deg" if u else ""
        return f"Analysis({self.design!r}, stable={self.stable}{ugf})"


def analyze(
    design: DesignLike = "grace-fo",
    f: Optional[Sequence[float]] = None,
    *,
    doppler: bool = True,
    f_min: float = 1e-5,
    f_max: float = 1e5,
    per_decade: int = 200,
    requirements: Optional[PathLike] = None,
) -> Analysis:
    """Analyse a design in the frequency domain with the exact delay (as ``armlock analyze``).

    ``f`` (Hz) is where the response arrays are evaluated; by default the analysis grid
    (``f_min``..``f_max``, ``per_decade`` points per decade, dense around the arm's nulls).
    The margins, the Nyquist verdict and the budget always use the analysis grid.
    ``doppler=False`` skips the Doppler pulling and the budget's Doppler term (as
    ``--no-doppler``). ``requirements`` is a TOML file whose ``[requirements]`` table is
    judged (as ``--requirements``; default: the design's own table): see
    :attr:`Analysis.requirements`.
    """
    fa = None if f is None else np.ascontiguousarray(f, dtype=np.float64).ravel()
    raw = _armlock.analyze(
        design,
        fa,
        doppler=doppler,
        f_min=f_min,
        f_max=f_max,
        per_decade=per_decade,
        requirements=None if requirements is None else os.fspath(requirements),
    )
    return Analysis(raw)


def judge(
    design: DesignLike = "grace-fo",
    requirements: Optional[PathLike] = None,
    *,
    doppler: bool = True,
) -> List[Dict[str, Any]]:
    """The verdicts of a design's requirements, one dict per requirement, as
    ``armlock analyze --json`` lists them under ``requirements``: the file's
    ``[requirements]`` table (default: the design's own), judged on the analysis
    ``armlock analyze`` makes of any design (the grid for one arm, the null-aware scan for
    two arms). ``pass`` says whether it is met; a measurement that does not exist is
    ``None`` with the reason in ``note``.
    """
    return _armlock.judge(
        design,
        None if requirements is None else os.fspath(requirements),
        doppler=doppler,
    )


class Run:
    """A simulation run: time stamps ``t`` (s), channels (Hz) and the manifest.

    Channels by name: ``run["master"]`` or ``run.channels["master"]``; ``run.names`` lists
    them (``master``, ``master_free``, ``error``, ``command``, ``repeater``,
    ``beat_master``, ``beat_repeater``, ``doppler``). ``manifest`` is the run's
    manifest.json as a dict; ``completed`` and ``status`` say whether it ran to the end.
    """

    def __init__(self, raw: Dict[str, Any]):
        self.t: np.ndarray = raw["t"]
        self.channels: Dict[str, np.ndarray] = raw["channels"]
        self.manifest: Dict[str, Any] = raw["manifest"]

    @classmethod
    def load(cls, path: PathLike) -> "Run":
        """Reads a run directory written by ``armlock simulate`` (run.npz, manifest.json)."""
        p = os.fspath(path)
        if os.path.exists(os.path.join(p, "ensemble.json")):
            raise InputError(
                f"{p}: an ensemble directory (ensemble.json): use armlock.Run.load_ensemble"
            )
        return cls(_armlock.load_run(p))

    @classmethod
    def load_ensemble(cls, path: PathLike) -> List["Run"]:
        """Reads every seed of an ensemble written by ``armlock simulate --seeds``."""
        import json

        p = os.fspath(path)
        try:
            with open(os.path.join(p, "ensemble.json")) as fh:
                ens = json.load(fh)
        except FileNotFoundError:
            raise InputError(f"{p}: no ensemble.json: not an ensemble directory") from None
        return [cls(_armlock.load_run(os.path.join(p, r["dir"]))) for r in ens["runs"]]

    @property
    def names(self) -> List[str]:
        """The channel names, in file order."""
        return list(self.channels)

    @property
    def save_rate(self) -> float:
        """Rate of the saved samples, Hz."""
        return float(self.manifest["save_rate_hz"])

    @property
    def seed(self) -> int:
        """The noise seed."""
        return int(self.manifest["seed"])

    @property
    def model(self) -> str:
        """``hifi`` or ``econ``."""
        return self.manifest["model"]

    @property
    def completed(self) -> bool:
        """Whether the run simulated the whole requested duration."""
        return bool(self.manifest["completed"])

    @property
    def status(self) -> str:
        """``complete``, or ``partial: interrupted/diverged/failed ...``."""
        return self.manifest["status"]

    @property
    def lock_time(self) -> Optional[float]:
        """When the loop was closed, s (None: open for the whole run)."""
        return self.manifest.get("lock_time_s")

    def __getitem__(self, name: str) -> np.ndarray:
        if name == "t":
            return self.t
        try:
            return self.channels[name]
        except KeyError:
            raise KeyError(f"no channel {name!r}; channels: {', '.join(self.channels)}") from None

    def __len__(self) -> int:
        return len(self.t)

    def asd(self, channel: str = "master", **kwargs: Any) -> Tuple[np.ndarray, np.ndarray]:
        """:func:`armlock.asd` of one channel at the run's save rate."""
        return asd(self[channel], self.save_rate, **kwargs)

    def __repr__(self) -> str:
        return (
            f"Run(model={self.model!r}, seed={self.seed}, {len(self.t)} samples at "
            f"{self.save_rate:g} Hz, status={self.status!r})"
        )


def _runs(value: Any) -> Union[Run, List[Run]]:
    if isinstance(value, list):
        return [Run(r) for r in value]
    return Run(value)


def simulate(
    design: DesignLike = "grace-fo",
    model: str = "econ",
    duration: Optional[float] = None,
    seed: int = 1,
    *,
    seeds: Optional[Sequence[int]] = None,
    save_rate: Union[None, float, str] = None,
    doppler: Union[None, str, "os.PathLike[str]", Sequence[float], np.ndarray] = "shipped",
    doppler_dt: float = 0.1,
    doppler_start: float = 0.0,
    laser_noise: bool = True,
    shot_noise: bool = True,
    master_noise_only: bool = False,
    open_loop: bool = False,
    guard: Optional[float] = None,
    out: Optional[PathLike] = None,
    csv: bool = False,
    progress: Optional[Callable[[int, int], Any]] = None,
) -> Union[Run, List[Run]]:
    """Simulate a design in the time domain (as ``armlock simulate``) and return the run.

    - ``model``: ``"econ"`` (one round-trip arm, 4 kHz) or ``"hifi"`` (both spacecraft,
      100 kHz); ``duration`` in s (default 10 000 for econ, 10 for hifi).
    - ``seed``: the noise seed; ``seeds=[...]`` runs an ensemble in parallel and returns
      a list of runs, one per seed.
    - ``save_rate``: Hz or ``"full"`` (default: full for hifi up to 10 s, else 10 Hz).
    - ``doppler``: ``"shipped"`` (the embedded GRACE day, the default), ``None`` (no
      Doppler), a ranging file (any format ``armlock doppler`` reads), or an array of
      one-way Doppler in Hz sampled every ``doppler_dt`` s; read from ``doppler_start`` s.
    - ``laser_noise``/``shot_noise``=False switch those sources off;
      ``master_noise_only`` keeps only the master laser's; ``open_loop`` never closes the
      loop; ``guard`` (Hz) is the divergence guard on the lasers' frequency.
    - ``out``: also write the run(s) there exactly as the CLI does (run.npz,
      manifest.json; ``csv=True`` adds run.csv).
    - ``progress``: called as ``progress(done, total)`` (simulation samples, summed over
      the seeds) about every 100 ms and once at the end, e.g. to drive a progress bar; an
      exception it raises stops the runs and propagates.

    The GIL is released while the models run. Ctrl-C stops the run at its next block and
    raises ``KeyboardInterrupt`` whose ``run`` attribute holds what was simulated. A run
    that diverges is returned with ``completed == False`` and a ``RuntimeWarning``.
    """
    if doppler is None:
        dop: Any = False
    elif isinstance(doppler, (str, os.PathLike)):
        dop = os.fspath(doppler)
    else:
        dop = np.ascontiguousarray(doppler, dtype=np.float64).ravel()
    try:
        raw = _armlock.simulate(
            design,
            model,
            duration,
            seed,
            seeds=None if seeds is None else [int(s) for s in seeds],
            save_rate=save_rate,
            doppler=dop,
            doppler_dt=doppler_dt,
            doppler_start=doppler_start,
            laser_noise=laser_noise,
            shot_noise=shot_noise,
            master_noise_only=master_noise_only,
            open_loop=open_loop,
            guard=guard,
            out=None if out is None else os.fspath(out),
            csv=csv,
            progress=progress,
        )
    except KeyboardInterrupt as e:
        if hasattr(e, "run"):
            e.run = _runs(e.run)
        raise
    runs = _runs(raw)
    for r in runs if isinstance(runs, list) else [runs]:
        if not r.completed:
            warnings.warn(f"seed {r.seed}: {r.status}", RuntimeWarning, stacklevel=2)
    return runs


def asd(
    x: Union[Sequence[float], np.ndarray],
    rate: float,
    method: str = "lpsd",
    *,
    window: str = "hann",
    detrend: str = "mean",
    overlap: Optional[float] = None,
    nperseg: Optional[int] = None,
    jdes: int = 1000,
    kdes: int = 100,
    bmin: float = 1.0,
    lmin: int = 0,
    full: bool = False,
) -> Any:
    """Amplitude spectral density of ``x`` sampled at ``rate`` Hz: ``(f, asd)``.

    ``method``: ``"lpsd"`` (log-spaced frequencies, LTPDA's ``jdes``/``kdes``/``bmin``/
    ``lmin``) or ``"welch"`` (``nperseg``; default the largest power of two giving 8
    averages). ``window``: hann, rect, nuttall, bh92 or ``kaiser:BETA``; ``detrend``: none,
    mean or linear per segment; ``overlap``: a fraction (default the window's recommended
    overlap for LPSD, 0.5 for Welch). The ASD is one-sided, in units of ``x`` per sqrt(Hz).
    ``full=True`` returns a dict with the estimator's details (``psd``, ``eff_averages``,
    ``resolution_hz``, ``enbw_hz``, ...).
    """
    xa = np.ascontiguousarray(x, dtype=np.float64).ravel()
    return _armlock.asd(
        xa,
        float(rate),
        method,
        window=window,
        detrend=detrend,
        overlap=overlap,
        nperseg=nperseg,
        jdes=jdes,
        kdes=kdes,
        bmin=bmin,
        lmin=lmin,
        full=full,
    )


class Doppler:
    """A Doppler series from ranging data (what ``armlock doppler`` computes).

    ``t`` (s) and ``one_way`` (Hz) are the final series (low-passed, edges trimmed), at
    ``rate`` Hz; ``round_trip`` is twice one-way (what an arm-locking sensor sees).
    ``stages`` holds the chain's intermediate results and ``summary`` its figures.
    """

    def __init__(self, raw: Dict[str, Any]):
        self.t: np.ndarray = raw["t"]
        self.one_way: np.ndarray = raw["one_way_hz"]
        self.dt: float = raw["dt"]
        self.source: str = raw["source"]
        self.summary: Dict[str, Any] = raw["summary"]
        self.stages: Dict[str, Any] = {
            k: raw[k]
            for k in ("rate_t_s", "range_rate_m_s", "raw_t0_s", "doppler_raw_hz", "t0_s", "fir_taps")
        }

    @property
    def round_trip(self) -> np.ndarray:
        """Round-trip Doppler, Hz (twice one-way)."""
        return 2.0 * self.one_way

    @property
    def rate(self) -> float:
        """Sample rate, Hz."""
        return 1.0 / self.dt

    def __len__(self) -> int:
        return len(self.one_way)

    def __repr__(self) -> str:
        return f"Doppler({self.source!r}, {len(self)} samples at {self.rate:g} Hz)"


def doppler(
    path: Optional[PathLike] = None,
    *,
    format: str = "auto",
    time_col: Optional[str] = None,
    range_col: Optional[str] = None,
    range_rate_col: Optional[str] = None,
    units: Optional[str] = None,
    flagged: str = "use",
    l1b_quantity: str = "range",
    wavelength_nm: float = 1064.0,
    rate_hz: float = 10.0,
    fir_taps: int = 128,
    fir_cutoff_hz: float = 0.3,
) -> Doppler:
    """Ranging data through the paper's Doppler chain (as ``armlock doppler``).

    ``path``: the shipped CSV layout, a CSV with a header, or a GRACE-FO L1B product
    (KBR1B/LRI1B); ``None`` uses the embedded GRACE day 2010-07-27. The options are the
    CLI's (``format``: auto, shipped, csv or l1b; CSV column names and ``units``; L1B
    ``flagged`` use/reject and ``l1b_quantity`` range/range_rate; the chain's wavelength,
    rate and FIR).
    """
    raw = _armlock.doppler(
        None if path is None else os.fspath(path),
        format=format,
        time_col=time_col,
        range_col=range_col,
        range_rate_col=range_rate_col,
        units=units,
        flagged=flagged,
        l1b_quantity=l1b_quantity,
        wavelength_nm=wavelength_nm,
        rate_hz=rate_hz,
        fir_taps=fir_taps,
        fir_cutoff_hz=fir_cutoff_hz,
    )
    return Doppler(raw)
