"""Type stubs of the Rust extension armlock._armlock (wrapped by the armlock package)."""

import os
from typing import Any, Callable, Dict, List, Optional, Union, final

import numpy as np
import numpy.typing as npt

__all__ = [
    "Design",
    "InputError",
    "RunError",
    "analyze",
    "asd",
    "doppler",
    "load_run",
    "presets",
    "simulate",
    "__version__",
]

__version__: str

class InputError(ValueError):
    """Bad input: the message names the file, key or argument and what was expected."""

class RunError(RuntimeError):
    """A run or computation that started and could not finish."""

@final
class Design:
    """A parsed, validated design (immutable; ``set`` returns a new one)."""

    @staticmethod
    def preset(name: str) -> Design: ...
    @staticmethod
    def from_file(path: Union[str, os.PathLike[str]]) -> Design: ...
    @staticmethod
    def from_toml(text: str, origin: str = "<string>") -> Design: ...
    @staticmethod
    def load(spec: str) -> Design: ...
    def set(self, key: str, value: Any) -> Design: ...
    def to_toml(self) -> str: ...
    def summary(self) -> str: ...
    @property
    def name(self) -> str: ...
    @property
    def description(self) -> str: ...
    @property
    def origin(self) -> str: ...
    @property
    def tau_s(self) -> float: ...
    @property
    def controller(self) -> str: ...
    @property
    def stages(self) -> List[str]: ...
    def __eq__(self, other: object, /) -> bool: ...

def presets() -> List[str]: ...
def analyze(
    design: Union[Design, str, os.PathLike[str]],
    f: Optional[npt.NDArray[np.float64]] = None,
    *,
    doppler: bool = True,
    f_min: float = 1e-5,
    f_max: float = 1e5,
    per_decade: int = 200,
    requirements: Optional[str] = None,
) -> Dict[str, Any]: ...
def judge(
    design: Union[Design, str, os.PathLike[str]],
    requirements: Optional[str] = None,
    *,
    doppler: bool = True,
) -> List[Dict[str, Any]]: ...
def simulate(
    design: Union[Design, str, os.PathLike[str]],
    model: str = "econ",
    duration: Optional[float] = None,
    seed: int = 1,
    *,
    seeds: Optional[List[int]] = None,
    save_rate: Union[None, float, str] = None,
    doppler: Union[None, bool, str, npt.NDArray[np.float64]] = None,
    doppler_dt: float = 0.1,
    doppler_start: float = 0.0,
    laser_noise: bool = True,
    shot_noise: bool = True,
    master_noise_only: bool = False,
    open_loop: bool = False,
    guard: Optional[float] = None,
    out: Optional[str] = None,
    csv: bool = False,
    progress: Optional[Callable[[int, int], Any]] = None,
) -> Union[Dict[str, Any], List[Dict[str, Any]]]: ...
def load_run(dir: Union[str, os.PathLike[str]]) -> Dict[str, Any]: ...
def asd(
    x: npt.NDArray[np.float64],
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
) -> Any: ...
def doppler(
    path: Optional[Union[str, os.PathLike[str]]] = None,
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
) -> Dict[str, Any]: ...
