"""The minimum-effort request: path, settle-by time, start, model, horizon and grid, checked once."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from acvf_design.errors import ParameterError
from acvf_design.paths import parse_path
from acvf_design.sim.metrics import SETTLING_BAND
from acvf_design.sim.model import Model
from acvf_design.sim.simulate import TABLE1_START

if TYPE_CHECKING:
    from acvf_design.paths import PathSpec

#: Default number of shooting intervals (h = 0.02 s over the 15 s of Table I).
DEFAULT_INTERVALS = 750
#: IPOPT's iteration limit per start: warm starts from the laws converge in 20-50 iterations.
DEFAULT_MAX_ITER = 200
#: Largest number of shooting intervals accepted unless raised (``$ACVF_MAX_INTERVALS``): at this N a
#: solve peaks near 0.8 GB in one process, and near 3 GB with the 8 worker processes ``--jobs 0`` may start
#: (each builds its own NLP at N: about 130 MB + 8 kB per interval).
MAX_INTERVALS = 20_000
#: Environment variable that raises :data:`MAX_INTERVALS`.
MAX_INTERVALS_ENV = "ACVF_MAX_INTERVALS"
#: Peak memory per shooting interval of one solve with its 2N check (bytes; about 150 MB more at any N):
#: the slope of the maximum RSS of ``/usr/bin/time -v acvf ocp --intervals N --json --jobs 1 --laws proposed``
#: over N = 200, 750, 3000, 6000 (a least-squares line, rounded up).
BYTES_PER_INTERVAL = 32_000


def check_intervals(intervals: int, option: str = "--intervals") -> None:
    """Refuse ``intervals`` above the limit in force (:data:`MAX_INTERVALS` or ``$ACVF_MAX_INTERVALS``), with its memory.

    Parameters
    ----------
    intervals
        The number of shooting intervals asked for.
    option
        How the user gave it (``--intervals`` or ``[ocp] intervals``), for the message.

    Raises
    ------
    ParameterError
        Above the limit, with the estimated memory and how to raise the limit.

    Examples
    --------
    >>> check_intervals(750)
    """
    import os

    from acvf_design.workload import check_size, human_bytes

    text = os.environ.get(MAX_INTERVALS_ENV)
    try:
        limit = int(float(text)) if text else MAX_INTERVALS
    except ValueError:
        raise ParameterError(f"{MAX_INTERVALS_ENV} must be a whole number of intervals, got {text!r}") from None
    check_size(
        intervals,
        limit,
        what=f"{option} {intervals}",
        raise_with=f"{MAX_INTERVALS_ENV}=N",
        estimate=f"~{human_bytes(float(intervals) * BYTES_PER_INTERVAL)} of memory",
    )


def check_request(
    settle_by: float, horizon: float, intervals: int, band: float = SETTLING_BAND, start: Sequence[float] = TABLE1_START
) -> None:
    """Refuse a request that cannot be posed, each with a one-line :class:`ParameterError`.

    Parameters
    ----------
    settle_by
        ``t_s`` in s.
    horizon
        ``T`` in s.
    intervals
        ``N``, the number of shooting intervals (at most the limit in force, :func:`check_intervals`).
    band
        Half-width of the settling band in m.
    start
        ``(x, y, chi)``.

    Raises
    ------
    ParameterError
        Non-finite or non-positive settle-by time, one at or beyond the horizon, fewer than 2
        intervals, a non-positive band, or a start that is not three finite numbers.

    Examples
    --------
    >>> check_request(4.24, 15.0, 750)
    >>> check_request(4.24, 15.0, 1)
    Traceback (most recent call last):
    ...
    acvf_design.errors.ParameterError: the number of intervals must be an integer >= 2, got 1
    """
    if not (math.isfinite(horizon) and horizon > 0):
        raise ParameterError(f"horizon (duration) must be positive, got {horizon:g} s")
    if not (isinstance(settle_by, int | float) and math.isfinite(settle_by)):
        raise ParameterError(f"settle-by time must be a finite number of seconds, got {settle_by!r}")
    if settle_by <= 0:
        raise ParameterError(f"settle-by time must be positive, got {settle_by:g} s")
    if settle_by >= horizon:
        raise ParameterError(f"settle-by time {settle_by:g} s must be shorter than the horizon {horizon:g} s")
    if isinstance(intervals, bool) or not isinstance(intervals, int | np.integer) or intervals < 2:
        raise ParameterError(f"the number of intervals must be an integer >= 2, got {intervals!r}")
    check_intervals(int(intervals))
    if not (math.isfinite(band) and band > 0):
        raise ParameterError(f"settling band must be positive, got {band:g} m")
    if len(start) != 3 or not all(math.isfinite(float(v)) for v in start):
        raise ParameterError("start must be three finite numbers x, y, chi")


@dataclass(frozen=True)
class OcpProblem:
    """One minimum-effort request: the path, the settle-by time, the start, the model, the horizon and grid.

    The request is checked when it is made (:func:`check_request`), so a solve never starts from one that
    cannot be posed.

    Parameters
    ----------
    path
        Path text (parsed once by :func:`acvf_design.paths.parse_path`, so a curve is flown counter-clockwise)
        or a parsed spec (a curve in either direction: ``parse_path(text, direction="cw")``).
    settle_by
        ``t_s`` in s: ``|e| <= band`` at every node from ``t_s`` to the horizon; ``0 < t_s < horizon``.
    start
        ``(x, y, chi)``, chi in radians.
    model
        Airspeed, wind, the optional ``a_max`` and the optional bank limit (the same bound on φ as the
        simulator's coordinated turn, so the best found is the best under that limit). With a roll lag
        (``model.lagged``) the bank φ (and the roll delay's Padé state d) are states and the commanded bank
        the control, with the model's roll-rate limit as path constraints (:class:`~.transcription.Transcription`);
        ``a_max`` together with a roll lag is refused (the simulator clips the course rate of a lagged bank,
        a non-smooth map the transcription does not write).
    horizon
        ``T`` in s, the interval the effort is integrated over; ``None`` (the default) takes the
        path's ``default_duration_s`` (15 s for ``y = f(x)``, Table I's; 30 s for a curve), as ``acvf ocp`` does.
    intervals
        ``N``, the number of shooting intervals.
    band
        Half-width of the settling band in m.
    forward
        Require ``cos(chi - chi_t) >= 0`` after ``t_s`` (fly the path in its direction).

    Raises
    ------
    ParameterError
        For a request that cannot be posed (:func:`check_request`), or a model with both a roll lag and ``a_max``.

    Examples
    --------
    >>> problem = OcpProblem("10*sin(0.05*x)", settle_by=4.24)
    >>> problem.horizon, problem.intervals, problem.step
    (15.0, 750, 0.02)
    >>> OcpProblem("10*sin(0.05*x)", settle_by=20.0)
    Traceback (most recent call last):
    ...
    acvf_design.errors.ParameterError: settle-by time 20 s must be shorter than the horizon 15 s
    >>> OcpProblem("10*sin(0.05*x)", settle_by=4.24, model=Model(roll_tau=0.5), band=1.0).model.lagged
    True
    """

    path: str | PathSpec
    settle_by: float
    start: tuple[float, float, float] = TABLE1_START
    model: Model = field(default_factory=Model)
    horizon: float | None = None
    intervals: int = DEFAULT_INTERVALS
    band: float = SETTLING_BAND
    forward: bool = True

    def __post_init__(self) -> None:
        if self.horizon is None:
            object.__setattr__(self, "horizon", float(self.spec.default_duration_s))
        check_request(self.settle_by, self.horizon, self.intervals, self.band, self.start)  # type: ignore[arg-type]
        if self.model.heading_form:
            raise ParameterError(
                f"the minimum-effort problem is posed on the course form (2)-(3), which is undefined for a wind at or above the airspeed "
                f"({self.model.wind_speed:g} m/s >= {self.model.airspeed:g} m/s): fly such winds with simulate"
            )
        if self.model.lagged and self.model.a_max is not None:
            raise ParameterError(
                f"the minimum-effort problem takes a roll lag (roll time constant {self.model.roll_tau:g} s) or a_max, not both: "
                "use the bank limit to bound the turn"
            )

    @cached_property
    def spec(self) -> PathSpec:
        """The parsed path (parsed on first use, then kept)."""
        return parse_path(self.path) if isinstance(self.path, str) else self.path

    @property
    def step(self) -> float:
        """``h = T / N`` in s."""
        return self.horizon / self.intervals  # type: ignore[operator]


__all__ = [
    "BYTES_PER_INTERVAL",
    "DEFAULT_INTERVALS",
    "DEFAULT_MAX_ITER",
    "MAX_INTERVALS",
    "MAX_INTERVALS_ENV",
    "OcpProblem",
    "check_intervals",
    "check_request",
]
