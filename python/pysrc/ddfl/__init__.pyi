"""Type stubs of ddfl (the extension ddfl._ddfl)."""

from os import PathLike
from typing import Any, Dict, List, Mapping, Optional, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

__version__: str

Scenario = Union[str, "PathLike[str]", Mapping[str, Any]]

class Controller:
    """ddfl-core's controller of shape (rho, m) in f32 or f64.

    The keywords are the fields of ``ddfl_core::Settings``, named as in the
    TOML ``[controller]`` table (``T``, ``gains``, ``l``, ``mode``,
    ``beta_sign``, ``beta_min``, ``beta_max``, ``excitation`` (a dict with
    ``kind``), ``u_min``, ``u_max``, ...), with the core's defaults. ``m``
    may be left out in robust mode (m = rho + 1, or 3*rho + 3 from
    rho = 3). An unknown keyword raises ``TypeError`` naming it; a bad value raises ``ValueError`` with the
    core's ``ConfigError`` text.
    """

    def __init__(
        self, rho: int = 2, m: Optional[int] = None, scalar: str = "f64", **settings: Any
    ) -> None: ...
    def step(self, y: float) -> float:
        """u(k) for y(k). NaN or ±inf is a faulty sample: the core's safe output."""
    def step_missed(self) -> float:
        """u(k) for a sample that did not arrive."""
    def output(self, y: float) -> float:
        """The latency-split form: u(k) from y(k) at once (then ``update``)."""
    def update(self) -> float:
        """The latency-split form's second half; returns the u it recorded."""
    def reset(self) -> None:
        """Back to the start (a new excitation window)."""
    def restart_excitation(self) -> None:
        """Re-identify beta: a new excitation window."""
    @overload
    def run(self, y: npt.NDArray[np.float64], full: bool = ...) -> npt.NDArray[np.float64]: ...
    @overload
    def run(
        self, y: npt.NDArray[np.float64], full: bool
    ) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.uint8], npt.NDArray[np.float64]]: ...
    @property
    def phase(self) -> str:
        """"exciting", "running", "recovering" or "refused"."""
    @property
    def refusal(self) -> Optional[str]: ...
    @property
    def fault(self) -> Optional[str]:
        """The last sample's fault: "non_finite", "implausible", "missed", "anomaly"."""
    @property
    def beta_hat(self) -> Optional[float]: ...
    @property
    def beta_law(self) -> Optional[float]: ...
    @property
    def beta_filter(self) -> Optional[float]:
        """Robust mode: the β its filter predicts with (None in paper mode)."""
    @property
    def dither_amplitude(self) -> Optional[float]:
        """Robust mode: the amplitude of the dither's next draw (units of u;
        None in paper mode)."""
    @property
    def xi_hat(self) -> Optional[List[float]]: ...
    @property
    def alpha_hat(self) -> Optional[float]: ...
    @property
    def diagnostics(self) -> Dict[str, Union[int, bool]]: ...
    @property
    def settings(self) -> Dict[str, Any]: ...

def simulate(scenario: Scenario) -> Dict[str, Dict[str, Any]]:
    """Runs a scenario with its baselines: {role: {"controller", "trace", "metrics"}}."""

def study(
    scenarios: List[Scenario],
    sigmas: List[float] = ...,
    seeds: int = ...,
    duration: Optional[float] = ...,
    adrc_omegas: List[float] = ...,
) -> List[Dict[str, Any]]:
    """The noise study's rows (study.csv's columns), as `ddfl study` gives them
    (the exact-FL reference `exact_fl` included where the plant gives alpha and beta)."""

def shapes() -> List[Tuple[int, int]]:
    """The supported (rho, m)."""
