"""The multiple-shooting NLP of one path, model and grid, solved from one start, and what is read off its solution.

Direct multiple shooting: ``N`` intervals of ``h = T/N``, the course rate constant on each interval,
one RK4 step per interval (:func:`acvf_design.sim.integrators.rk4_step`) with the effort ``∫ a_u² dt``
integrated as a fourth state of the same step. The step is an SX function mapped over the intervals
(``Function.map``) and the NLP is an MX graph of the mapped calls, solved with the IPOPT that ships
with CasADi (exact Hessian); building it this way is much faster than a fully expanded SX graph.

What a path adds to the NLP: its error map in CasADi form and, for a parametric curve, the closest-point
rows. An implicit curve's error is the smooth, unguarded ``e = s phi/|grad phi|`` of its geometry (the
guard is a law's, not the path's; see :func:`curve_checks`). A parametric curve's error depends on the
closest-point parameter ``w*``, a decision variable per node tied to the node's position by the
orthogonality condition ``(r(w*) - p)·r'/|r'| = 0`` and the local-minimum condition
``F'/|r'|² = 1 - kappa e >= delta``, and held within :data:`CURVE_WINDOW` of the domain around the warm
start's value.

**With a roll lag** (``model.lagged``) the bank is a state and the commanded bank the control
(:class:`Transcription`'s "Roll dynamics"): the states are ``(x, y, χ, φ)`` — and the roll delay's Padé
state ``d`` when ``model.roll_delay > 0`` — with the dynamics of :func:`~acvf_design.sim.model.roll_rates`,
χ̇ = (g/v_g) tan φ cos(χ − ψ) (:func:`~acvf_design.sim.model.course_rate` with ``phi``) and φ(0) = d(0) = 0.

A solve from one warm start (:meth:`Transcription.solve`) gives a :class:`SolveOutcome`: IPOPT's verdict,
checked against the bounds. The optimum is replayed with finer RK4 steps as a
:class:`~acvf_design.sim.simulate.SimResult` (:func:`replay`) and, on a curve, checked near the curve's
singular sets (:func:`curve_checks`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from acvf_design.analysis.ocp.problem import DEFAULT_MAX_ITER, OcpProblem
from acvf_design.errors import ParameterError
from acvf_design.fileio import jsonable
from acvf_design.paths import ImplicitCurve, ParametricCurve
from acvf_design.sim.integrators import rk4_step
from acvf_design.sim.metrics import SETTLING_BAND, metrics_from_history
from acvf_design.sim.model import (
    GRAVITY,
    Model,
    bank_command,
    course_rate,
    crab_cosine,
    ground_speed,
    kinematics,
    roll_rate,
    roll_rates,
)
from acvf_design.sim.simulate import DEFAULT_DT, HISTORY_KEYS, SimResult

if TYPE_CHECKING:
    from acvf_design.paths import PathSpec


# --- what a path adds to the NLP -----------------------------------------------------------------------


#: Half-width, as a fraction of the parameter domain, of the window each closest-point parameter of a
#: parametric curve may move in around the start's value (an eighth: far from the far side of a loop,
#: at T/2, and from the other branch at a figure-eight's crossing).
CURVE_WINDOW = 1.0 / 8.0


def _symbolic_terms(geom: Any, parametric: bool) -> dict[str, Any]:
    """The path's SymPy node terms: ``e`` and ``chi_t``, plus ``residual`` and ``fp_ratio`` on a parametric curve."""
    if parametric:
        from acvf_design.geometry.parametric import node_expressions

        return node_expressions(geom)
    return {"e": geom.e, "chi_t": geom.chi_t}


def _casadi_path_terms(spec: PathSpec, geom: Any, s: Any, wk: Any, parametric: bool) -> tuple[Any, Any, list[Any]]:
    """``e``, ``chi_t`` and the closest-point rows (empty unless parametric) as CasADi expressions of ``s`` (and ``wk``).

    Raises
    ------
    ParameterError
        When the error depends on more than ``x``, ``y`` (and ``w*``), or has no CasADi form.
    """
    from acvf_design import symbols as sym
    from acvf_design.codegen.casadi import to_casadi

    env = {sym.x: s[0], sym.y: s[1]}
    if parametric:
        from acvf_design.geometry.parametric import W_STAR

        env[W_STAR] = wk
    exprs = _symbolic_terms(geom, parametric)
    extra = sorted(str(v) for v in (exprs["e"].free_symbols | exprs["chi_t"].free_symbols) - set(env))
    if extra:
        raise ParameterError(
            f"the optimal-control bound needs the error as a function of x and y; on path '{spec.text}' it also depends on "
            f"{', '.join(extra)}: use an explicit path, an implicit or a parametric curve"
        )
    try:
        e_expr = to_casadi(exprs["e"], env)
        chi_t_expr = to_casadi(exprs["chi_t"], env)
        curve_rows = [to_casadi(exprs["residual"], env), to_casadi(exprs["fp_ratio"], env)] if parametric else []
    except NotImplementedError as exc:
        raise ParameterError(f"path '{spec.text}' has no CasADi form for the optimal-control bound: {exc}") from None
    return e_expr, chi_t_expr, curve_rows


def _curve_parameters(spec: PathSpec, states: np.ndarray) -> np.ndarray:
    """The closest parameter ``w*`` at each state (columns of ``states``), continuous on a closed curve."""
    from acvf_design.geometry.parametric import project_points, unwrap_parameter

    states = np.asarray(states, dtype=float)
    return unwrap_parameter(spec, project_points(spec, states[0], states[1]))


