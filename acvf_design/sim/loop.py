"""The closed loop of one law on one path, evaluated numerically: the right-hand side every simulator integrates.

:class:`ClosedLoop` calls the NumPy (or ``math``) function generated from the law's
:class:`~acvf_design.program.Program` (the law is never re-typed) and the model of
:mod:`acvf_design.sim.model`. The fixed-step simulator, the batched NumPy path and the adaptive
reference all step it; the compiled kernels run the symbolic twin of
:mod:`acvf_design.sim.closed_loop`. The checks every run makes first (timing, start, parameters) and
the error a run raises where the law is undefined live here too, so that each is written once.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from acvf_design.codegen.load import load_program
from acvf_design.errors import ParameterError, PathDomainError
from acvf_design.laws import Law
from acvf_design.laws.derive import Derivation, derive
from acvf_design.paths import PathSpec
from acvf_design.sim.integrators import rk4_step
from acvf_design.sim.limits import check_start_coordinates
from acvf_design.sim.metrics import SETTLING_BAND, Metrics, with_bank
from acvf_design.sim.model import (
    Model,
    bank_beyond_limit,
    bank_command,
    bank_course_rate,
    bank_saturated,
    bank_target,
    commanded_rate,
    course_rate,
    crab_cosine,
    ground_speed,
    heading_course,
    heading_rates,
    kinematics,
    roll_rates,
)
from acvf_design.sim.results import SimResult

#: Default integration step (s): 1 ms, converged to < 1 ms in settling time and < 0.1 % in effort.
DEFAULT_DT = 1e-3

#: The paper's Table I start: (-100 m, -20 m, 90°).
TABLE1_START = (-100.0, -20.0, math.pi / 2)

#: Arrays recorded at every step of a single run.
#: ``chi_dot``, ``a_u`` and ``phi`` are the step's averages (Δχ/dt of the RK4 step; the RK4-weighted mean of the
#: stages' v_g χ̇ and bank), so a chattering command is recorded as the turn actually flown; ``phi`` is in rad.
HISTORY_KEYS = ("t", "x", "y", "chi", "v_g", "e", "chi_t", "chi_d", "chi_tilde", "chi_c", "chi_dot", "a_u", "phi", "effort")
#: Outputs of curve programs also recorded when the law returns them (course-hold guard, projection state and flags).
FLAG_KEYS = ("guard", "w_star", "evolute", "reseeded", "jump")
#: Recorded at every step too: 1 where the commanded bank was beyond the bank limit, else 0.
SATURATION_KEY = "bank_saturated"

#: Law parameters that are a wind estimate; unless given they are set to the true wind (a perfect estimate).
WIND_ESTIMATE_PARAMS = ("w_x", "w_y")


@dataclass
class ClosedLoop:
    """The closed-loop right-hand side of one law on one path, for arrays of cases (or floats).

    Parameters
    ----------
    derivation
        The derived law (its program is loaded as generated NumPy code).
    model
        Airspeed, wind and acceleration limit; ``wind_x``/``wind_y``/``airspeed`` may be overridden
        per case by arrays after construction.
    params
        Law parameters (scalars or arrays of the batch size), checked against the law.
    scalar
        Evaluate on floats with the ``math`` module (a single run) instead of NumPy arrays.

    Raises
    ------
    ParameterError
        For a parameter the law does not take or a value it refuses (:func:`check_params`).

    Examples
    --------
    >>> loop = ClosedLoop(resolve("10*sin(0.05*x)", "proposed"), Model(), {"alpha": 2.0}, scalar=True)
    >>> loop.params["alpha"], loop.params["k"]
    (2.0, 0.12)
    >>> (x, y, chi, effort), terms = loop.step((-100.0, -20.0, 1.5, 0.0), 0.01)
    >>> round(y, 4), "e" in terms and "a_u" in terms
    (-19.8812, True)
    """

    derivation: Derivation
    model: Model
    params: Mapping[str, Any]
    scalar: bool = False
    _guidance: Callable[..., dict[str, np.ndarray]] | None = field(init=False, default=None, repr=False)
    #: Caller-owned state of a stateful program (parametric curves: the last accepted ``w_star``).
    w_prev: Any = field(init=False, default=None, repr=False)
    #: The bank flown (rad) when it is a state (``model.roll_tau > 0``); ``None`` until first use (then wings level).
    phi: Any = field(init=False, default=None, repr=False)
    #: The state of the roll delay's Padé approximant (rad) when the bank is a state; ``None`` until first use.
    delay_state: Any = field(init=False, default=None, repr=False)

    def __post_init__(self) -> None:
        self.xp = math if self.scalar else np
        self.stateful = "w_prev" in {s.name for s in self.derivation.program.inputs}
        #: The law commands a bank (its output ``a_cmd``, m/s²), realised by the model with the true wind's crab.
        self.bank_law = "a_cmd" in self.derivation.program.outputs
        self.flag_keys = tuple(key for key in FLAG_KEYS if key in self.derivation.program.outputs) + (SATURATION_KEY,)
        self.bank_peak: Any = None
        self.bank_saturated_count: Any = None
        self.bank_samples = 0
        wx, wy = self.model.wind
        self.params = check_params(self.derivation, self.params, wind=(wx, wy))
        self.wind_x, self.wind_y, self.airspeed = wx, wy, self.model.airspeed
        #: The state's angle is the heading ψ (a wind at or above the airspeed), not the course χ.
        self.heading = self.model.heading_form

    @property
    def guidance(self) -> Callable[..., dict[str, np.ndarray]]:
        """The law's generated program (``math`` for a single run, else NumPy), loaded on first use.

        A loop built only for its checked parameters and wind (the compiled kernels' callers) never loads it.
        """
        if self._guidance is None:
            self._guidance = load_program(self.derivation.program, backend="math" if self.scalar else "numpy")
        return self._guidance

    def rhs(self, x: Any, y: Any, chi: Any, phi: Any = None, delay_state: Any = None) -> tuple[tuple[Any, ...], dict[str, Any]]:
        """``((ẋ, ẏ, χ̇, J̇[, φ̇, ḋ]), terms)`` at the given states; terms include ``v_g``, ``chi_dot``, ``a_u``, ``phi``.

        The command is realised by :func:`~acvf_design.sim.model.course_rate` (bank limit and roll
        dynamics of the model). With a roll lag (``model.roll_tau > 0``) the bank ``phi`` and the delay's
        state ``d`` (:func:`~acvf_design.sim.model.roll_rates`) are states five and six and their rates are
        returned too; ``None`` takes the carried :attr:`phi` and :attr:`delay_state` (wings level at the start).
        With ``scalar=True`` the states are floats and a math domain error raises ``ValueError``.
        In the heading form (:attr:`heading`) the third state is the heading ψ (see :meth:`heading_rhs`).
        """
        if self.heading:
            return self.heading_rhs(x, y, chi, phi, delay_state)
        xp = self.xp
        model = self.model
        v_g = ground_speed(chi, self.airspeed, self.wind_x, self.wind_y, xp)
        state = (self.state_input(x, y),) if self.stateful else ()
        terms = dict(self.guidance(x, y, chi, v_g, *state, **self.params))
        alpha, chi_c = self.params["alpha"], terms["chi_c"]
        a_cmd = terms["a_cmd"] if self.bank_law else None
        cos_crab = crab_cosine(chi, self.airspeed, self.wind_x, self.wind_y, xp)
        lagged = model.lagged
        if lagged and phi is None:
            phi, delay_state = self.bank_state(chi)
        chi_dot = course_rate(
            chi, chi_c, alpha, v_g, model.a_max, xp, bank_limit=model.bank_limit, cos_crab=cos_crab, phi=phi if lagged else None, a_cmd=a_cmd
        )
        x_dot, y_dot = kinematics(chi, v_g, xp)
        a_u = v_g * chi_dot
        bank = phi if lagged else bank_command(chi_dot, v_g, cos_crab, xp)
        saturated = bank_saturated(chi, chi_c, alpha, v_g, cos_crab, model.bank_limit, xp, a_cmd)
        terms.update(v_g=v_g, chi_dot=chi_dot, a_u=a_u, phi=bank, bank_saturated=saturated, cos_crab=cos_crab)
        rates = (x_dot, y_dot, chi_dot, a_u * a_u)
        if lagged:
            target = bank_target(chi, chi_c, alpha, v_g, cos_crab, model.bank_limit, xp, a_cmd)
            rates += roll_rates(phi, delay_state, target, model.roll_tau, model.roll_rate_limit, model.roll_delay, model.bank_limit, xp)
        return rates, terms

    def heading_rhs(self, x: Any, y: Any, psi: Any, phi: Any = None, delay_state: Any = None) -> tuple[tuple[Any, ...], dict[str, Any]]:
        """:meth:`rhs` in the heading form: ``((ẋ, ẏ, ψ̇, J̇[, φ̇, ḋ]), terms)`` at heading ``psi``.

        The course and ground speed come from the heading (:func:`~acvf_design.sim.model.heading_course`),
        the law commands as ever, and its command is flown as the bank φ = clip(φ_c, ±φ_max) (or the lagged
        bank state) of a coordinated turn: ψ̇ = (g / v_a) tan φ, χ̇ = (g / v_g) tan φ cos(χ − ψ). The terms
        hold the course ``chi`` and the heading ``psi``.
        """
        xp = self.xp
        model = self.model
        chi, v_g, cos_crab = heading_course(psi, self.airspeed, self.wind_x, self.wind_y, xp)
        state = (self.state_input(x, y),) if self.stateful else ()
        terms = dict(self.guidance(x, y, chi, v_g, *state, **self.params))
        alpha, chi_c = self.params["alpha"], terms["chi_c"]
        a_cmd = terms["a_cmd"] if self.bank_law else None
        phi_c = bank_command(commanded_rate(chi, chi_c, alpha, v_g, cos_crab, a_cmd), v_g, cos_crab, xp)
        target = bank_target(chi, chi_c, alpha, v_g, cos_crab, model.bank_limit, xp, a_cmd)
        lagged = model.lagged
        if lagged and phi is None:
            phi, delay_state = self.bank_state(psi)
        bank = phi if lagged else target
        chi_dot = bank_course_rate(bank, v_g, cos_crab, xp)
        x_dot, y_dot, psi_dot = heading_rates(psi, bank, self.airspeed, self.wind_x, self.wind_y, xp)
        a_u = v_g * chi_dot
        saturated = bank_beyond_limit(phi_c, model.bank_limit, xp)  # the heading form always has a bank limit
        terms.update(v_g=v_g, chi_dot=chi_dot, a_u=a_u, phi=bank, bank_saturated=saturated, cos_crab=cos_crab, chi=chi, psi=psi)
        rates = (x_dot, y_dot, psi_dot, a_u * a_u)
        if lagged:
            rates += roll_rates(phi, delay_state, target, model.roll_tau, model.roll_rate_limit, model.roll_delay, model.bank_limit, xp)
        return rates, terms

    def bank_state(self, chi: Any) -> tuple[Any, Any]:
        """The carried ``(φ, d)`` of a roll-lagged run: wings level (0, 0) on first use, shaped like ``chi``."""
        if self.phi is None:
            self.phi = 0.0 if self.scalar else np.zeros_like(np.asarray(chi, dtype=float))
        if self.delay_state is None:
            self.delay_state = 0.0 * self.phi
        return self.phi, self.delay_state

    def step(self, state: Sequence[Any], dt: float) -> tuple[tuple[Any, ...], dict[str, Any]]:
        """One RK4 step (:func:`~acvf_design.sim.integrators.rk4_step`) of ``state = (x, y, chi, J)``.

        Returns the new state and the terms at ``state``, with ``chi_dot`` replaced by the step's average
        course rate (Δχ/dt), ``a_u`` by the RK4-weighted average of the stages' v_g χ̇ and, when the bank
        follows the command at once, ``phi`` by the same average of the stages' banks (each within the
        limits, so the averages are too). Those first-stage terms are carried (:meth:`carry`)
        before the other stages run, so a stateful program's later stages and steps warm-start from
        them. With a roll lag the bank and the delay's state are integrated in the same step and carried
        in :attr:`phi` and :attr:`delay_state`.
        """
        state = tuple(state)
        lagged = self.model.lagged
        self._stages: list[Mapping[str, Any]] = []
        if lagged:
            phi, delay_state = self.bank_state(state[2])
            first = self.rhs(state[0], state[1], state[2], phi, delay_state)
            self.carry(first[1])
            new_state, terms, ks = rk4_step(self._lagged_rates, state[:4] + (phi, delay_state), dt, first)
            self.phi, self.delay_state = new_state[4], new_state[5]
            new_state = new_state[:4] + tuple(state[4:])
        else:
            first = self.rhs(state[0], state[1], state[2])
            self.carry(first[1])
            new_state, terms, ks = rk4_step(self._rates, state, dt, first)
        terms = dict(terms)
        k2, k3, k4 = self._stages
        if self.heading:  # the third state is the heading: the course rate is the stages' own
            terms["chi_dot"] = (terms["chi_dot"] + 2.0 * k2["chi_dot"] + 2.0 * k3["chi_dot"] + k4["chi_dot"]) / 6.0
        else:
            terms["chi_dot"] = (ks[0][2] + 2.0 * ks[1][2] + 2.0 * ks[2][2] + ks[3][2]) / 6.0
        terms["a_u"] = (terms["a_u"] + 2.0 * k2["a_u"] + 2.0 * k3["a_u"] + k4["a_u"]) / 6.0
        if not lagged:
            terms["phi"] = (terms["phi"] + 2.0 * k2["phi"] + 2.0 * k3["phi"] + k4["phi"]) / 6.0
        self.track_bank(terms)
        return new_state, terms

    def _rates(self, s: Sequence[Any]) -> tuple[tuple[Any, ...], dict[str, Any]]:
        out = self.rhs(s[0], s[1], s[2])
        self._stages.append(out[1])
        return out

    def _lagged_rates(self, s: Sequence[Any]) -> tuple[tuple[Any, ...], dict[str, Any]]:
        out = self.rhs(s[0], s[1], s[2], s[4], s[5])
        self._stages.append(out[1])
        return out

    def state_input(self, x: Any, y: Any) -> Any:
        """``w_prev`` of a stateful program; on first use, seeded by a dense global search (caller side)."""
        if self.w_prev is None:
            from acvf_design.geometry.parametric import closest_parameter

            self.w_prev = closest_parameter(self.derivation.spec, x, y)
        return self.w_prev

    def accept(self, terms: Mapping[str, Any]) -> None:
        """Accept the terms of a sample that is not stepped from (the last one): carry the state, track the bank."""
        self.carry(terms)
        self.track_bank(terms)

    def carry(self, terms: Mapping[str, Any]) -> None:
        """Carry the caller-owned state: calls after an accepted step warm-start from its ``w_star``."""
        if self.stateful:
            self.w_prev = terms["w_star"]

    def track_bank(self, terms: Mapping[str, Any]) -> None:
        """Add one sample's bank to the running peak |φ| and count of saturated samples (every case at once)."""
        bank = np.abs(terms["phi"])
        saturated = terms[SATURATION_KEY]
        if self.bank_peak is None:
            self.bank_peak, self.bank_saturated_count, self.bank_samples = bank, saturated, 1
        else:
            self.bank_peak = np.maximum(self.bank_peak, bank)
            self.bank_saturated_count = self.bank_saturated_count + saturated
            self.bank_samples += 1

    def with_bank(self, metrics: Sequence[Metrics]) -> list[Metrics]:
        """``metrics`` (one per case, in case order) with the bank metrics this loop tracked while stepping."""
        if self.bank_peak is None:
            return list(metrics)
        n = len(metrics)
        peak = np.broadcast_to(np.asarray(self.bank_peak, dtype=float), (n,))
        count = np.broadcast_to(np.asarray(self.bank_saturated_count, dtype=float), (n,))
        return [
            m if m is None else with_bank(m, float(peak[j]), float(count[j]) / self.bank_samples) for j, m in enumerate(metrics)
        ]

    def result(
        self,
        start: tuple[float, float, float],
        dt: float,
        history: dict[str, np.ndarray],
        metrics: Metrics,
        label: str,
        engine: str = "",
        band: float = SETTLING_BAND,
    ) -> SimResult:
        """The :class:`~acvf_design.sim.results.SimResult` of a single run of this loop, flown by ``engine``.

        Bank metrics the engine did not track are filled in from the history (``phi`` and, when recorded,
        ``bank_saturated``; else a sample counts as saturated where |φ| is at the limit).
        """
        if metrics.peak_bank_deg is None and "phi" in history:
            saturated = history.get(SATURATION_KEY)
            if saturated is None:
                limit = self.model.bank_limit
                saturated = np.zeros_like(history["phi"]) if limit is None else (np.abs(history["phi"]) >= limit * (1 - 1e-9)).astype(float)
            metrics = with_bank(metrics, float(np.max(np.abs(history["phi"]))), float(np.mean(saturated)))
        return SimResult(
            path=self.derivation.spec.text,
            law=self.derivation.law.name,
            params={k: float(v) for k, v in self.params.items()},
            model=self.model,
            start=start,
            dt=dt,
            history=history,
            metrics=metrics,
            label=label,
            spec=self.derivation.spec,
            engine=engine,
            band=band,
        )

    def raise_undefined(self, state: Sequence[float], t: float) -> None:
        """Raise the :class:`~acvf_design.errors.PathDomainError` of a run that reached ``state`` at ``t``."""
        raise_undefined(self.derivation, state, t)

    def check_finite(self, history: Mapping[str, np.ndarray]) -> None:
        """Raise :meth:`raise_undefined` at the first sample where a recorded value is not finite."""
        bad = ~np.ones_like(history["t"], dtype=bool)
        for key in ("x", "y", "e", "chi_c", "a_u"):
            bad |= ~np.isfinite(history[key])
        if np.any(bad):
            i = int(np.argmax(bad))
            self.raise_undefined((history["x"][i], history["y"][i]), float(history["t"][i]))


