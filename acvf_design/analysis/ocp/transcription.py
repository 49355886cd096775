"""The multiple-shooting NLP of one path, model and grid: variables, dynamics, constraints, objective, solver.

Direct multiple shooting: ``N`` intervals of ``h = T/N``, the course rate constant on each interval,
one RK4 step per interval (:func:`acvf_design.sim.integrators.rk4_step`) with the effort ``∫ a_u² dt``
integrated as a fourth state of the same step. The step is an SX function mapped over the intervals
(``Function.map``) and the NLP is an MX graph of the mapped calls, solved with the IPOPT that ships
with CasADi (exact Hessian); building it this way is much faster than a fully expanded SX graph.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from acvf_design.analysis.ocp.curves import casadi_path_terms, curve_parameters, curve_row_bounds, parameter_window
from acvf_design.analysis.ocp.problem import DEFAULT_MAX_ITER
from acvf_design.analysis.ocp.solve import SolveOutcome, solve_start
from acvf_design.sim.integrators import rk4_step
from acvf_design.sim.metrics import SETTLING_BAND
from acvf_design.sim.model import GRAVITY, Model, crab_cosine, ground_speed, kinematics

if TYPE_CHECKING:
    from acvf_design.paths import PathSpec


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
        t0 = time.perf_counter()
        self.spec, self.model, self.horizon, self.intervals, self.forward = spec, model, float(horizon), int(intervals), forward
        self.limited = model.a_max is not None
        self.bank_limited = model.bank_limit is not None
        self.h = self.horizon / self.intervals
        self.parametric = spec.has_projection_state
        w, states, controls, curve_w = self._variables()
        self._dynamics()
        self._path_functions()
        g, objective = self._constraints(states, controls, curve_w)
        self.solver = self._solver(w, objective, g, max_iter, ipopt_options)
        self.build_time_s = time.perf_counter() - t0
        self._rollouts: dict[int, Any] = {}

    # --- building ------------------------------------------------------------------------------------

    def _variables(self) -> tuple[Any, Any, Any, Any]:
        """The decision vector ``w`` and its views: states ``(3, N+1)``, controls ``(1, N)``, curve parameters ``(1, N+1)``."""
        ca = _casadi()
        n = self.intervals
        self.n_states = 3 * (n + 1)
        self.n_curve = n + 1 if self.parametric else 0
        self.n_w = self.n_states + n + self.n_curve
        w = ca.MX.sym("w", self.n_w)
        states = ca.reshape(w[: self.n_states], 3, n + 1)
        controls = ca.reshape(w[self.n_states : self.n_states + n], 1, n)
        curve_w = ca.reshape(w[self.n_states + n :], 1, n + 1) if self.parametric else None
        return w, states, controls, curve_w

    def _dynamics(self) -> None:
        """``step(s, u, dt) -> (s_next, q)``: one RK4 step of the simulator's model (``xp = casadi``) and its effort."""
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

    def _path_functions(self) -> None:
        """``path_terms(s[, w*]) -> (e, chi_t)``, the bounded node terms and, on a parametric curve, ``curve_rows``."""
        from acvf_design.geometry import geometry

        ca = _casadi()
        s = ca.SX.sym("s", 3)
        wk = ca.SX.sym("wk")
        self.geometry = geometry(self.spec)
        e_expr, chi_t_expr, curve_rows = casadi_path_terms(self.spec, self.geometry, s, wk, self.parametric)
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
        node_args = [states, curve_w] if self.parametric else [states]
        next_states, quadratures = self.step.map(n)(states[:, :n], controls, self.h)
        rows = [ca.vec(next_states - states[:, 1:]), ca.vec(self._node_terms.map(n + 1)(*node_args))]
        if self.limited:
            speeds = self.ground_speed.map(n + 1)(states)
            rows.append(ca.vec(ca.vertcat(speeds[:, :n] * controls, speeds[:, 1:] * controls)))
        if self.bank_limited:
            tangents = self.bank_tangent.map(n + 1)(states)
            rows.append(ca.vec(ca.vertcat(tangents[:, :n] * controls, tangents[:, 1:] * controls)))
        if self.parametric:
            rows.append(ca.vec(self.curve_rows.map(n + 1)(*node_args)))
        g = ca.vertcat(*rows)
        self.n_defects = 3 * n
        self.n_path = self.n_node_terms * (n + 1)
        self.n_accel = 2 * n if self.limited else 0
        self.n_bank = 2 * n if self.bank_limited else 0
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
        """Mask of the nodes at or after ``settle_by`` (where the band holds), with a relative slack of 1e-9."""
        return self.times >= settle_by - 1e-9 * max(1.0, self.horizon)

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
        """
        lbx = np.full(self.n_w, -np.inf)
        ubx = np.full(self.n_w, np.inf)
        lbx[:3] = ubx[:3] = np.asarray(start, dtype=float)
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
        if self.bank_limited:
            tangent = math.tan(float(self.model.bank_limit if bank_limit is None else bank_limit))
            lbg[bank], ubg[bank] = -tangent, tangent
        if self.parametric:
            lbg[bank.stop :], ubg[bank.stop :] = curve_row_bounds(active)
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
        :data:`~acvf_design.analysis.ocp.curves.CURVE_WINDOW` of the domain around ``w0``'s value (the
        start's closest parameter); before ``t_s`` the parameters do not enter any bounded row and are
        fixed at ``w0``'s values (:func:`~acvf_design.analysis.ocp.curves.parameter_window`).
        Explicit and implicit paths: ``bounds`` unchanged.
        """
        if not self.parametric:
            return dict(bounds)
        out = {key: np.array(value, dtype=float, copy=True) for key, value in bounds.items()}
        first = self.n_states + self.intervals
        band_rows = out["lbg"][self.n_defects : self.n_defects + self.n_path : self.n_node_terms]
        lower, upper = parameter_window(self.spec, np.asarray(w0, dtype=float)[first:], np.isfinite(band_rows))
        out["lbx"][first:] = lower
        out["ubx"][first:] = upper
        return out

    # --- evaluating ------------------------------------------------------------------------------------

    def curve_parameters(self, states: np.ndarray) -> np.ndarray:
        """The closest parameter ``w*`` at each state (columns of ``states``), continuous on a closed curve."""
        return curve_parameters(self.spec, states)

    def path_values(self, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``e`` and ``chi_t`` at each state (columns of ``states``; the closest point found for a parametric curve)."""
        states = np.asarray(states, dtype=float)
        n = states.shape[1]
        args = [states, self.curve_parameters(states).reshape(1, -1)] if self.parametric else [states]
        e, chi_t = (np.asarray(v, dtype=float).ravel() for v in self.path_terms.map(n)(*args))
        return e, chi_t

    def solve(self, w0: np.ndarray, bounds: Mapping[str, np.ndarray], label: str = "") -> SolveOutcome:
        """Run IPOPT from ``w0`` (:func:`~acvf_design.analysis.ocp.solve.solve_start`), the curve window taken from ``w0``."""
        return solve_start(self.solver, w0, self.curve_bounds(w0, bounds), label)

    def rollout(self, start: Sequence[float], controls: np.ndarray, substeps: int = 1) -> tuple[np.ndarray, np.ndarray]:
        """Integrate the shooting model from ``start`` under ``controls`` (held on each interval).

        Returns the states at the ``N * substeps + 1`` sample times and the effort accumulated to each.
        With ``substeps > 1`` every interval is split into that many RK4 steps (a finer replay).
        """
        initial = np.r_[np.asarray(start, dtype=float), 0.0]
        fine_u = np.repeat(np.asarray(controls, dtype=float).ravel(), substeps)
        out = np.asarray(self._rollout_function(substeps)(initial, fine_u.reshape(1, -1)), dtype=float)
        out = np.hstack([initial.reshape(4, 1), out])
        return out[:3], out[3]

    def _rollout_function(self, substeps: int) -> Any:
        """The step accumulated over ``N * substeps`` steps of ``h / substeps`` (built once per ``substeps``)."""
        if substeps not in self._rollouts:
            ca = _casadi()
            s = ca.SX.sym("s", 4)
            u = ca.SX.sym("u")
            s_next, q = self.step(s[:3], u, self.h / substeps)
            accumulate = ca.Function("accumulate", [s, u], [ca.vertcat(s_next, s[3] + q)])
            self._rollouts[substeps] = accumulate.mapaccum("rollout", self.intervals * substeps)
        return self._rollouts[substeps]
