"""What a run may cost and where it may go, checked before it starts.

- **Steps.** A single run records every step (about 0.5 kB per step across its histories), so
  ``--duration 1e6`` at 1 ms would need ~500 GB. A run of more than :data:`DEFAULT_MAX_STEPS` steps is
  refused with the estimate, unless the limit is raised: the ``max_steps`` argument (``acvf simulate
  --max-steps N``) or the environment variable ``ACVF_MAX_STEPS``.
- **Reach.** Over ``duration`` the vehicle moves at most ``(v_a + v_w) * duration`` from its start, so
  an explicit path is checked over that x-range (:func:`acvf_design.paths.domain.undefined_regions`)
  before anything is integrated. A start inside a region where the path is undefined, singular, too
  steep or too sharply bent is refused; a run that later enters one is stopped there, naming x (a run
  that never gets there is not refused for it).
- **Coordinates.** A start beyond ±:data:`MAX_BOX_M` m in x or y is refused (:func:`check_start_coordinates`):
  far beyond any flight, where a step of a few metres no longer changes the coordinate in floating point.
"""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np

from acvf_design.errors import ParameterError, PathDomainError
from acvf_design.paths.domain import UndefinedRegions, undefined_regions
from acvf_design.workload import human_bytes

#: Largest number of RK4 steps of one recorded run (1000 s at the default 1 ms step).
DEFAULT_MAX_STEPS = 1_000_000
#: Environment variable that overrides :data:`DEFAULT_MAX_STEPS`.
MAX_STEPS_ENV = "ACVF_MAX_STEPS"
#: Approximate memory of one recorded step (bytes): ~16 histories, a Python float and a list slot each.
BYTES_PER_STEP = 16 * 32
#: Largest |coordinate| (m) of a start or a sampled box side: far beyond any flight, and small enough that
#: a step still moves the vehicle in floating point and e², V and the interval enclosures stay finite.
MAX_BOX_M = 1e7


def max_steps(value: int | None = None) -> int:
    """The step limit in force: ``value`` if given, else ``$ACVF_MAX_STEPS``, else :data:`DEFAULT_MAX_STEPS`.

    Parameters
    ----------
    value
        The limit asked for (a positive whole number of steps), or ``None`` for the environment's or the default.

    Returns
    -------
    int
        The largest number of RK4 steps a recorded run may take.

    Raises
    ------
    ParameterError
        For a limit that is not a positive whole number, or an ``ACVF_MAX_STEPS`` that is not a number.

    Examples
    --------
    >>> import os
    >>> from unittest import mock
    >>> max_steps(500)
    500
    >>> with mock.patch.dict(os.environ, {MAX_STEPS_ENV: "2e6"}):
    ...     max_steps()
    2000000
    >>> max_steps(0)
    Traceback (most recent call last):
    ...
    acvf_design.errors.ParameterError: the step limit must be a positive whole number, got 0
    """
    if value is None:
        text = os.environ.get(MAX_STEPS_ENV)
        if text is None:
            return DEFAULT_MAX_STEPS
        try:
            value = int(float(text))
        except ValueError:
            raise ParameterError(f"{MAX_STEPS_ENV} must be a whole number of steps, got {text!r}") from None
    if not (isinstance(value, (int, np.integer)) and value >= 1):
        raise ParameterError(f"the step limit must be a positive whole number, got {value!r}")
    return int(value)


def check_steps(n_steps: int, dt: float, limit: int | None = None, *, recorded: bool = True) -> None:
    """Refuse a run of ``n_steps`` steps of ``dt`` above the step limit (:func:`max_steps`), with its cost.

    Parameters
    ----------
    n_steps
        Number of RK4 steps of the run.
    dt
        Step length (s), named in the message.
    limit
        The step limit, or ``None`` for :func:`max_steps`'s default.
    recorded
        Whether the run records every step (then the message gives the memory its histories would take).

    Raises
    ------
    ParameterError
        For more steps than the limit.

    Examples
    --------
    >>> check_steps(15000, 1e-3)  # within the limit
    >>> check_steps(2000, 1e-3, limit=1000, recorded=False)
    Traceback (most recent call last):
    ...
    acvf_design.errors.ParameterError: 2000 steps of 0.001 s (2 s) is above the limit of 1000 steps; shorten the duration, take a larger step, or raise the limit (--max-steps N or ACVF_MAX_STEPS=N)
    """
    allowed = max_steps(limit)
    if n_steps <= allowed:
        return
    cost = f" (~{human_bytes(n_steps * BYTES_PER_STEP)} of histories)" if recorded else ""
    raise ParameterError(
        f"{n_steps:.4g} steps of {dt:g} s ({n_steps * dt:g} s){cost} is above the limit of {allowed} steps; "
        f"shorten the duration, take a larger step, or raise the limit (--max-steps N or {MAX_STEPS_ENV}=N)"
    )