def check_params(derivation: Derivation, params: Mapping[str, Any] | None, wind: tuple[Any, Any] | None = None) -> dict[str, Any]:
    """Defaults overridden by ``params``; arrays allowed (each element checked).

    A law that takes a wind estimate (parameters ``w_x``, ``w_y``, e.g. NPFG) gets ``wind`` (the model's
    true wind) where they are not given.

    Parameters
    ----------
    derivation
        The derived law whose parameters are checked.
    params
        Parameter values by name (floats, or arrays of the batch size); ``None`` for all defaults.
    wind
        ``(w_x, w_y)`` in m/s for a law's wind-estimate parameters, or ``None``.

    Returns
    -------
    dict
        Every parameter of the law: floats, or arrays where an array was given.

    Raises
    ------
    ParameterError
        For a parameter the law does not take, or a value outside its range.

    Examples
    --------
    >>> check_params(resolve("10*sin(0.05*x)", "proposed"), {"alpha": 2.0})
    {'k': 0.12, 'eta': 1.0, 'eps': 1.0, 'alpha': 2.0}
    >>> check_params(resolve("10*sin(0.05*x)", "proposed"), {"gain": 2.0})
    Traceback (most recent call last):
    ...
    acvf_design.errors.ParameterError: law 'proposed' has no parameter(s) gain; it takes k, eta, eps, alpha
    """
    program = derivation.program
    given = dict(params or {})
    if wind is not None:
        for name, value in zip(WIND_ESTIMATE_PARAMS, wind, strict=True):
            if name in program.param_names and name not in given:
                given[name] = value
    unknown = set(given) - set(program.param_names)
    if unknown:
        raise ParameterError(
            f"law {derivation.law.name!r} has no parameter(s) {', '.join(sorted(unknown))}; it takes {', '.join(program.param_names)}"
        )
    resolved: dict[str, Any] = {}
    for p in program.params:
        value = given.get(p.name, p.default)
        array = np.asarray(value, dtype=float)
        if array.ndim == 0:
            resolved[p.name] = p.check(float(array))
        else:
            for item in np.unique(array):
                p.check(float(item))
            resolved[p.name] = array
    return resolved


