"""The minimum-effort optimal-control problem: the best effort any course-rate history can achieve.

Minimise the control effort ``J = ∫₀ᵀ a_u² dt`` (``a_u = v_g χ̇``) over the course-rate history
``u(t) = χ̇(t)`` subject to

- the vehicle model the simulator flies (:mod:`acvf_design.sim.model`: ``ground_speed`` and
  ``kinematics`` evaluated with ``xp = casadi``), states ``(x, y, χ)``, from the given start;
- ``|e(t)| <= band`` (0.2 m, the settling band) at every node ``t_k >= t_s``, the settle-by time,
  with ``e(x, y)`` the path's symbolic error map (:func:`acvf_design.geometry.base.geometry`) converted
  by :func:`acvf_design.codegen.casadi_backend.to_casadi`, not re-typed;
- forward flight along the path after ``t_s``: ``cos(χ - χ_t) >= 0`` (the path is flown in its
  direction, toward +x for ``y = f(x)``, the curve's direction s or d for a curve; without it the optimum on the Table I scenario turns round
  and flies the path backwards into the wind, where the ground speed is lower);
- optionally ``|a_u| <= a_max`` at both ends of every interval.

**Curves** (``shared/GENERAL_CURVES.md``). An implicit curve's error is the smooth, unguarded
``e = s phi/|grad phi|`` of its geometry, converted like any other (the forward constraint uses its
``chi_t = atan2(s phi_x, -s phi_y)``); a start where it is undefined (a critical point of phi) is refused,
and where the optimum passes through the law's guard region around a critical point — where that error is
not a distance — the result carries a warning (:func:`curve_checks`). A parametric curve's error is the
signed distance to the closest point, which is not a function of (x, y) in closed form: the closest-point
parameter ``w*_k`` of every node is a decision variable, tied to the node's position from ``t_s`` on by
the orthogonality condition ``(r(w*_k) - p_k)·r'(w*_k)/|r'| = 0`` and the local-minimum condition
``F'/|r'|² = 1 - kappa e >= delta`` (0.05: off the evolute), and held within :data:`CURVE_WINDOW` of the
domain around the warm start's closest parameter, so that the stationary point is the closest one on the
same branch (not the far side of a loop, nor the other branch at a figure-eight's crossing). Then
``e = d((x - X)Y' - (y - Y)X')/|r'|`` and ``chi_t = atan2(d Y', d X')`` at ``w*_k``. Before ``t_s`` the
parameters enter no bounded row and are fixed at the warm start's. The replay and the check compare each
node's error with the one at the true closest point (a dense global search).

Transcription: direct multiple shooting, ``N`` intervals of ``h = T/N``, the control constant on each
interval, one RK4 step per interval with the effort integrated as a quadrature in the same step.
The step is an SX function mapped over the intervals (``Function.map``) and the NLP is an MX graph of
the mapped calls, solved with the IPOPT that ships with CasADi (exact Hessian). Building it this way
takes ~0.03 s at N = 750, against ~0.7 s for the fully expanded SX graph, and the solve ~0.2 s
against ~0.1 s (measured on an idle 2-core machine; see :func:`ocp_benchmark`).

The problem is non-convex, so it is solved from several warm starts — every registered law's
closed-loop trajectory, plus rollouts of perturbed copies of their course-rate histories — and the best
converged result is kept. That is the *best bound found*, a local optimum of the discretised problem,
not a certified minimum. The discretisation is checked by solving again at ``2N`` from the ``N``
solution.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from acvf_design.errors import InfeasibleError, ParameterError
from acvf_design.paths.language import PathSpec, parse_path
from acvf_design.sim.metrics import SETTLING_BAND, metrics_from_history
from acvf_design.sim.model import Model, ground_speed, kinematics
from acvf_design.sim.simulate import DEFAULT_DT, HISTORY_KEYS, TABLE1_START, SimResult

#: IPOPT statuses accepted as a solution (``Solved_To_Acceptable_Level`` only with a small violation).
SUCCESS_STATUSES = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
#: Largest constraint violation accepted in a converged solution (m or rad: band, shooting defects, bounds).
MAX_VIOLATION = 1e-5
#: Slack on the band when the replayed optimum's settling time is measured (m). The NLP holds
#: |e| <= band at the nodes only; between nodes and within IPOPT's tolerance the replay may exceed it
#: by micrometres (reported as ``max_band_excursion_m``), which would otherwise read "did not settle".
REPLAY_BAND_TOLERANCE = 1e-4
#: Default number of shooting intervals (h = 0.02 s over the 15 s of Table I).
DEFAULT_INTERVALS = 750
#: IPOPT's iteration limit per start: warm starts from the laws converge in 20-50 iterations.
DEFAULT_MAX_ITER = 200
#: What the reported bound is.
BOUND_KIND = "best local optimum found from the warm starts (not a certified minimum)"
#: Half-width, as a fraction of the parameter domain, of the window each closest-point parameter of a
#: parametric curve may move in around the start's value (an eighth: far from the far side of a loop,
#: at T/2, and from the other branch at a figure-eight's crossing).
CURVE_WINDOW = 1.0 / 8.0


def _casadi() -> Any:
    import casadi

    return casadi


# ---------------------------------------------------------------------------------------------------
# The problem statement
# ---------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class OcpProblem:
    """One minimum-effort request.

    Attributes
    ----------
    path
        Path text (parsed by :func:`acvf_design.paths.language.parse_path`, so a curve is flown counter-clockwise)
        or a :class:`PathSpec` (a curve in either direction: ``parse_path(text, direction="cw")``).
    settle_by
        ``t_s`` in s: ``|e| <= band`` at every node from ``t_s`` to the horizon; ``0 < t_s < horizon``.
    start
        ``(x, y, chi)``, chi in radians.
    model
        Airspeed, wind and the optional ``a_max``.
    horizon
        ``T`` in s, the interval the effort is integrated over (Table I: 15 s).
    intervals
        ``N``, the number of shooting intervals.
    band
        Half-width of the settling band in m.
    forward
        Require ``cos(chi - chi_t) >= 0`` after ``t_s`` (fly the path in its direction).
    """

    path: str | PathSpec
    settle_by: float
    start: tuple[float, float, float] = TABLE1_START
    model: Model = field(default_factory=Model)
    horizon: float = 15.0
    intervals: int = DEFAULT_INTERVALS
    band: float = SETTLING_BAND
    forward: bool = True

    def __post_init__(self) -> None:
        check_request(self.settle_by, self.horizon, self.intervals, self.band, self.start)

    @property
    def spec(self) -> PathSpec:
        """The parsed path."""
        return parse_path(self.path) if isinstance(self.path, str) else self.path

    @property
    def step(self) -> float:
        """``h = T / N`` in s."""
        return self.horizon / self.intervals


def check_request(
    settle_by: float, horizon: float, intervals: int, band: float = SETTLING_BAND, start: Sequence[float] = TABLE1_START
) -> None:
    """Refuse a request that cannot be posed, each with a one-line :class:`ParameterError`.

    Raises
    ------
    ParameterError
        Non-finite or non-positive settle-by time, one at or beyond the horizon, fewer than 2
        intervals, a non-positive band, or a start that is not three finite numbers.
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
    if not (math.isfinite(band) and band > 0):
        raise ParameterError(f"settling band must be positive, got {band:g} m")
    if len(start) != 3 or not all(math.isfinite(float(v)) for v in start):
        raise ParameterError("start must be three finite numbers x, y, chi")


