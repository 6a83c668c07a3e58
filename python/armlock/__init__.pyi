"""Type stubs of the armlock package."""

import os
from typing import Any, Callable, Dict, List, Literal, Optional, Sequence, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

from ._armlock import Design as Design
from ._armlock import InputError as InputError
from ._armlock import RunError as RunError
from ._armlock import __version__ as __version__
from ._armlock import presets as presets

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
    "doppler",
    "judge",
    "presets",
    "simulate",
    "__version__",
]

_Path = Union[str, os.PathLike[str]]
_DesignLike = Union[Design, str, os.PathLike[str]]
_F64 = npt.NDArray[np.float64]
_C128 = npt.NDArray[np.complex128]

class LoopResponse:
    def __init__(self, d: Dict[str, _F64]) -> None: ...
    f: _F64
    G: _C128
    T: _C128
    L: _C128
    sensitivity: _C128
    G_closed: _C128

class Analysis:
    def __init__(self, raw: Dict[str, Any]) -> None: ...
    delayed: LoopResponse
    econ: Optional[LoopResponse]
    budget: Dict[str, _F64]
    @property
    def f(self) -> _F64: ...
    @property
    def G(self) -> _C128: ...
    @property
    def T(self) -> _C128: ...
    @property
    def L(self) -> _C128: ...
    @property
    def sensitivity(self) -> _C128: ...
    @property
    def G_closed(self) -> _C128: ...
    @property
    def design(self) -> str: ...
    @property
    def tau_s(self) -> float: ...
    @property
    def margins(self) -> Dict[str, Any]: ...
    @property
    def lower_ugf(self) -> Optional[Dict[str, Any]]: ...
    @property
    def upper_ugf(self) -> Optional[Dict[str, Any]]: ...
    @property
    def crossings(self) -> List[Dict[str, Any]]: ...
    @property
    def stable(self) -> Optional[bool]: ...
    @property
    def nyquist(self) -> Optional[Dict[str, Any]]: ...
    @property
    def growing_poles(self) -> List[Dict[str, Any]]: ...
    @property
    def econ_report(self) -> Optional[Dict[str, Any]]: ...
    @property
    def doppler_pulling(self) -> Optional[Dict[str, Any]]: ...
    @property
    def requirements(self) -> List[Dict[str, Any]]: ...
    def to_dict(self) -> Dict[str, Any]: ...

def analyze(
    design: _DesignLike = "grace-fo",
    f: Optional[Union[Sequence[float], _F64]] = None,
    *,
    doppler: bool = True,
    f_min: float = 1e-5,
    f_max: float = 1e5,
    per_decade: int = 200,
    requirements: Optional[_Path] = None,
) -> Analysis: ...
def judge(
    design: _DesignLike = "grace-fo",
    requirements: Optional[_Path] = None,
    *,
    doppler: bool = True,
) -> List[Dict[str, Any]]: ...

class Run:
    def __init__(self, raw: Dict[str, Any]) -> None: ...
    t: _F64
    channels: Dict[str, _F64]
    manifest: Dict[str, Any]
    @classmethod
    def load(cls, path: _Path) -> Run: ...
    @classmethod
    def load_ensemble(cls, path: _Path) -> List[Run]: ...
    @property
    def names(self) -> List[str]: ...
    @property
    def save_rate(self) -> float: ...
    @property
    def seed(self) -> int: ...
    @property
    def model(self) -> str: ...
    @property
    def completed(self) -> bool: ...
    @property
    def status(self) -> str: ...
    @property
    def lock_time(self) -> Optional[float]: ...
    def __getitem__(self, name: str) -> _F64: ...
    def __len__(self) -> int: ...
    def asd(self, channel: str = "master", **kwargs: Any) -> Tuple[_F64, _F64]: ...

@overload
def simulate(
    design: _DesignLike = "grace-fo",
    model: str = "econ",
    duration: Optional[float] = None,
    seed: int = 1,
    *,
    seeds: None = None,
    save_rate: Union[None, float, str] = None,
    doppler: Union[None, str, os.PathLike[str], Sequence[float], _F64] = "shipped",
    doppler_dt: float = 0.1,
    doppler_start: float = 0.0,
    laser_noise: bool = True,
    shot_noise: bool = True,
    master_noise_only: bool = False,
    open_loop: bool = False,
    guard: Optional[float] = None,
    out: Optional[_Path] = None,
    csv: bool = False,
    progress: Optional[Callable[[int, int], Any]] = None,
) -> Run: ...
@overload
def simulate(
    design: _DesignLike = "grace-fo",
    model: str = "econ",
    duration: Optional[float] = None,
    seed: int = 1,
    *,
    seeds: Sequence[int],
    save_rate: Union[None, float, str] = None,
    doppler: Union[None, str, os.PathLike[str], Sequence[float], _F64] = "shipped",
    doppler_dt: float = 0.1,
    doppler_start: float = 0.0,
    laser_noise: bool = True,
    shot_noise: bool = True,
    master_noise_only: bool = False,
    open_loop: bool = False,
    guard: Optional[float] = None,
    out: Optional[_Path] = None,
    csv: bool = False,
    progress: Optional[Callable[[int, int], Any]] = None,
) -> List[Run]: ...
@overload
def asd(
    x: Union[Sequence[float], _F64],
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
    full: Literal[False] = False,
) -> Tuple[_F64, _F64]: ...
@overload
def asd(
    x: Union[Sequence[float], _F64],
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
    full: Literal[True],
) -> Dict[str, Any]: ...

class Doppler:
    def __init__(self, raw: Dict[str, Any]) -> None: ...
    t: _F64
    one_way: _F64
    dt: float
    source: str
    summary: Dict[str, Any]
    stages: Dict[str, Any]
    @property
    def round_trip(self) -> _F64: ...
    @property
    def rate(self) -> float: ...
    def __len__(self) -> int: ...

def doppler(
    path: Optional[_Path] = None,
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
) -> Doppler: ...