def resolve(path: PathSpec | str | Derivation, law: Law | str) -> Derivation:
    """``path`` if it is already a derivation, else ``law`` derived on it (text is parsed here, once).

    Parameters
    ----------
    path
        A path (its text or a parsed :class:`~acvf_design.paths.PathSpec`) or a derivation.
    law
        The law (its name or a :class:`~acvf_design.laws.Law`); unused when ``path`` is a derivation.

    Returns
    -------
    Derivation
        The law derived on the path.

    Examples
    --------
    >>> derivation = resolve("10*sin(0.05*x)", "proposed")
    >>> derivation.law.name, resolve(derivation, "ignored") is derivation
    ('proposed', True)
    """
    if isinstance(path, Derivation):
        return path
    return derive(path, law)


def check_timing(duration: float | None, dt: float, derivation: Derivation) -> tuple[float, int]:
    """``(duration, steps)``: ``duration`` (default: the path's :attr:`default_duration_s`) as whole steps of ``dt``.

    Parameters
    ----------
    duration
        Simulated time (s), or ``None`` for the path's default horizon.
    dt
        Step (s).
    derivation
        The run's derivation (its path gives the default horizon).

    Returns
    -------
    tuple
        ``(duration in s, number of steps)``.

    Raises
    ------
    ParameterError
        For a non-positive duration or step, a step longer than the duration, or a duration that is not
        a whole number of steps.

    Examples
    --------
    >>> derivation = resolve("10*sin(0.05*x)", "proposed")
    >>> check_timing(None, 1e-3, derivation)
    (15.0, 15000)
    >>> check_timing(0.0105, 1e-3, derivation)
    Traceback (most recent call last):
    ...
    acvf_design.errors.ParameterError: duration 0.0105 s is not a whole number of steps of 0.001 s
    """
    if duration is None:
        duration = derivation.spec.default_duration_s
    if not (math.isfinite(duration) and duration > 0):
        raise ParameterError(f"duration must be positive, got {duration:g} s")
    if not (math.isfinite(dt) and dt > 0):
        raise ParameterError(f"step must be positive, got {dt:g} s")
    if dt > duration:
        raise ParameterError(f"step {dt:g} s is longer than the duration {duration:g} s")
    steps = duration / dt
    n = int(round(steps))
    if abs(steps - n) > 1e-6 * max(1.0, steps):
        raise ParameterError(f"duration {duration:g} s is not a whole number of steps of {dt:g} s")
    return duration, n