def check_start_coordinates(x: Any, y: Any) -> None:
    """Refuse start coordinates ``x``, ``y`` (m; numbers or arrays) beyond ±:data:`MAX_BOX_M`.

    Parameters
    ----------
    x, y
        The start positions (m), finite.

    Raises
    ------
    ParameterError
        Naming the first coordinate beyond the limit.

    Examples
    --------
    >>> check_start_coordinates(-100.0, [-20.0, 5e6])
    >>> check_start_coordinates(1e308, 0.0)
    Traceback (most recent call last):
    ...
    acvf_design.errors.ParameterError: start x = 1e+308 m is beyond ±1e+07 m, the largest coordinate a run takes
    """
    for name, values in (("x", x), ("y", y)):
        v = np.abs(np.asarray(values, dtype=float)).ravel()
        if v.size and float(np.max(v)) > MAX_BOX_M:
            worst = float(np.asarray(values, dtype=float).ravel()[int(np.argmax(v))])
            raise ParameterError(f"start {name} = {worst:g} m is beyond ±{MAX_BOX_M:g} m, the largest coordinate a run takes")


def reach_regions(spec: Any, x_starts: Any, speed: float, duration: float) -> UndefinedRegions:
    """Where ``spec`` cannot be flown within reach of ``x_starts`` at ground speed ``<= speed`` (m/s) over ``duration`` (s).

    Parameters
    ----------
    spec
        The explicit path (a parsed :class:`~acvf_design.paths.PathSpec`).
    x_starts
        The start x of every case (m): a number or an array.
    speed
        The largest ground speed, m/s (``v_a + v_w``).
    duration
        The run's duration, s.

    Returns
    -------
    UndefinedRegions
        The regions over ``[min(x_starts) - reach, max(x_starts) + reach]``, reach = speed * duration.

    Raises
    ------
    ParameterError
        If ``speed * duration`` is not finite.
    PathDomainError
        If a start itself lies in such a region.

    Examples
    --------
    >>> from acvf_design.paths import parse_path
    >>> spec = parse_path("sqrt(x)")
    >>> reach_regions(spec, [30.0], 10.0, 2.0).intervals  # x in [10, 50]: clean
    ()
    >>> regions = reach_regions(spec, [10.0], 10.0, 2.0)
    >>> regions.lo, regions.hi, len(regions.intervals)
    (-10.0, 30.0, 1)
    >>> reach_regions(spec, [-5.0], 10.0, 2.0)
    Traceback (most recent call last):
    ...
    acvf_design.errors.PathDomainError: path 'sqrt(x)' is undefined or not finite at x = 0 (a singular point), within x in [-25, 15] that the run can reach (the start x = -5 is in it)
    """
    xs = np.asarray(x_starts, dtype=float).ravel()
    reach = float(speed) * float(duration)
    if not math.isfinite(reach):
        raise ParameterError(f"speed {speed:g} m/s over {duration:g} s is not a finite distance")
    regions = undefined_regions(spec, float(np.min(xs)) - reach, float(np.max(xs)) + reach, context="that the run can reach")
    for x in xs:
        message = regions.crossed(float(x), float(x))
        if message is not None:
            raise PathDomainError(f"{message} (the start x = {x:g} is in it)")
    return regions


def stop_if_entered(regions: UndefinedRegions, x_from: float, x_to: float, t: float) -> None:
    """Raise :class:`~acvf_design.errors.PathDomainError` if a step from ``x_from`` to ``x_to`` (ending at ``t`` s) enters a region.

    Parameters
    ----------
    regions
        The regions the run may not enter (:func:`reach_regions`).
    x_from, x_to
        The x (m) at the start and at the end of the step.
    t
        The time at the end of the step, s.

    Raises
    ------
    PathDomainError
        If the step touches a region, naming where the run stopped.

    Examples
    --------
    >>> from acvf_design.paths import parse_path
    >>> regions = reach_regions(parse_path("sqrt(x)"), [10.0], 10.0, 2.0)
    >>> stop_if_entered(regions, 10.0, 9.9, 0.01)  # clear of x = 0
    >>> stop_if_entered(regions, 0.5, -0.5, 1.0)
    Traceback (most recent call last):
    ...
    acvf_design.errors.PathDomainError: run stopped at x = -0.5 (t = 1 s): path 'sqrt(x)' is undefined or not finite at x = 0 (a singular point), within x in [-10, 30] that the run can reach
    """
    message = regions.crossed(x_from, x_to)
    if message is not None:
        raise PathDomainError(f"run stopped at x = {x_to:g} (t = {t:g} s): {message}")


__all__ = [
    "BYTES_PER_STEP",
    "DEFAULT_MAX_STEPS",
    "MAX_BOX_M",
    "MAX_STEPS_ENV",
    "check_start_coordinates",
    "check_steps",
    "max_steps",
    "reach_regions",
    "stop_if_entered",
]