# ---------------------------------------------------------------------------------------------------
# The transcription: variables, dynamics, constraints, objective, solver
# ---------------------------------------------------------------------------------------------------


@dataclass
class SolveOutcome:
    """What IPOPT returned from one warm start."""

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
        return {
            "label": self.label,
            "status": self.status,
            "success": self.success,
            "objective": self.objective,
            "iterations": self.iterations,
            "solve_time_s": self.solve_time_s,
            "max_violation": self.max_violation,
        }


def _finite_or_none(value: float) -> float | None:
    value = float(value)
    return value if math.isfinite(value) else None


class Transcription:
    """The multiple-shooting NLP of a path, model and grid, built once and solved from many starts.

    The structure depends only on the path, the model, ``T``, ``N``, whether ``a_max`` is set and
    ``forward``; the start, the settle-by time, the band and ``a_max``'s value enter as bounds, so one
    transcription serves a whole Pareto front.

    Parameters
    ----------
    spec
        The path.
    model
        Airspeed, wind and the optional acceleration limit.
    horizon, intervals
        ``T`` and ``N``.
    forward
        Add the forward-flight constraint ``cos(chi - chi_t)`` (bounded below by 0 after ``t_s``).
    max_iter
        IPOPT's iteration limit per start.
    ipopt_options
        Extra IPOPT options (``{"tol": 1e-9}``; the ``ipopt.`` prefix is added).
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
        ca = _casadi()
        from acvf_design import symbols as S
        from acvf_design.codegen.casadi_backend import to_casadi
        from acvf_design.geometry.base import geometry

        t0 = time.perf_counter()
        self.spec, self.model, self.horizon, self.intervals, self.forward = spec, model, float(horizon), int(intervals), forward
        self.limited = model.a_max is not None
        n, h = self.intervals, self.horizon / self.intervals
        self.h = h
        wx, wy = model.wind

        # --- variables: w = [x_0, y_0, chi_0, x_1, ..., chi_N, u_0, ..., u_{N-1}] ---------------------
        # (a parametric curve adds its closest-point parameters w*_0, ..., w*_N after the controls)
        self.parametric = spec.kind == "parametric"
        self.n_states = 3 * (n + 1)
        self.n_curve = n + 1 if self.parametric else 0
        self.n_w = self.n_states + n + self.n_curve
        w = ca.MX.sym("w", self.n_w)
        states = ca.reshape(w[: self.n_states], 3, n + 1)
        controls = ca.reshape(w[self.n_states : self.n_states + n], 1, n)
        curve_w = ca.reshape(w[self.n_states + n :], 1, n + 1) if self.parametric else None

        # --- dynamics: the simulator's model with xp = casadi; one RK4 step with the effort quadrature --
        s = ca.SX.sym("s", 3)
        u = ca.SX.sym("u")
        dt = ca.SX.sym("dt")

        def rhs(state: Any, rate: Any) -> tuple[Any, Any]:
            v_g = ground_speed(state[2], model.airspeed, wx, wy, ca)
            x_dot, y_dot = kinematics(state[2], v_g, ca)
            a_u = v_g * rate
            return ca.vertcat(x_dot, y_dot, rate), a_u * a_u

        k1, q1 = rhs(s, u)
        k2, q2 = rhs(s + dt / 2 * k1, u)
        k3, q3 = rhs(s + dt / 2 * k2, u)
        k4, q4 = rhs(s + dt * k3, u)
        s_next = s + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        q_step = dt / 6 * (q1 + 2 * q2 + 2 * q3 + q4)
        self.step = ca.Function("rk4_step", [s, u, dt], [s_next, q_step], ["s", "u", "dt"], ["s_next", "q"])
        v_g_node = ground_speed(s[2], model.airspeed, wx, wy, ca)
        self.ground_speed = ca.Function("v_g", [s], [v_g_node])

        # The path's error map, converted from its symbolic form. For an implicit curve this is the
        # smooth, unguarded e = s phi/|grad phi| (the guard is a law's, not the path's; see check_curve).
        # For a parametric curve e depends on the closest-point parameter w*, a decision variable per
        # node tied to the state by the orthogonality condition (see curve_bounds).
        geom = geometry(spec)
        self.geometry = geom
        wk = ca.SX.sym("wk")
        env = {S.x: s[0], S.y: s[1]}
        if self.parametric:
            from acvf_design.geometry.parametric import W_STAR, node_expressions

            env[W_STAR] = wk
            exprs = node_expressions(geom)  # type: ignore[arg-type]
        else:
            exprs = {"e": geom.e, "chi_t": geom.chi_t}
        extra = sorted(str(v) for v in (exprs["e"].free_symbols | exprs["chi_t"].free_symbols) - set(env))
        if extra:
            raise ParameterError(
                f"the optimal-control bound needs the error as a function of x and y; on path '{spec.text}' it also depends on "
                f"{', '.join(extra)}: use an explicit path, an implicit or a parametric curve"
            )
        try:
            e_expr = to_casadi(exprs["e"], env)
            chi_t_expr = to_casadi(exprs["chi_t"], env)
            curve_rows = [to_casadi(exprs["residual"], env), to_casadi(exprs["fp_ratio"], env)] if self.parametric else []
        except NotImplementedError as exc:
            raise ParameterError(f"path '{spec.text}' has no CasADi form for the optimal-control bound: {exc}") from None
        node_inputs = [s, wk] if self.parametric else [s]
        self.path_terms = ca.Function("path_terms", node_inputs, [e_expr, chi_t_expr])
        node_terms = [e_expr, ca.cos(s[2] - chi_t_expr)] if forward else [e_expr]
        node_fn = ca.Function("node_terms", node_inputs, [ca.vertcat(*node_terms)])
        self.n_node_terms = len(node_terms)
        node_args = [states, curve_w] if self.parametric else [states]

        step_map = self.step.map(n)
        next_states, quadratures = step_map(states[:, :n], controls, h)

        # --- constraints: shooting defects, band and forward flight at nodes, optional |a_u| <= a_max -
        defects = ca.vec(next_states - states[:, 1:])
        path_rows = ca.vec(node_fn.map(n + 1)(*node_args))
        rows = [defects, path_rows]
        if self.limited:
            speeds = self.ground_speed.map(n + 1)(states)
            accel = ca.vertcat(speeds[:, :n] * controls, speeds[:, 1:] * controls)
            rows.append(ca.vec(accel))
        self.n_accel = 2 * n if self.limited else 0
        if self.parametric:
            # closest point at each node: (r(w*) - p)·r'/|r'| = 0 and F'/|r'|² = 1 - kappa e >= delta
            self.curve_rows = ca.Function("curve_rows", node_inputs, [ca.vertcat(*curve_rows)])
            rows.append(ca.vec(self.curve_rows.map(n + 1)(*node_args)))
        g = ca.vertcat(*rows)
        self.n_defects = 3 * n
        self.n_path = self.n_node_terms * (n + 1)
        self.n_g = int(g.shape[0])

        # --- objective: J = ∫ a_u² dt, the RK4 quadrature summed over the intervals ------------------
        objective = ca.sum2(quadratures)

        # --- solver: IPOPT with the exact Hessian, quiet ------------------------------------------------
        options: dict[str, Any] = {
            "print_time": False,
            "ipopt.print_level": 0,
            "ipopt.sb": "yes",
            "ipopt.max_iter": int(max_iter),
            "ipopt.hessian_approximation": "exact",
        }
        for key, value in (ipopt_options or {}).items():
            options[key if key.startswith("ipopt.") else f"ipopt.{key}"] = value
        self.solver = ca.nlpsol("acvf_min_effort", "ipopt", {"x": w, "f": objective, "g": g}, options)
        self.build_time_s = time.perf_counter() - t0
        self._rollouts: dict[int, Any] = {}

    # --- layout helpers ------------------------------------------------------------------------------

    @property
    def times(self) -> np.ndarray:
        """Node times ``t_k = k h``, k = 0..N."""
        return np.linspace(0.0, self.horizon, self.intervals + 1)

    def pack(self, states: np.ndarray, controls: np.ndarray, curve_w: np.ndarray | None = None) -> np.ndarray:
        """Decision vector from states ``(3, N+1)`` and controls ``(N,)``.

        On a parametric curve the closest-point parameters ``curve_w`` ``(N+1,)`` follow; by default they
        are found from the states (:meth:`curve_parameters`).
        """
        parts = [np.asarray(states, dtype=float).T.ravel(), np.asarray(controls, dtype=float).ravel()]
        if self.parametric:
            parts.append(self.curve_parameters(states) if curve_w is None else np.asarray(curve_w, dtype=float).ravel())
        return np.concatenate(parts)

    def unpack(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """States ``(3, N+1)`` and controls ``(N,)`` of a decision vector."""
        w = np.asarray(w, dtype=float).ravel()
        end = self.n_states + self.intervals
        return w[: self.n_states].reshape(self.intervals + 1, 3).T.copy(), w[self.n_states : end].copy()

    def unpack_curve(self, w: np.ndarray) -> np.ndarray | None:
        """The closest-point parameters ``(N+1,)`` of a decision vector (``None`` unless the path is parametric)."""
        if not self.parametric:
            return None
        return np.asarray(w, dtype=float).ravel()[self.n_states + self.intervals :].copy()

    def bounds(
        self, start: Sequence[float], settle_by: float, band: float = SETTLING_BAND, a_max: float | None = None
    ) -> dict[str, np.ndarray]:
        """``lbx, ubx, lbg, ubg`` for a start, settle-by time, band and acceleration limit."""
        lbx = np.full(self.n_w, -np.inf)
        ubx = np.full(self.n_w, np.inf)
        lbx[:3] = ubx[:3] = np.asarray(start, dtype=float)
        lbg = np.zeros(self.n_g)
        ubg = np.zeros(self.n_g)
        active = self.times >= settle_by - 1e-9 * max(1.0, self.horizon)
        if self.parametric:
            from acvf_design.geometry.parametric import EVOLUTE_DELTA

            curve_lb = np.full((self.intervals + 1, 2), -np.inf)
            curve_ub = np.full((self.intervals + 1, 2), np.inf)
            curve_lb[active] = (0.0, EVOLUTE_DELTA)
            curve_ub[active, 0] = 0.0
            start_row = self.n_defects + self.n_path + self.n_accel
            lbg[start_row:] = curve_lb.ravel()
            ubg[start_row:] = curve_ub.ravel()
        path_lb = np.full((self.intervals + 1, self.n_node_terms), -np.inf)
        path_ub = np.full((self.intervals + 1, self.n_node_terms), np.inf)
        path_lb[active, 0] = -band
        path_ub[active, 0] = band
        if self.forward:
            path_lb[active, 1] = 0.0
        sl = slice(self.n_defects, self.n_defects + self.n_path)
        lbg[sl] = path_lb.ravel()
        ubg[sl] = path_ub.ravel()
        if self.limited:
            limit = math.inf if a_max is None else float(a_max)
            lbg[self.n_defects + self.n_path : self.n_defects + self.n_path + self.n_accel] = -limit
            ubg[self.n_defects + self.n_path : self.n_defects + self.n_path + self.n_accel] = limit
        return {"lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg}

    def curve_bounds(self, w0: np.ndarray, bounds: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        """``bounds`` with the parametric curve's parameter window taken from the start ``w0``.

        At the nodes where the band holds (from ``t_s`` on) each ``w*_k`` may move within
        :data:`CURVE_WINDOW` of the domain around ``w0``'s value (the start's closest parameter), so the
        orthogonality condition picks the closest point on the same branch, not a farther stationary
        point (the far side of a loop, or the other branch at a figure-eight's crossing); open curves are
        also held to their domain. Before ``t_s`` the parameters do not enter any bounded row and are
        fixed at ``w0``'s values. Explicit and implicit paths: ``bounds`` unchanged.
        """
        if not self.parametric:
            return dict(bounds)
        out = {key: np.array(value, dtype=float, copy=True) for key, value in bounds.items()}
        first = self.n_states + self.intervals
        w_start = np.asarray(w0, dtype=float)[first:]
        band_rows = out["lbg"][self.n_defects : self.n_defects + self.n_path : self.n_node_terms]
        active = np.isfinite(band_rows)
        lo, hi = (float(v) for v in self.spec.domain)  # type: ignore[misc]
        half = CURVE_WINDOW * (hi - lo)
        lower = np.where(active, w_start - half, w_start)
        upper = np.where(active, w_start + half, w_start)
        if not self.spec.closed:
            lower, upper = np.clip(lower, lo, hi), np.clip(upper, lo, hi)
        out["lbx"][first:] = lower
        out["ubx"][first:] = upper
        return out

    def curve_parameters(self, states: np.ndarray) -> np.ndarray:
        """The closest parameter ``w*`` at each state (columns of ``states``), continuous on a closed curve."""
        from acvf_design.geometry.parametric import project_points, unwrap_parameter

        states = np.asarray(states, dtype=float)
        return unwrap_parameter(self.spec, project_points(self.spec, states[0], states[1]))

    def path_values(self, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``e`` and ``chi_t`` at each state (columns of ``states``; the closest point found for a parametric curve)."""
        states = np.asarray(states, dtype=float)
        n = states.shape[1]
        args = [states, self.curve_parameters(states).reshape(1, -1)] if self.parametric else [states]
        e, chi_t = (np.asarray(v, dtype=float).ravel() for v in self.path_terms.map(n)(*args))
        return e, chi_t

    # --- solving ---------------------------------------------------------------------------------

    def solve(self, w0: np.ndarray, bounds: Mapping[str, np.ndarray], label: str = "") -> SolveOutcome:
        """Run IPOPT from ``w0``; success means an accepted status and a violation <= :data:`MAX_VIOLATION`."""
        t0 = time.perf_counter()
        bounds = self.curve_bounds(w0, bounds)
        try:
            sol = self.solver(x0=np.asarray(w0, dtype=float), **bounds)
        except RuntimeError as exc:  # an evaluation error inside IPOPT's callbacks
            return SolveOutcome(label, f"error: {' '.join(str(exc).split())[:200]}", False, None, 0, time.perf_counter() - t0, None)
        elapsed = time.perf_counter() - t0
        stats = self.solver.stats()
        status = str(stats.get("return_status", "unknown"))
        iterations = int(stats.get("iter_count", 0))
        w = np.asarray(sol["x"], dtype=float).ravel()
        g = np.asarray(sol["g"], dtype=float).ravel()
        objective = _finite_or_none(float(sol["f"]))
        finite = bool(np.all(np.isfinite(w)) and np.all(np.isfinite(g)))
        violation = None
        if finite:
            over = np.maximum(bounds["lbg"] - g, g - bounds["ubg"])
            fixed = np.maximum(bounds["lbx"] - w, w - bounds["ubx"])
            violation = float(max(0.0, np.max(over, initial=0.0), np.max(fixed, initial=0.0)))
        success = status in SUCCESS_STATUSES and finite and objective is not None and violation is not None and violation <= MAX_VIOLATION
        return SolveOutcome(label, status, success, objective, iterations, elapsed, violation, w if finite else None)

    def rollout(self, start: Sequence[float], controls: np.ndarray, substeps: int = 1) -> tuple[np.ndarray, np.ndarray]:
        """Integrate the shooting model from ``start`` under ``controls`` (held on each interval).

        Returns the states at the ``N * substeps + 1`` sample times and the effort accumulated to each.
        With ``substeps > 1`` every interval is split into that many RK4 steps (a finer replay).
        """
        ca = _casadi()
        if substeps not in self._rollouts:
            steps = self.intervals * substeps

            s = ca.SX.sym("s", 4)
            u = ca.SX.sym("u")
            s_next, q = self.step(s[:3], u, self.h / substeps)
            accumulate = ca.Function("accumulate", [s, u], [ca.vertcat(s_next, s[3] + q)])
            self._rollouts[substeps] = accumulate.mapaccum("rollout", steps)
        fine_u = np.repeat(np.asarray(controls, dtype=float).ravel(), substeps)
        out = np.asarray(self._rollouts[substeps](np.r_[np.asarray(start, dtype=float), 0.0], fine_u.reshape(1, -1)), dtype=float)
        out = np.hstack([np.r_[np.asarray(start, dtype=float), 0.0].reshape(4, 1), out])
        return out[:3], out[3]


# ---------------------------------------------------------------------------------------------------
# Warm starts
# ---------------------------------------------------------------------------------------------------


@dataclass
class LawRun:
    """One law's closed-loop run used as a warm start (``sim`` is ``None`` when the law failed)."""

    law: str
    sim: SimResult | None
    error: str | None = None
    simulate_time_s: float = 0.0


def law_runs(
    path: str | PathSpec,
    start: Sequence[float],
    model: Model,
    horizon: float,
    laws: Sequence[str] | None = None,
    params: Mapping[str, Mapping[str, float]] | None = None,
    dt: float = DEFAULT_DT,
) -> list[LawRun]:
    """Fly every law (default: every registered one) over the horizon; a law that fails is recorded, not raised.

    Parameters
    ----------
    params
        Per-law parameters, ``{"proposed": {"k": 0.12}}``; laws not named fly their defaults.
    """
    from acvf_design.laws import law_names
    from acvf_design.sim.simulate import simulate

    runs = []
    for name in laws if laws is not None else law_names():
        t0 = time.perf_counter()
        try:
            sim = simulate(path, name, tuple(start), model, dict((params or {}).get(name, {})), duration=horizon, dt=dt)
        except Exception as exc:  # other engineers' laws may fail on some paths: skip them, say why
            runs.append(LawRun(name, None, f"{type(exc).__name__}: {' '.join(str(exc).split())}", time.perf_counter() - t0))
            continue
        runs.append(LawRun(name, sim, None, time.perf_counter() - t0))
    return runs


def guess_from_history(tr: Transcription, history: Mapping[str, np.ndarray]) -> np.ndarray:
    """A decision vector from a recorded run: its states at the nodes, the course rate as node differences."""
    t = tr.times
    src_t = np.asarray(history["t"], dtype=float)
    states = np.vstack([np.interp(t, src_t, np.asarray(history[key], dtype=float)) for key in ("x", "y", "chi")])
    controls = np.diff(states[2]) / tr.h
    return tr.pack(states, controls)


def perturbed_guess(tr: Transcription, start: Sequence[float], base: np.ndarray, rng: np.random.Generator, scale: float) -> np.ndarray:
    """The base guess's course rate plus smooth noise (1 s moving average, ``scale`` × its RMS), rolled out."""
    _, controls = tr.unpack(base)
    width = max(1, int(round(1.0 / tr.h)))
    noise = np.convolve(rng.standard_normal(tr.intervals + width - 1), np.ones(width) / width, mode="valid")
    noise /= max(float(np.std(noise)), 1e-12)
    rms = float(np.sqrt(np.mean(controls**2))) or 0.1
    perturbed = controls + scale * rms * noise
    states, _ = tr.rollout(start, perturbed)
    return tr.pack(states, perturbed)


# ---------------------------------------------------------------------------------------------------
# Results
# ---------------------------------------------------------------------------------------------------


@dataclass
class LawGap:
    """One law beside the bound: its settling time, effort, and effort / bound."""

    law: str
    settled: bool
    settling_time_s: float | None
    control_effort: float
    ratio_to_bound: float
    settles_by_deadline: bool

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready record."""
        return {
            "law": self.law,
            "settled": self.settled,
            "settling_time_s": self.settling_time_s,
            "control_effort": self.control_effort,
            "ratio_to_bound": self.ratio_to_bound,
            "settles_by_deadline": self.settles_by_deadline,
        }


@dataclass
class OcpResult:
    """The best minimum-effort solution found, how it was found, and every law beside it.

    Attributes
    ----------
    effort_lower_bound
        The best objective ``J`` over the converged starts (m²/s³) — a local optimum, see :data:`BOUND_KIND`.
    solver_status, iterations
        IPOPT's status and iteration count for the start that gave it.
    build_time_s, solve_time_s
        Time to build the NLP, and IPOPT's time summed over every start (refinement excluded).
    best_start
        Label of the winning start (a law name, ``"<law>+perturbed#i"``, or a caller's label).
    starts
        Every start tried, with its status and objective.
    trajectory
        The optimum replayed with RK4 at ``substeps`` steps per interval, as a :class:`SimResult`
        (law ``"ocp"``; ``chi_d = chi``, ``chi_tilde = 0``, ``chi_c = chi + chi_dot``, i.e. α = 1);
        its settling time is measured with the band widened by :data:`REPLAY_BAND_TOLERANCE`.
    laws
        Every law that flew, with its effort / bound.
    refinement
        The 2N check: ``intervals``, ``bound``, ``rel_diff``, ``status`` (``None`` when not run).
    """

    problem: OcpProblem
    effort_lower_bound: float
    solver_status: str
    iterations: int
    build_time_s: float
    solve_time_s: float
    best_start: str
    starts: list[SolveOutcome]
    trajectory: SimResult
    laws: list[LawGap]
    skipped_laws: dict[str, str]
    refinement: dict[str, Any] | None
    max_band_excursion_m: float
    states: np.ndarray = field(repr=False)
    controls: np.ndarray = field(repr=False)
    curve: dict[str, Any] | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (no histories, no NaN)."""
        p = self.problem
        traj = self.trajectory.metrics
        return {
            "effort_lower_bound": self.effort_lower_bound,
            "bound_kind": BOUND_KIND,
            "solver_status": self.solver_status,
            "iterations": self.iterations,
            "build_time_s": self.build_time_s,
            "solve_time_s": self.solve_time_s,
            "best_start": self.best_start,
            "settle_by_s": p.settle_by,
            "horizon_s": p.horizon,
            "intervals": p.intervals,
            "band_m": p.band,
            "forward": p.forward,
            "a_max": p.model.a_max,
            "path": p.spec.text,
            "start": {"x": p.start[0], "y": p.start[1], "chi_deg": round(math.degrees(p.start[2]), 9)},
            "airspeed": p.model.airspeed,
            "wind": {"speed": p.model.wind_speed, "direction_deg": round(math.degrees(p.model.wind_direction), 9)},
            "discretisation": self.refinement,
            "trajectory": {
                "replay_effort": traj.control_effort,
                "settling_time_s": traj.settling_time_s,
                "peak_accel": traj.peak_accel,
                "max_band_excursion_m": self.max_band_excursion_m,
                "replay_dt": self.trajectory.dt,
            },
            "starts": [s.to_dict() for s in self.starts],
            "laws": [g.to_dict() for g in self.laws],
            "skipped_laws": dict(self.skipped_laws),
            "curve": self.curve,
        }


# ---------------------------------------------------------------------------------------------------
# Solving from many starts
# ---------------------------------------------------------------------------------------------------


def _infeasible_message(problem: OcpProblem, outcomes: Sequence[SolveOutcome], note: str = "") -> str:
    counts: dict[str, int] = {}
    for o in outcomes:
        counts[o.status] = counts.get(o.status, 0) + 1
    statuses = ", ".join(f"{status} x{count}" for status, count in counts.items()) or "no start could be formed"
    limit = f" with |a_u| <= {problem.model.a_max:g} m/s^2" if problem.model.a_max is not None else ""
    return (
        f"infeasible: no converged solution settles within {problem.band:g} m by {problem.settle_by:g} s{limit} "
        f"(IPOPT status from {len(outcomes)} start(s): {statuses}{note}); no bound is reported"
    )


def replay(tr: Transcription, problem: OcpProblem, controls: np.ndarray, substeps: int | None = None) -> tuple[SimResult, float]:
    """The optimal control replayed with finer RK4 steps, as a :class:`SimResult`, and the largest |e| after t_s.

    ``substeps`` defaults to the number that gives a step near the simulator's 1 ms.
    """
    substeps = substeps or max(1, int(round(tr.h / DEFAULT_DT)))
    states, effort = tr.rollout(problem.start, controls, substeps)
    n = states.shape[1]
    t = np.linspace(0.0, tr.horizon, n)
    e, chi_t = tr.path_values(states)
    v_g = np.asarray(tr.ground_speed.map(n)(states), dtype=float).ravel()
    fine_u = np.repeat(np.asarray(controls, dtype=float), substeps)
    chi_dot = np.r_[fine_u, fine_u[-1:]]
    history = {
        "t": t,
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
        "effort": effort,
    }
    assert set(history) == set(HISTORY_KEYS)
    metrics = metrics_from_history(t, e, history["a_u"], float(effort[-1]), problem.band + REPLAY_BAND_TOLERANCE)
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


def solve_ocp(
    problem: OcpProblem,
    runs: Sequence[LawRun] | None = None,
    laws: Sequence[str] | None = None,
    law_params: Mapping[str, Mapping[str, float]] | None = None,
    extra_starts: Sequence[tuple[str, np.ndarray]] = (),
    perturbations: int = 1,
    perturbation_scale: float = 0.25,
    refine: bool = True,
    seed: int = 0,
    transcription: Transcription | None = None,
    max_iter: int = DEFAULT_MAX_ITER,
    progress: Callable[[str], None] | None = None,
) -> OcpResult:
    """Solve the minimum-effort problem from every law's trajectory and perturbed copies; keep the best.

    Parameters
    ----------
    problem
        The request.
    runs
        Law runs to warm-start from (default: :func:`law_runs` of ``laws``, every registered law when ``None``).
    law_params
        Per-law parameters for the default runs.
    extra_starts
        ``(label, w)`` decision vectors of this transcription's layout (e.g. a neighbour on a Pareto front).
    perturbations
        Perturbed copies of each law start (rollouts of its course rate plus seeded smooth noise),
        solved after the unperturbed starts; skipped when none of those converged.
    perturbation_scale
        Noise amplitude as a fraction of the start's RMS course rate.
    refine
        Solve again at ``2N`` from this solution and report the relative change.
    transcription
        A prebuilt :class:`Transcription` of the same path, model, horizon and grid (reused across calls).
    progress
        Called with each start's label before it is solved.

    Raises
    ------
    InfeasibleError
        When no start converges to a feasible point; the message carries IPOPT's statuses.
    """
    spec = problem.spec
    if perturbations < 0:
        raise ParameterError(f"perturbations must be >= 0, got {perturbations}")
    if runs is None:
        runs = law_runs(spec, problem.start, problem.model, problem.horizon, laws, law_params)
    tr = transcription
    if tr is None:
        tr = Transcription(spec, problem.model, problem.horizon, problem.intervals, problem.forward, max_iter)
    elif (tr.spec, tr.model, tr.intervals, tr.horizon, tr.forward) != (
        spec,
        problem.model,
        problem.intervals,
        problem.horizon,
        problem.forward,
    ):
        raise ParameterError("the transcription given was built for another path, model, grid or horizon")
    bounds = tr.bounds(problem.start, problem.settle_by, problem.band, problem.model.a_max)
    e_start, chi_t_start = tr.path_values(np.asarray(problem.start, dtype=float).reshape(3, 1))
    if not (np.all(np.isfinite(e_start)) and np.all(np.isfinite(chi_t_start))):
        raise ParameterError(
            f"the path's error is undefined at the start ({problem.start[0]:g}, {problem.start[1]:g}) "
            "(a critical point of phi, where grad phi = 0): the optimal-control bound needs a start where it is defined"
        )

    starts: list[tuple[str, np.ndarray]] = []
    for run in runs:
        if run.sim is not None:
            starts.append((run.law, guess_from_history(tr, run.sim.history)))
    starts.extend((label, np.asarray(w, dtype=float)) for label, w in extra_starts)
    if not starts:  # no law flew: start from straight flight
        straight, _ = tr.rollout(problem.start, np.zeros(tr.intervals))
        starts.append(("straight flight", tr.pack(straight, np.zeros(tr.intervals))))
    outcomes: list[SolveOutcome] = []
    for label, w0 in starts:
        if progress is not None:
            progress(label)
        outcomes.append(tr.solve(w0, bounds, label))
    # Perturbed copies of the law starts, to escape poor local optima of a problem the law starts
    # solved. Skipped when none of them converged (an infeasible request): each failing start costs
    # seconds of restoration or the iteration limit, and the perturbed copies start from the same place.
    converged = any(o.success for o in outcomes)
    rng = np.random.default_rng(seed)
    law_starts = [(label, w) for label, w in starts if any(label == r.law for r in runs)]
    for label, w in law_starts if converged else []:
        for i in range(perturbations):
            name = f"{label}+perturbed#{i + 1}"
            if progress is not None:
                progress(name)
            outcomes.append(tr.solve(perturbed_guess(tr, problem.start, w, rng, perturbation_scale), bounds, name))
    solve_time = sum(o.solve_time_s for o in outcomes)
    good = [o for o in outcomes if o.success]
    if not good:
        note = f"; {perturbations * len(law_starts)} perturbed start(s) not tried" if perturbations and law_starts else ""
        raise InfeasibleError(_infeasible_message(problem, outcomes, note))
    best = min(good, key=lambda o: o.objective)  # type: ignore[arg-type, return-value]
    assert best.w is not None and best.objective is not None
    states, controls = tr.unpack(best.w)
    trajectory, excursion = replay(tr, problem, controls)
    curve = curve_checks(tr, problem, best.w, trajectory)

    refinement = None
    if refine:
        refinement = refine_solution(problem, tr, controls, best.objective, max_iter)

    gaps = []
    skipped = {}
    for run in runs:
        if run.sim is None:
            skipped[run.law] = run.error or "failed"
            continue
        m = run.sim.metrics
        gaps.append(
            LawGap(
                run.law,
                m.settled,
                m.settling_time_s,
                m.control_effort,
                m.control_effort / best.objective,
                bool(m.settled and m.settling_time_s is not None and m.settling_time_s <= problem.settle_by),
            )
        )
    return OcpResult(
        problem=problem,
        effort_lower_bound=best.objective,
        solver_status=best.status,
        iterations=best.iterations,
        build_time_s=tr.build_time_s,
        solve_time_s=solve_time,
        best_start=best.label,
        starts=outcomes,
        trajectory=trajectory,
        laws=gaps,
        skipped_laws=skipped,
        refinement=refinement,
        max_band_excursion_m=excursion,
        states=states,
        controls=controls,
        curve=curve,
    )


def curve_checks(tr: Transcription, problem: OcpProblem, w: np.ndarray, trajectory: SimResult) -> dict[str, Any] | None:
    """What the optimum does near a curve's singular sets (``None`` for an explicit path).

    Implicit curves: the NLP uses the smooth error ``s phi/|grad phi|``, which is not a distance near a
    critical point of phi; the replayed optimum is checked against the guard regions of the generated law
    (:func:`acvf_design.geometry.implicit.guard_summary`) and a warning is given where it enters one. Parametric
    curves: at every node from ``t_s`` on, the NLP's error (at its own ``w*_k``) is compared with the error
    at the true closest point (a dense global search); a difference means the window held the parameter
    on another branch, and is a warning. The smallest ``F'/|r'|² = 1 - kappa e`` there is reported too.
    """
    spec = problem.spec
    warnings_: list[str] = []
    if spec.kind == "implicit":
        from acvf_design.geometry.implicit import guard_summary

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
    if spec.kind == "parametric":
        from acvf_design.geometry.parametric import EVOLUTE_DELTA

        states, _ = tr.unpack(w)
        curve_w = tr.unpack_curve(w)
        assert curve_w is not None
        active = tr.times >= problem.settle_by - 1e-9 * max(1.0, tr.horizon)
        e_nlp = np.asarray(tr.path_terms.map(tr.intervals + 1)(states, curve_w.reshape(1, -1))[0], dtype=float).ravel()
        e_true, _ = tr.path_values(states)
        gap = float(np.max(np.abs(e_nlp[active] - e_true[active]))) if np.any(active) else 0.0
        if gap > 1e-6:
            warnings_.append(
                f"at some node after t_s the NLP's closest-point parameter is not the true closest point (|e| differs by {gap:.3g} m): "
                "the parameter window held it on another branch"
            )
        fp = np.asarray(tr.curve_rows.map(tr.intervals + 1)(states, curve_w.reshape(1, -1)), dtype=float)[1]
        return {
            "kind": "parametric",
            "error": "signed distance to the closest point, w*_k a decision variable per node with (r(w*) - p).r' = 0",
            "window_fraction": CURVE_WINDOW,
            "max_error_gap_after_settle_by_m": gap,
            "min_fp_ratio_after_settle_by": float(np.min(fp[active])) if np.any(active) else None,
            "evolute_delta": EVOLUTE_DELTA,
            "warnings": warnings_,
        }
    return None


def refine_solution(
    problem: OcpProblem, tr: Transcription, controls: np.ndarray, bound: float, max_iter: int = DEFAULT_MAX_ITER
) -> dict[str, Any]:
    """Solve at ``2N`` from the ``N`` solution (each control held over two half-intervals, rolled out)."""
    fine = Transcription(problem.spec, problem.model, problem.horizon, 2 * tr.intervals, problem.forward, max_iter)
    fine_controls = np.repeat(controls, 2)
    fine_states, _ = fine.rollout(problem.start, fine_controls)
    outcome = fine.solve(
        fine.pack(fine_states, fine_controls), fine.bounds(problem.start, problem.settle_by, problem.band, problem.model.a_max), "2N"
    )
    rel = abs(outcome.objective - bound) / bound if outcome.success and outcome.objective is not None and bound > 0 else None
    return {
        "intervals": fine.intervals,
        "bound": outcome.objective if outcome.success else None,
        "rel_diff": rel,
        "status": outcome.status,
        "iterations": outcome.iterations,
        "build_time_s": fine.build_time_s,
        "solve_time_s": outcome.solve_time_s,
    }


# ---------------------------------------------------------------------------------------------------
# Benchmark
# ---------------------------------------------------------------------------------------------------


def ocp_benchmark(intervals: int = DEFAULT_INTERVALS, settle_by: float = 4.24, repeats: int = 5) -> dict[str, Any]:
    """Build and solve the Table I problem warm-started from the proposed law; times in s.

    The proposed law's closed-loop run (the warm start) is simulated once, outside the timing. Each
    repeat builds a fresh :class:`Transcription` and solves it once. Returns the median and spread of
    ``build_time_s``, ``solve_time_s`` and their sum over the repeats, the bound and IPOPT's status.
    """
    if repeats < 1:
        raise ParameterError(f"repeats must be >= 1, got {repeats}")
    problem = OcpProblem("10*sin(0.05*x)", settle_by, TABLE1_START, Model.from_degrees(10.0, 5.0, 30.0), 15.0, intervals)
    t0 = time.perf_counter()
    (run,) = law_runs(problem.spec, problem.start, problem.model, problem.horizon, ["proposed"])
    warm_time = time.perf_counter() - t0
    if run.sim is None:
        raise RuntimeError(f"the proposed law failed on Table I: {run.error}")
    builds, solves, totals = [], [], []
    outcome = None
    for _ in range(repeats):
        t1 = time.perf_counter()
        tr = Transcription(problem.spec, problem.model, problem.horizon, intervals)
        built = time.perf_counter() - t1
        w0 = guess_from_history(tr, run.sim.history)
        outcome = tr.solve(w0, tr.bounds(problem.start, settle_by))
        total = time.perf_counter() - t1
        builds.append(built)
        solves.append(outcome.solve_time_s)
        totals.append(total)
    assert outcome is not None

    def stats(values: list[float]) -> dict[str, float]:
        arr = np.asarray(values)
        return {"median": float(np.median(arr)), "min": float(arr.min()), "max": float(arr.max())}

    return {
        "intervals": intervals,
        "settle_by_s": settle_by,
        "repeats": repeats,
        "build_time_s": stats(builds),
        "solve_time_s": stats(solves),
        "build_plus_solve_s": stats(totals),
        "warm_start_simulation_s": warm_time,
        "effort_lower_bound": outcome.objective,
        "solver_status": outcome.status,
        "iterations": outcome.iterations,
    }


__all__ = [
    "BOUND_KIND",
    "LawGap",
    "LawRun",
    "OcpProblem",
    "OcpResult",
    "SolveOutcome",
    "Transcription",
    "check_request",
    "law_runs",
    "ocp_benchmark",
    "replay",
    "solve_ocp",
]