def check_course_units(chi: Any, stacklevel: int = 3) -> None:
    """Warn (:class:`UserWarning`) where a start course is beyond ±2π: degrees were probably meant.

    Parameters
    ----------
    chi
        Start course(s), radians: a float or an array of them.
    stacklevel
        Passed on to :func:`warnings.warn`, so the warning points at the caller's caller.

    Examples
    --------
    >>> import warnings
    >>> check_course_units(1.5)  # radians: silent
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     check_course_units(90.0)
    >>> str(caught[0].message).split(":")[0]
    'start course chi = 90 rad is beyond 2*pi'
    """
    worst = float(np.max(np.abs(chi))) if np.size(chi) else 0.0
    if worst > 2 * math.pi:
        warnings.warn(
            f"start course chi = {worst:g} rad is beyond 2*pi: the simulator takes radians, degrees were probably meant "
            f"(math.radians({worst:g}) = {math.radians(worst):g})",
            UserWarning,
            stacklevel=stacklevel,
        )


def check_start(derivation: Derivation, start: Sequence[float]) -> tuple[float, float, float]:
    """``start = (x, y, chi)`` as floats (chi in radians), checked finite, within ±1e7 m and where the path is defined.

    Parameters
    ----------
    derivation
        The run's derivation (its path must be defined at the start).
    start
        ``(x, y, chi)``: metres, metres, radians (beyond ±2π warns that degrees were probably meant).

    Returns
    -------
    tuple
        ``(x, y, chi)`` as floats.

    Raises
    ------
    ParameterError
        For values that are not finite or beyond ±1e7 m.
    PathDomainError
        Where the path is undefined at ``x``.

    Examples
    --------
    >>> check_start(resolve("10*sin(0.05*x)", "proposed"), (-100, -20, 1.5))
    (-100.0, -20.0, 1.5)
    """
    x0, y0, chi0 = (float(v) for v in start)
    if not all(math.isfinite(v) for v in (x0, y0, chi0)):
        raise ParameterError("start must be three finite numbers x, y, chi")
    check_start_coordinates(x0, y0)
    check_course_units(chi0, stacklevel=4)
    derivation.spec.check_start(np.array([x0]))
    return x0, y0, chi0