def _curve_row_bounds(active: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Bounds on the closest-point rows ``(residual, fp_ratio)`` per node, flattened: ``= 0`` and ``>= delta`` where ``active``."""
    from acvf_design.geometry.parametric import EVOLUTE_DELTA

    lower = np.full((active.size, 2), -np.inf)
    upper = np.full((active.size, 2), np.inf)
    lower[active] = (0.0, EVOLUTE_DELTA)
    upper[active, 0] = 0.0
    return lower.ravel(), upper.ravel()


def _parameter_window(spec: PathSpec, w_start: np.ndarray, active: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Bounds on the closest-point parameters: :data:`CURVE_WINDOW` around ``w_start`` where ``active``, fixed elsewhere.

    The window keeps the orthogonality condition on the closest point of the same branch, not a
    farther stationary point (the far side of a loop, or the other branch at a figure-eight's
    crossing); an open curve is also held to its domain.
    """
    lo, hi = (float(v) for v in spec.domain)  # type: ignore[union-attr]
    half = CURVE_WINDOW * (hi - lo)
    lower = np.where(active, w_start - half, w_start)
    upper = np.where(active, w_start + half, w_start)
    if not spec.closed:  # type: ignore[union-attr]
        lower, upper = np.clip(lower, lo, hi), np.clip(upper, lo, hi)
    return lower, upper


# --- one solve from one warm start ---------------------------------------------------------------------


#: IPOPT statuses accepted as a solution (``Solved_To_Acceptable_Level`` only with a small violation).
SUCCESS_STATUSES = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
#: Largest constraint violation accepted in a converged solution (m or rad: band, shooting defects, bounds).
MAX_VIOLATION = 1e-5
#: Largest RK4 step of the lagged shooting model, as a fraction of its fastest time constant (τ_φ, or T_d/2
#: of the Padé delay): a longer interval is integrated in that many equal RK4 substeps.
LAG_STEP_FRACTION = 0.5
#: Weight (m²/s³ per s) of ∫ (1 − λ)² dt added to the solver's objective under a roll delay: λ, the fraction of
#: the way from the bank to the delayed target, is otherwise free wherever the two agree (a flat direction
#: that slows IPOPT); this selects the simulator's λ = 1 there. The reported objective is the effort alone.
LAG_FRACTION_WEIGHT = 1e-3
#: Bound on the commanded bank of a lagged model without a bank limit (rad): just inside ±π/2, where
#: tan φ is finite (the simulator's target atan(...) is inside it too).
UNLIMITED_BANK = math.pi / 2 - 1e-6


@dataclass
class SolveOutcome:
    """What IPOPT returned from one warm start.

    Parameters
    ----------
    label
        The start's name (a law, ``"<law>+perturbed#i"``, ``"2N"`` or a caller's label).
    status
        IPOPT's return status, or ``"error: ..."`` when an evaluation failed inside IPOPT.
    success
        An accepted status, finite numbers and a violation <= :data:`MAX_VIOLATION`.
    objective
        ``J`` at the returned point (m²/s³), ``None`` when not finite.
    iterations
        IPOPT's iteration count.
    solve_time_s
        Wall time of the solve (s).
    max_violation
        Largest violation of any constraint or variable bound (m or rad), ``None`` when not finite.
    w
        The returned decision vector (``None`` when not finite).

    Examples
    --------
    >>> SolveOutcome("proposed", "Solve_Succeeded", True, 300.9, 20, 0.1, 1e-9).to_dict()["objective"]
    300.9
    """

    label: str
    status: str
    success: bool
    objective: float | None
    iterations: int
    solve_time_s: float
    max_violation: float | None
    w: np.ndarray | None = field(default=None, repr=False)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready record (no arrays, no NaN)."""
        return jsonable(
            {
                "label": self.label,
                "status": self.status,
                "success": self.success,
                "objective": self.objective,
                "iterations": self.iterations,
                "solve_time_s": self.solve_time_s,
                "max_violation": self.max_violation,
            }
        )


def _finite_or_none(value: float) -> float | None:
    value = float(value)
    return value if math.isfinite(value) else None


def _violation(sol_w: np.ndarray, sol_g: np.ndarray, bounds: Mapping[str, np.ndarray]) -> float:
    """Largest excess of the constraints over ``lbg..ubg`` and of the variables over ``lbx..ubx`` (0 when none)."""
    over = np.maximum(bounds["lbg"] - sol_g, sol_g - bounds["ubg"])
    fixed = np.maximum(bounds["lbx"] - sol_w, sol_w - bounds["ubx"])
    return float(max(0.0, np.max(over, initial=0.0), np.max(fixed, initial=0.0)))


def _solve_start(solver: Any, w0: np.ndarray, bounds: Mapping[str, np.ndarray], label: str = "") -> SolveOutcome:
    """Run the CasADi IPOPT ``solver`` from ``w0`` within ``bounds`` (``lbx, ubx, lbg, ubg``).

    Success means an accepted status (:data:`SUCCESS_STATUSES`), finite numbers and a violation
    <= :data:`MAX_VIOLATION`; an evaluation error inside IPOPT is an unsuccessful outcome, not raised.
    """
    t0 = time.perf_counter()
    try:
        sol = solver(x0=np.asarray(w0, dtype=float), **bounds)
    except RuntimeError as exc:  # an evaluation error inside IPOPT's callbacks
        return SolveOutcome(label, f"error: {' '.join(str(exc).split())[:200]}", False, None, 0, time.perf_counter() - t0, None)
    elapsed = time.perf_counter() - t0
    stats = solver.stats()
    status = str(stats.get("return_status", "unknown"))
    iterations = int(stats.get("iter_count", 0))
    w = np.asarray(sol["x"], dtype=float).ravel()
    g = np.asarray(sol["g"], dtype=float).ravel()
    objective = _finite_or_none(float(sol["f"]))
    finite = bool(np.all(np.isfinite(w)) and np.all(np.isfinite(g)))
    violation = _violation(w, g, bounds) if finite else None
    success = status in SUCCESS_STATUSES and finite and objective is not None and violation is not None and violation <= MAX_VIOLATION
    return SolveOutcome(label, status, success, objective, iterations, elapsed, violation, w if finite else None)


# --- the NLP -------------------------------------------------------------------------------------------


def _casadi() -> Any:
    import casadi

    return casadi


class Transcription:
    """The multiple-shooting NLP of a path, model and grid, built once and solved from many starts.

    The structure depends only on the path, the model, ``T``, ``N``, whether ``a_max`` is set and
    ``forward``; the start, the settle-by time, the band and ``a_max``'s value enter as bounds, so one
    transcription serves a whole Pareto front.

    The decision vector is ``w = [x_0, y_0, chi_0, x_1, ..., chi_N, u_0, ..., u_{N-1}]``, followed on a
    parametric curve by the closest-point parameters ``w*_0, ..., w*_N``. The constraint rows are the
    shooting defects (``3N``), the node terms ``e`` and ``cos(chi - chi_t)`` (``N + 1`` each), the
    accelerations ``v_g u`` at both ends of every interval when ``a_max`` is set (``2N``), the bank
    tangents ``tan φ = v_g u / (g cos(χ − ψ))`` at both ends of every interval when the model has a bank
    limit (``2N``, bounded by ±tan φ_max: the simulator's coordinated turn, :func:`~acvf_design.sim.model.course_rate`)
    and, on a parametric curve, the closest-point rows (``2(N + 1)``).

    **Roll dynamics** (``model.lagged``). Each node's state is ``(x, y, χ, φ)``, with the roll delay's
    Padé state ``d`` fifth when ``model.roll_delay > 0`` (``n_x`` components, node-major in ``w``), and
    each interval's control the commanded bank φ_c, held over it and bounded by ±φ_max (the model's bank
    limit, else ±:data:`UNLIMITED_BANK`). The course rate is the bank's, χ̇ = (g/v_g) tan φ cos(χ − ψ)
    (:func:`~acvf_design.sim.model.course_rate` with ``phi``), the effort ∫ (v_g χ̇)² dt, and φ(0) = d(0) = 0
    (wings level, as the simulator starts). There are no acceleration or bank-tangent rows; ``a_max`` with
    a lag is refused (:class:`~.problem.OcpProblem`). An interval longer than :data:`LAG_STEP_FRACTION`
    of the fastest roll time constant is integrated in equal RK4 substeps (:attr:`lag_substeps`).

    - *Lag, optional rate limit p_max* — exact. φ̇ = (φ_c − φ)/τ_φ (:func:`~acvf_design.sim.model.roll_rates`)
      and the rate limit is the row (φ_c − φ_k)/τ_φ ∈ [−p_max, p_max] at the start of every interval
      (``N`` rows): the bank relaxes monotonically toward the held φ_c, so |φ̇| is largest there and the
      limit holds over the whole interval, with no clip in the dynamics. The simulator's
      φ̇ = clip((φ_t − φ)/τ_φ, ±p_max) is the lag toward φ_c = φ + τ_φ φ̇, which meets both bounds, and
      every feasible φ_c is flown by the simulator unclipped: the problem's trajectories are the
      simulator's, up to the control being held over each interval.
    - *Padé delay T_d* — a relaxation. ḋ = 2(φ_c − d)/T_d as in :func:`~acvf_design.sim.model.roll_rates`;
      the simulator's lag target clip(2d − φ_c, ±φ_max), a clip, is replaced by v = φ + λ(2d − φ_c − φ)
      with a second control λ ∈ [0, 1] per interval (``n_u = 2``): φ̇ = (v − φ)/τ_φ, v somewhere between
      the bank and the delayed target, |v| ≤ φ_max at both ends of every interval (``2N`` rows) and, with
      a rate limit, |v − φ|/τ_φ ≤ p_max there too (``2N`` rows: the target moves within an interval). The
      simulator's target, φ + τ_φ φ̇, lies between the bank and the clipped delayed target, so every
      trajectory the simulator's model flies is feasible; the relaxation may also roll more slowly than
      the simulator (never past the delayed target), so its minimum is a lower bound on the simulator's,
      not equal to it. IPOPT minimises the effort plus :data:`LAG_FRACTION_WEIGHT` ∫ (1 − λ)² dt (λ is
      free wherever the bank meets the delayed target); the objective reported is the effort alone.

    Either way a lagged trajectory is also one of the problem without the lag (its course rate is within
    the bank limit), so the τ = 0 minimum is at most the lagged one; the best-found values are local
    optima and need not be ordered so.
    Parameters
    ----------
    spec
        The path.
    model
        Airspeed, wind and the optional acceleration limit.
    horizon
        ``T`` in s.
    intervals
        ``N``, the number of shooting intervals.
    forward
        Add the forward-flight constraint ``cos(chi - chi_t)`` (bounded below by 0 after ``t_s``).
    max_iter
        IPOPT's iteration limit per start.
    ipopt_options
        Extra IPOPT options (``{"tol": 1e-9}``; the ``ipopt.`` prefix is added).

    Raises
    ------
    ParameterError
        When the path's error has no CasADi form, or depends on more than the position, or for a model
        with both a roll lag and ``a_max``.

    Examples
    --------
    One NLP, solved from straight flight within the bounds of a start and a settle-by time:

    >>> from acvf_design.analysis.ocp.warm_starts import straight_guess
    >>> from acvf_design.paths import parse_path
    >>> from acvf_design.sim.model import Model
    >>> tr = Transcription(parse_path("10*sin(0.05*x)"), Model(), horizon=15.0, intervals=20)
    >>> tr.n_w, tr.h
    (83, 0.75)
    >>> start = (0.0, 30.0, 0.0)
    >>> outcome = tr.solve(straight_guess(tr, start), tr.bounds(start, settle_by=8.0), "straight")
    >>> outcome.label, isinstance(outcome.success, bool)
    ('straight', True)

    With a roll lag the bank is a fourth state (and a rate limit adds a row per interval):

    >>> import math
    >>> lagged = Transcription(parse_path("10*sin(0.05*x)"), Model(roll_tau=0.5, roll_rate_limit=math.radians(30)), 15.0, 20)
    >>> lagged.n_x, lagged.n_u, lagged.n_w, lagged.n_rate, lagged.lag_substeps
    (4, 1, 104, 20, 3)
    """

    def __init__(
        self,
        spec: PathSpec,
        model: Model,
        horizon: float,
        intervals: int,
        forward: bool = True,
        max_iter: int = DEFAULT_MAX_ITER,
        ipopt_options: Mapping[str, Any] | None = None,
    ) -> None:
        t0 = time.perf_counter()
        if model.lagged and model.a_max is not None:
            raise ParameterError(
                "the minimum-effort transcription takes a roll lag or a_max, not both: use the bank limit to bound the turn"
            )
        self.spec, self.model, self.horizon, self.intervals, self.forward = spec, model, float(horizon), int(intervals), forward
        self.limited = model.a_max is not None
        self.bank_limited = model.bank_limit is not None
        self.h = self.horizon / self.intervals
        self.lagged = model.lagged
        self.delayed = self.lagged and model.roll_delay > 0
        self.rate_limited = self.lagged and model.roll_rate_limit is not None
        #: Components of a node's state, ``(x, y, chi[, phi[, d]])``, and of an interval's control, ``(u[, v])``.
        self.n_x = 3 + int(self.lagged) + int(self.delayed)
        self.n_u = 1 + int(self.delayed)
        fastest = min(model.roll_tau, model.roll_delay / 2) if self.delayed else model.roll_tau
        #: RK4 substeps per interval of the lagged model (1 without a lag).
        self.lag_substeps = max(1, math.ceil(self.h / (LAG_STEP_FRACTION * fastest) - 1e-9)) if self.lagged else 1
        self.parametric = spec.has_projection_state
        w, states, controls, curve_w = self._variables()
        self._dynamics()
        self._path_functions()
        g, objective = self._constraints(states, controls, curve_w)
        self._effort = None
        if self.delayed:  # the effort alone, reported; the solver's objective adds the small pull of lam to 1
            self._effort = _casadi().Function("effort", [w], [objective])
            objective = objective + LAG_FRACTION_WEIGHT * self.h * _casadi().sumsqr(1 - controls[1, :])
        self.solver = self._solver(w, objective, g, max_iter, ipopt_options)
        self.build_time_s = time.perf_counter() - t0
        self._rollouts: dict[int, Any] = {}

    # --- building ------------------------------------------------------------------------------------

    def _variables(self) -> tuple[Any, Any, Any, Any]:
        """The decision vector ``w`` and its views: states ``(n_x, N+1)``, controls ``(n_u, N)``, curve parameters ``(1, N+1)``."""
        ca = _casadi()
        n = self.intervals
        self.n_states = self.n_x * (n + 1)
        self.n_controls = self.n_u * n
        self.n_curve = n + 1 if self.parametric else 0
        self.n_w = self.n_states + self.n_controls + self.n_curve
        w = ca.MX.sym("w", self.n_w)
        states = ca.reshape(w[: self.n_states], self.n_x, n + 1)
        controls = ca.reshape(w[self.n_states : self.n_states + self.n_controls], self.n_u, n)
        curve_w = ca.reshape(w[self.n_states + self.n_controls :], 1, n + 1) if self.parametric else None
        return w, states, controls, curve_w

    def _dynamics(self) -> None:
        """``step(s, u, dt) -> (s_next, q)``: one RK4 step of the simulator's model (``xp = casadi``) and its effort."""
        if self.lagged:
            self._lagged_dynamics()
            return
        ca = _casadi()
        model = self.model
        wx, wy = model.wind
        s = ca.SX.sym("s", 3)
        u = ca.SX.sym("u")
        dt = ca.SX.sym("dt")

        def rhs(state: Any) -> tuple[Any, None]:
            v_g = ground_speed(state[2], model.airspeed, wx, wy, ca)
            x_dot, y_dot = kinematics(state[2], v_g, ca)
            a_u = v_g * u
            return ca.vertcat(x_dot, y_dot, u, a_u * a_u), None

        # The effort is a fourth state starting at 0, so the step's quadrature is dt/6 (q1 + 2 q2 + 2 q3 + q4).
        end, _, _ = rk4_step(rhs, ca.vertcat(s, 0), dt)
        self.step = ca.Function("rk4_step", [s, u, dt], [end[:3], end[3]], ["s", "u", "dt"], ["s_next", "q"])
        self.ground_speed = ca.Function("v_g", [s], [ground_speed(s[2], model.airspeed, wx, wy, ca)])
        # tan φ per unit course rate: tan φ = v_g χ̇ / (g cos(χ − ψ)) (sim.model.bank_command before its atan)
        v_g = ground_speed(s[2], model.airspeed, wx, wy, ca)
        self.bank_tangent = ca.Function("tan_bank_per_rate", [s], [v_g / (GRAVITY * crab_cosine(s[2], model.airspeed, wx, wy, ca))])

    def _lagged_dynamics(self) -> None:
        """``step(s, c, dt)`` of the lagged model: states ``(x, y, chi, phi[, d])``, controls ``(phi_c[, v])``, in :attr:`lag_substeps` RK4 steps."""
        ca = _casadi()
        model = self.model
        wx, wy = model.wind
        s = ca.SX.sym("s", self.n_x)
        c = ca.SX.sym("c", self.n_u)
        dt = ca.SX.sym("dt")

        def rhs(state: Any) -> tuple[Any, None]:
            chi, phi = state[2], state[3]
            v_g = ground_speed(chi, model.airspeed, wx, wy, ca)
            cos_crab = crab_cosine(chi, model.airspeed, wx, wy, ca)
            chi_dot = course_rate(chi, chi, 1.0, v_g, None, ca, cos_crab=cos_crab, phi=phi)  # (g / v_g) tan φ cos(χ − ψ)
            x_dot, y_dot = kinematics(chi, v_g, ca)
            if self.delayed:
                _, d_dot = roll_rates(phi, state[4], c[0], model.roll_tau, None, model.roll_delay, None, ca)
                target = phi + c[1] * (2 * state[4] - c[0] - phi)  # between the bank and the delayed target 2d - phi_c
                roll = [roll_rate(phi, target, model.roll_tau), d_dot]
            else:
                roll = [roll_rates(phi, 0.0, c[0], model.roll_tau, None, 0.0, None, ca)[0]]
            a_u = v_g * chi_dot
            return ca.vertcat(x_dot, y_dot, chi_dot, *roll, a_u * a_u), None

        state = ca.vertcat(s, 0)
        for _ in range(self.lag_substeps):
            state, _, _ = rk4_step(rhs, state, dt / self.lag_substeps)
        self.step = ca.Function("rk4_step", [s, c, dt], [state[: self.n_x], state[self.n_x]], ["s", "u", "dt"], ["s_next", "q"])
        s3 = ca.SX.sym("s", 3)
        self.ground_speed = ca.Function("v_g", [s3], [ground_speed(s3[2], model.airspeed, wx, wy, ca)])

    def _path_functions(self) -> None:
        """``path_terms(s[, w*]) -> (e, chi_t)``, the bounded node terms and, on a parametric curve, ``curve_rows``."""
        from acvf_design.geometry import geometry

        ca = _casadi()
        s = ca.SX.sym("s", 3)
        wk = ca.SX.sym("wk")
        self.geometry = geometry(self.spec)
        e_expr, chi_t_expr, curve_rows = _casadi_path_terms(self.spec, self.geometry, s, wk, self.parametric)
        node_inputs = [s, wk] if self.parametric else [s]
        self.path_terms = ca.Function("path_terms", node_inputs, [e_expr, chi_t_expr])
        node_terms = [e_expr, ca.cos(s[2] - chi_t_expr)] if self.forward else [e_expr]
        self._node_terms = ca.Function("node_terms", node_inputs, [ca.vertcat(*node_terms)])
        self.n_node_terms = len(node_terms)
        if self.parametric:
            # closest point at each node: (r(w*) - p)·r'/|r'| = 0 and F'/|r'|² = 1 - kappa e >= delta
            self.curve_rows = ca.Function("curve_rows", node_inputs, [ca.vertcat(*curve_rows)])

    def _constraints(self, states: Any, controls: Any, curve_w: Any) -> tuple[Any, Any]:
        """The constraint rows ``g`` (see the class docstring) and the objective ``J``, the summed RK4 quadratures."""
        ca = _casadi()
        n = self.intervals
        position = states[:3, :] if self.lagged else states
        node_args = [position, curve_w] if self.parametric else [position]
        next_states, quadratures = self.step.map(n)(states[:, :n], controls, self.h)
        rows = [ca.vec(next_states - states[:, 1:]), ca.vec(self._node_terms.map(n + 1)(*node_args))]
        if self.limited:
            speeds = self.ground_speed.map(n + 1)(states)
            rows.append(ca.vec(ca.vertcat(speeds[:, :n] * controls, speeds[:, 1:] * controls)))
        if self.bank_limited and not self.lagged:
            tangents = self.bank_tangent.map(n + 1)(states)
            rows.append(ca.vec(ca.vertcat(tangents[:, :n] * controls, tangents[:, 1:] * controls)))
        tau = self.model.roll_tau
        if self.delayed:  # the lag's target v = phi + lam (2d - phi_c - phi) at both ends of every interval
            u, lam, phi, d = controls[0, :], controls[1, :], states[3, :], states[4, :]
            targets = ca.vertcat(phi[:, :n] + lam * (2 * d[:, :n] - u - phi[:, :n]), phi[:, 1:] + lam * (2 * d[:, 1:] - u - phi[:, 1:]))
            if self.rate_limited:  # phi_dot at both ends (the target moves within the interval)
                rows.append(ca.vec((targets - ca.vertcat(phi[:, :n], phi[:, 1:])) / tau))
            rows.append(ca.vec(targets))
        elif self.rate_limited:  # (phi_c - phi_k) / tau at the start of every interval: |phi_dot| is largest there
            rows.append(ca.vec((controls[0, :] - states[3, :n]) / tau))
        if self.parametric:
            rows.append(ca.vec(self.curve_rows.map(n + 1)(*node_args)))
        g = ca.vertcat(*rows)
        self.n_defects = self.n_x * n
        self.n_path = self.n_node_terms * (n + 1)
        self.n_accel = 2 * n if self.limited else 0
        self.n_bank = 2 * n if self.bank_limited and not self.lagged else 0
        self.n_rate = (2 * n if self.delayed else n) if self.rate_limited else 0
        self.n_delay = 2 * n if self.delayed else 0
        self.n_g = int(g.shape[0])
        return g, ca.sum2(quadratures)

    @staticmethod
    def _solver(w: Any, objective: Any, g: Any, max_iter: int, ipopt_options: Mapping[str, Any] | None) -> Any:
        """IPOPT with the exact Hessian, quiet, with the caller's options (``ipopt.`` prefix added)."""
        ca = _casadi()
        options: dict[str, Any] = {
            "print_time": False,
            "ipopt.print_level": 0,
            "ipopt.sb": "yes",
            "ipopt.max_iter": int(max_iter),
            "ipopt.hessian_approximation": "exact",
        }
        for key, value in (ipopt_options or {}).items():
            options[key if key.startswith("ipopt.") else f"ipopt.{key}"] = value
        return ca.nlpsol("acvf_min_effort", "ipopt", {"x": w, "f": objective, "g": g}, options)

    # --- layout ----------------------------------------------------------------------------------------

    @property
    def times(self) -> np.ndarray:
        """Node times ``t_k = k h``, k = 0..N."""
        return np.linspace(0.0, self.horizon, self.intervals + 1)

    def active_nodes(self, settle_by: float) -> np.ndarray:
        """Mask of the nodes at or after ``settle_by`` (where the band holds), with a relative slack of 1e-9.

        Parameters
        ----------
        settle_by
            ``t_s`` in s.

        Returns
        -------
        numpy.ndarray
            Boolean mask over the ``N + 1`` nodes.
        """
        return self.times >= settle_by - 1e-9 * max(1.0, self.horizon)

    def pack(self, states: np.ndarray, controls: np.ndarray, curve_w: np.ndarray | None = None) -> np.ndarray:
        """Decision vector from states ``(n_x, N+1)`` and controls ``(N,)`` (``(n_u, N)`` with a roll delay).

        On a parametric curve the closest-point parameters ``curve_w`` ``(N+1,)`` follow; by default they
        are found from the states (:meth:`curve_parameters`).

        Parameters
        ----------
        states
            States ``(n_x, N+1)``: ``(x, y, chi)``, with ``phi`` (and ``d``) under a roll lag.
        controls
            Course rates ``(N,)`` (rad/s); under a roll lag the commanded banks (rad), ``(2, N)`` rows
            ``(phi_c, v)`` with a roll delay.
        curve_w
            Closest-point parameters ``(N+1,)`` of a parametric curve; ``None`` finds them from the states.

        Returns
        -------
        numpy.ndarray
            The decision vector.
        """
        controls = np.asarray(controls, dtype=float)
        flat = controls.ravel() if self.n_u == 1 else controls.reshape(self.n_u, self.intervals).T.ravel()
        parts = [np.asarray(states, dtype=float).T.ravel(), flat]
        if self.parametric:
            parts.append(self.curve_parameters(states) if curve_w is None else np.asarray(curve_w, dtype=float).ravel())
        return np.concatenate(parts)

    def unpack(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """States ``(n_x, N+1)`` and controls ``(N,)`` (``(n_u, N)`` with a roll delay) of a decision vector.

        Parameters
        ----------
        w
            A decision vector.

        Returns
        -------
        tuple of numpy.ndarray
            The states and the controls.
        """
        w = np.asarray(w, dtype=float).ravel()
        end = self.n_states + self.n_controls
        states = w[: self.n_states].reshape(self.intervals + 1, self.n_x).T.copy()
        controls = w[self.n_states : end].copy()
        if self.n_u > 1:
            controls = controls.reshape(self.intervals, self.n_u).T.copy()
        return states, controls

    def unpack_curve(self, w: np.ndarray) -> np.ndarray | None:
        """The closest-point parameters ``(N+1,)`` of a decision vector (``None`` unless the path is parametric).

        Parameters
        ----------
        w
            A decision vector.

        Returns
        -------
        numpy.ndarray or None
            The closest-point parameters.
        """
        if not self.parametric:
            return None
        return np.asarray(w, dtype=float).ravel()[self.n_states + self.n_controls :].copy()

    # --- bounds ----------------------------------------------------------------------------------------

    def bounds(
        self,
        start: Sequence[float],
        settle_by: float,
        band: float = SETTLING_BAND,
        a_max: float | None = None,
        bank_limit: float | None = None,
    ) -> dict[str, np.ndarray]:
        """``lbx, ubx, lbg, ubg`` for a start, settle-by time, band, acceleration limit and bank limit.

        ``bank_limit`` (rad) defaults to the model's; it applies only when the model has one (the rows exist).
        Under a roll lag the bank and the delay's state start at 0, the commanded banks are bounded by
        ``±bank_limit`` (or ±:data:`UNLIMITED_BANK` without one) and the rate rows by the roll-rate limit.

        Parameters
        ----------
        start
            ``(x, y, chi)``, fixed at node 0.
        settle_by
            ``t_s`` in s: the band holds at the nodes from it on.
        band
            Half-width of the settling band (m).
        a_max
            Largest ``|a_u|`` (m/s²); used only when the model has ``a_max`` (the rows exist).
        bank_limit
            Largest bank (rad).

        Returns
        -------
        dict
            ``lbx``, ``ubx``, ``lbg`` and ``ubg``.
        """
        lbx = np.full(self.n_w, -np.inf)
        ubx = np.full(self.n_w, np.inf)
        lbx[:3] = ubx[:3] = np.asarray(start, dtype=float)
        if self.lagged:
            lbx[3 : self.n_x] = ubx[3 : self.n_x] = 0.0  # wings level: phi(0) = d(0) = 0
            limit = self.model.bank_limit if bank_limit is None else bank_limit
            bank_bound = UNLIMITED_BANK if limit is None else float(limit)
            commands = slice(self.n_states, self.n_states + self.n_controls, self.n_u)
            lbx[commands], ubx[commands] = -bank_bound, bank_bound
            if self.delayed:  # lam in [0, 1]: the target between the bank and the delayed target
                fractions = slice(self.n_states + 1, self.n_states + self.n_controls, self.n_u)
                lbx[fractions], ubx[fractions] = 0.0, 1.0
        lbg = np.zeros(self.n_g)
        ubg = np.zeros(self.n_g)
        active = self.active_nodes(settle_by)
        path = slice(self.n_defects, self.n_defects + self.n_path)
        lbg[path], ubg[path] = self._node_term_bounds(active, band)
        accel = slice(path.stop, path.stop + self.n_accel)
        if self.limited:
            limit = math.inf if a_max is None else float(a_max)
            lbg[accel], ubg[accel] = -limit, limit
        bank = slice(accel.stop, accel.stop + self.n_bank)
        if self.n_bank:
            tangent = math.tan(float(self.model.bank_limit if bank_limit is None else bank_limit))
            lbg[bank], ubg[bank] = -tangent, tangent
        rate = slice(bank.stop, bank.stop + self.n_rate)
        if self.n_rate:
            lbg[rate], ubg[rate] = -float(self.model.roll_rate_limit), float(self.model.roll_rate_limit)  # type: ignore[arg-type]
        delay = slice(rate.stop, rate.stop + self.n_delay)
        if self.n_delay:
            lbg[delay], ubg[delay] = -bank_bound, bank_bound
        if self.parametric:
            lbg[delay.stop :], ubg[delay.stop :] = _curve_row_bounds(active)
        return {"lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg}

    def _node_term_bounds(self, active: np.ndarray, band: float) -> tuple[np.ndarray, np.ndarray]:
        """``|e| <= band`` and ``cos(chi - chi_t) >= 0`` at the active nodes, flattened node by node."""
        lower = np.full((self.intervals + 1, self.n_node_terms), -np.inf)
        upper = np.full((self.intervals + 1, self.n_node_terms), np.inf)
        lower[active, 0] = -band
        upper[active, 0] = band
        if self.forward:
            lower[active, 1] = 0.0
        return lower.ravel(), upper.ravel()

    def curve_bounds(self, w0: np.ndarray, bounds: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        """``bounds`` with the parametric curve's parameter window taken from the start ``w0``.

        At the nodes where the band holds (from ``t_s`` on) each ``w*_k`` may move within
        :data:`~acvf_design.analysis.ocp.transcription.CURVE_WINDOW` of the domain around ``w0``'s value (the
        start's closest parameter); before ``t_s`` the parameters do not enter any bounded row and are
        fixed at ``w0``'s values.
        Explicit and implicit paths: ``bounds`` unchanged.

        Parameters
        ----------
        w0
            The start's decision vector.
        bounds
            The problem's bounds (:meth:`bounds`).

        Returns
        -------
        dict
            The bounds with the parameter window.
        """
        if not self.parametric:
            return dict(bounds)
        out = {key: np.array(value, dtype=float, copy=True) for key, value in bounds.items()}
        first = self.n_states + self.n_controls
        band_rows = out["lbg"][self.n_defects : self.n_defects + self.n_path : self.n_node_terms]
        lower, upper = _parameter_window(self.spec, np.asarray(w0, dtype=float)[first:], np.isfinite(band_rows))
        out["lbx"][first:] = lower
        out["ubx"][first:] = upper
        return out

    # --- evaluating ------------------------------------------------------------------------------------

    def curve_parameters(self, states: np.ndarray) -> np.ndarray:
        """The closest parameter ``w*`` at each state (columns of ``states``), continuous on a closed curve.

        Parameters
        ----------
        states
            States ``(3, n)``: columns of ``(x, y, chi)``.

        Returns
        -------
        numpy.ndarray
            ``w*`` per state.
        """
        return _curve_parameters(self.spec, states)

    def path_values(self, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``e`` and ``chi_t`` at each state (columns of ``states``; the closest point found for a parametric curve).

        Parameters
        ----------
        states
            States ``(3, n)``: columns of ``(x, y, chi)`` (further rows, the bank of a lagged model, are ignored).

        Returns
        -------
        tuple of numpy.ndarray
            ``e`` (m) and ``chi_t`` (rad) per state.
        """
        states = np.asarray(states, dtype=float)[:3]
        n = states.shape[1]
        args = [states, self.curve_parameters(states).reshape(1, -1)] if self.parametric else [states]
        e, chi_t = (np.asarray(v, dtype=float).ravel() for v in self.path_terms.map(n)(*args))
        return e, chi_t

    def solve(self, w0: np.ndarray, bounds: Mapping[str, np.ndarray], label: str = "") -> SolveOutcome:
        """Run IPOPT from ``w0`` within ``bounds``, the curve window taken from ``w0``.

        Success means an accepted status (:data:`SUCCESS_STATUSES`), finite numbers and a violation
        <= :data:`MAX_VIOLATION`; an evaluation error inside IPOPT is an unsuccessful outcome, not raised.

        Parameters
        ----------
        w0
            The warm start's decision vector (:meth:`pack`).
        bounds
            ``lbx, ubx, lbg, ubg`` (:meth:`bounds`).
        label
            The start's name, carried into the outcome.

        Returns
        -------
        SolveOutcome
            IPOPT's verdict, checked against the bounds.
        """
        outcome = _solve_start(self.solver, w0, self.curve_bounds(w0, bounds), label)
        if self._effort is not None and outcome.w is not None:  # a roll delay: the effort without the lam term
            outcome.objective = _finite_or_none(float(self._effort(outcome.w)))
            outcome.success = outcome.success and outcome.objective is not None
        return outcome

    def rollout(self, start: Sequence[float], controls: np.ndarray, substeps: int = 1) -> tuple[np.ndarray, np.ndarray]:
        """Integrate the shooting model from ``start`` under ``controls`` (held on each interval).

        Returns the states at the ``N * substeps + 1`` sample times and the effort accumulated to each.
        With ``substeps > 1`` every interval is split into that many RK4 steps (a finer replay). Under a
        roll lag the bank (and the delay's state) start wings level.

        Parameters
        ----------
        start
            ``(x, y, chi)``.
        controls
            Course rates ``(N,)`` (rad/s); the commanded banks under a roll lag (:meth:`pack`).
        substeps
            RK4 steps per interval.

        Returns
        -------
        tuple of numpy.ndarray
            States ``(n_x, N * substeps + 1)`` and the effort accumulated to each sample.
        """
        initial = np.r_[np.asarray(start, dtype=float), np.zeros(self.n_x - 3), 0.0]
        fine_u = np.repeat(np.asarray(controls, dtype=float).reshape(self.n_u, self.intervals), substeps, axis=1)
        out = np.asarray(self._rollout_function(substeps)(initial, fine_u), dtype=float)
        out = np.hstack([initial.reshape(self.n_x + 1, 1), out])
        return out[: self.n_x], out[self.n_x]

    def _rollout_function(self, substeps: int) -> Any:
        """The step accumulated over ``N * substeps`` steps of ``h / substeps`` (built once per ``substeps``)."""
        if substeps not in self._rollouts:
            ca = _casadi()
            s = ca.SX.sym("s", self.n_x + 1)
            u = ca.SX.sym("u", self.n_u)
            s_next, q = self.step(s[: self.n_x], u, self.h / substeps)
            accumulate = ca.Function("accumulate", [s, u], [ca.vertcat(s_next, s[self.n_x] + q)])
            self._rollouts[substeps] = accumulate.mapaccum("rollout", self.intervals * substeps)
        return self._rollouts[substeps]


# --- the optimum replayed ------------------------------------------------------------------------------


#: Slack on the band when the replayed optimum's settling time is measured (m). The NLP holds
#: |e| <= band at the nodes only; between nodes and within IPOPT's tolerance the replay may exceed it
#: by micrometres (reported as ``max_band_excursion_m``), which would otherwise read "did not settle".
REPLAY_BAND_TOLERANCE = 1e-4


def _history(tr: Transcription, states: np.ndarray, effort: np.ndarray, controls: np.ndarray, substeps: int) -> dict[str, np.ndarray]:
    """Every :data:`HISTORY_KEYS` entry of the replay (law ``"ocp"``: ``chi_d = chi``, ``chi_tilde = 0``, α = 1)."""
    if tr.lagged:
        return _lagged_history(tr, states, effort)
    n = states.shape[1]
    e, chi_t = tr.path_values(states)
    v_g = np.asarray(tr.ground_speed.map(n)(states), dtype=float).ravel()
    fine_u = np.repeat(np.asarray(controls, dtype=float), substeps)
    chi_dot = np.r_[fine_u, fine_u[-1:]]
    history = {
        "t": np.linspace(0.0, tr.horizon, n),
        "x": states[0],
        "y": states[1],
        "chi": states[2],
        "v_g": v_g,
        "e": e,
        "chi_t": chi_t,
        "chi_d": states[2].copy(),
        "chi_tilde": np.zeros(n),
        "chi_c": states[2] + chi_dot,
        "chi_dot": chi_dot,
        "a_u": v_g * chi_dot,
        "phi": bank_command(chi_dot, v_g, crab_cosine(states[2], tr.model.airspeed, *tr.model.wind)),
        "effort": effort,
    }
    assert set(history) == set(HISTORY_KEYS)
    return history


def _lagged_history(tr: Transcription, states: np.ndarray, effort: np.ndarray) -> dict[str, np.ndarray]:
    """The replay's history under a roll lag: ``phi`` is the bank state, ``chi_dot`` its course rate at each sample."""
    n = states.shape[1]
    e, chi_t = tr.path_values(states)
    model = tr.model
    wind_x, wind_y = model.wind
    chi, phi = states[2], states[3]
    v_g = ground_speed(chi, model.airspeed, wind_x, wind_y)
    chi_dot = course_rate(chi, chi, 1.0, v_g, cos_crab=crab_cosine(chi, model.airspeed, wind_x, wind_y), phi=phi)
    history = {
        "t": np.linspace(0.0, tr.horizon, n),
        "x": states[0],
        "y": states[1],
        "chi": chi,
        "v_g": v_g,
        "e": e,
        "chi_t": chi_t,
        "chi_d": chi.copy(),
        "chi_tilde": np.zeros(n),
        "chi_c": chi + chi_dot,
        "chi_dot": chi_dot,
        "a_u": v_g * chi_dot,
        "phi": phi.copy(),
        "effort": effort,
    }
    assert set(history) == set(HISTORY_KEYS)
    return history


def replay(tr: Transcription, problem: OcpProblem, controls: np.ndarray, substeps: int | None = None) -> tuple[SimResult, float]:
    """The optimal control replayed with finer RK4 steps, as a :class:`SimResult`, and the largest |e| after t_s.

    The settling time is measured with the band widened by :data:`REPLAY_BAND_TOLERANCE`. Under a roll
    lag ``phi`` is the bank state and a sample counts as saturated where the commanded bank is at the limit.

    Parameters
    ----------
    tr
        The transcription the controls belong to.
    problem
        The request (start, settle-by time, band, model).
    controls
        Course rates ``(N,)`` (rad/s), each held over its interval; the commanded banks under a roll lag.
    substeps
        RK4 steps per interval; default the number that gives a step near the simulator's 1 ms.

    Returns
    -------
    tuple of (SimResult, float)
        The replay (law ``"ocp"``) and its largest ``|e|`` from ``t_s`` on (m).

    Examples
    --------
    >>> import numpy as np
    >>> from acvf_design.analysis.ocp.problem import OcpProblem
    >>> problem = OcpProblem("10*sin(0.05*x)", settle_by=8.0, intervals=20)
    >>> tr = Transcription(problem.spec, problem.model, problem.horizon, problem.intervals)
    >>> sim, excursion = replay(tr, problem, np.zeros(20))
    >>> sim.law, sim.history["t"].size
    ('ocp', 15001)
    """
    substeps = substeps or max(1, int(round(tr.h / DEFAULT_DT)))
    states, effort = tr.rollout(problem.start, controls, substeps)
    history = _history(tr, states, effort, controls, substeps)
    t, e = history["t"], history["e"]
    limit = problem.model.bank_limit
    if limit is None:
        saturated = np.zeros_like(t)
    elif tr.lagged:  # the command at the limit, held over each interval
        command = np.repeat(np.asarray(controls, dtype=float).reshape(tr.n_u, tr.intervals)[0], substeps)
        saturated = (np.abs(np.r_[command, command[-1:]]) >= limit * (1 - 1e-3)).astype(float)
    else:
        saturated = (np.abs(history["phi"]) >= limit * (1 - 1e-3)).astype(float)
    metrics = metrics_from_history(
        t, e, history["a_u"], float(effort[-1]), problem.band + REPLAY_BAND_TOLERANCE, phi=history["phi"], saturated=saturated
    )
    after = t >= problem.settle_by - 1e-12
    excursion = float(np.max(np.abs(e[after]))) if np.any(after) else 0.0
    sim = SimResult(
        path=problem.spec.text,
        law="ocp",
        params={"settle_by": float(problem.settle_by), "intervals": float(tr.intervals)},
        model=problem.model,
        start=tuple(float(v) for v in problem.start),
        dt=tr.h / substeps,
        history=history,
        metrics=metrics,
        label=f"minimum effort (settle by {problem.settle_by:g} s)",
    )
    return sim, excursion


# --- what the optimum does near a curve's singular sets ------------------------------------------------


def curve_checks(tr: Transcription, problem: OcpProblem, w: np.ndarray, trajectory: SimResult) -> dict[str, Any] | None:
    """What the optimum does near a curve's singular sets (``None`` for an explicit path).

    Parameters
    ----------
    tr
        The transcription solved.
    problem
        The request.
    w
        The optimum's decision vector.
    trajectory
        Its replay (:func:`replay`).

    Returns
    -------
    dict or None
        ``kind``, the error used, what was checked and ``warnings``.

    Notes
    -----
    Implicit curves: the NLP uses the smooth error ``s phi/|grad phi|``, which is not a distance near a
    critical point of phi; the replayed optimum is checked against the guard regions of the generated law
    (:func:`acvf_design.geometry.level_set.guard_summary`) and a warning is given where it enters one. Parametric
    curves: at every node from ``t_s`` on, the NLP's error (at its own ``w*_k``) is compared with the error
    at the true closest point (a dense global search); a difference means the window held the parameter
    on another branch, and is a warning. The smallest ``F'/|r'|² = 1 - kappa e`` there is reported too.

    Examples
    --------
    >>> import numpy as np
    >>> from acvf_design.analysis.ocp.problem import OcpProblem
    >>> from acvf_design.analysis.ocp.warm_starts import straight_guess
    >>> problem = OcpProblem("10*sin(0.05*x)", settle_by=8.0, intervals=20)
    >>> tr = Transcription(problem.spec, problem.model, problem.horizon, problem.intervals)
    >>> sim, _ = replay(tr, problem, np.zeros(20))
    >>> curve_checks(tr, problem, straight_guess(tr, problem.start), sim) is None  # y = f(x): nothing to check
    True
    """
    spec = problem.spec
    if isinstance(spec, ImplicitCurve):
        return _implicit_checks(tr, trajectory)
    if isinstance(spec, ParametricCurve):
        return _parametric_checks(tr, problem, w)
    return None


def _implicit_checks(tr: Transcription, trajectory: SimResult) -> dict[str, Any]:
    """The guard summary of the replayed optimum, with a warning when it enters a guard region."""
    from acvf_design.geometry.level_set import guard_summary

    warnings_: list[str] = []
    h = trajectory.history
    summary = guard_summary(tr.geometry, h["x"], h["y"])  # type: ignore[arg-type]
    if summary["inside_guard"]:
        near = ", ".join(f"({p['x']:g}, {p['y']:g}) {p['kind']}" for p in summary["critical_points"] if p["inside_disc"])
        warnings_.append(
            f"the optimum passes through the guard region of the law ({summary['inside_guard']} of {summary['samples']} replay samples"
            + (f"; near {near}" if near else "")
            + "): there the smooth error s*phi/|grad phi| the bound uses is not a distance"
        )
    return {"kind": "implicit", "error": "s*phi/|grad phi| (smooth, unguarded)", "guard": summary, "warnings": warnings_}


def _parametric_checks(tr: Transcription, problem: OcpProblem, w: np.ndarray) -> dict[str, Any]:
    """The NLP's error at its own ``w*_k`` against the true closest point's, after ``t_s``, and the smallest ``F'/|r'|²``."""
    from acvf_design.geometry.parametric import EVOLUTE_DELTA

    warnings_: list[str] = []
    states, _ = tr.unpack(w)
    curve_w = tr.unpack_curve(w)
    assert curve_w is not None
    active = tr.active_nodes(problem.settle_by)
    e_nlp = np.asarray(tr.path_terms.map(tr.intervals + 1)(states[:3], curve_w.reshape(1, -1))[0], dtype=float).ravel()
    e_true, _ = tr.path_values(states)
    gap = float(np.max(np.abs(e_nlp[active] - e_true[active]))) if np.any(active) else 0.0
    if gap > 1e-6:
        warnings_.append(
            f"at some node after t_s the NLP's closest-point parameter is not the true closest point (|e| differs by {gap:.3g} m): "
            "the parameter window held it on another branch"
        )
    fp = np.asarray(tr.curve_rows.map(tr.intervals + 1)(states[:3], curve_w.reshape(1, -1)), dtype=float)[1]
    return {
        "kind": "parametric",
        "error": "signed distance to the closest point, w*_k a decision variable per node with (r(w*) - p).r' = 0",
        "window_fraction": CURVE_WINDOW,
        "max_error_gap_after_settle_by_m": gap,
        "min_fp_ratio_after_settle_by": float(np.min(fp[active])) if np.any(active) else None,
        "evolute_delta": EVOLUTE_DELTA,
        "warnings": warnings_,
    }


__all__ = [
    "CURVE_WINDOW",
    "LAG_FRACTION_WEIGHT",
    "LAG_STEP_FRACTION",
    "MAX_VIOLATION",
    "REPLAY_BAND_TOLERANCE",
    "SUCCESS_STATUSES",
    "SolveOutcome",
    "Transcription",
    "UNLIMITED_BANK",
    "curve_checks",
    "replay",
]