def raise_undefined(derivation: Derivation, state: Sequence[float], t: float) -> None:
    """Raise the :class:`~acvf_design.errors.PathDomainError` of a run of ``derivation`` that reached ``state`` at ``t``.

    Parameters
    ----------
    derivation
        The run's derivation (its law and path name the error).
    state
        The state reached, ``(x, y, ...)`` in metres (only ``x`` and ``y`` are used).
    t
        The time it was reached, s.

    Raises
    ------
    PathDomainError
        Always.

    Examples
    --------
    >>> raise_undefined(resolve("10*sin(0.05*x)", "proposed"), (1.0, 2.0), 0.5)
    Traceback (most recent call last):
    ...
    acvf_design.errors.PathDomainError: law 'proposed' on path '10*sin(0.05*x)' is undefined or not finite at x = 1, y = 2 (t = 0.5 s)
    """
    raise PathDomainError(
        f"law {derivation.law.name!r} on path '{derivation.spec.text}' is undefined or not finite "
        f"at x = {state[0]:g}, y = {state[1]:g} (t = {t:g} s)"
    )


__all__ = [
    "DEFAULT_DT",
    "FLAG_KEYS",
    "HISTORY_KEYS",
    "TABLE1_START",
    "WIND_ESTIMATE_PARAMS",
    "ClosedLoop",
    "check_course_units",
    "check_params",
    "check_start",
    "check_timing",
    "raise_undefined",
    "resolve",
]
