"""The minimum-effort optimal-control problem: the best effort any course-rate history can achieve.

Minimise the control effort ``J = ∫₀ᵀ a_u² dt`` (``a_u = v_g χ̇``) over the course-rate history
``u(t) = χ̇(t)`` subject to

- the vehicle model the simulator flies (:mod:`acvf_design.sim.model`: ``ground_speed`` and
  ``kinematics`` evaluated with ``xp = casadi``), states ``(x, y, χ)``, from the given start;
- ``|e(t)| <= band`` (0.2 m, the settling band) at every node ``t_k >= t_s``, the settle-by time,
  with ``e(x, y)`` the path's symbolic error map (:func:`acvf_design.geometry.level_set.geometry`) converted
  by :func:`acvf_design.codegen.casadi.to_casadi`, not re-typed;
- forward flight along the path after ``t_s``: ``cos(χ - χ_t) >= 0`` (the path is flown in its
  direction, toward +x for ``y = f(x)``, the curve's direction s or d for a curve; without it the optimum
  on the Table I scenario turns round and flies the path backwards into the wind, where the ground speed is lower);
- optionally ``|a_u| <= a_max`` at both ends of every interval.

**Curves.** An implicit curve's error is the smooth, unguarded ``e = s phi/|grad phi|`` of its geometry,
converted like any other (the forward constraint uses its ``chi_t = atan2(s phi_x, -s phi_y)``); a start
where it is undefined (a critical point of phi) is refused, and where the optimum passes through the law's
guard region around a critical point — where that error is not a distance — the result carries a warning
(:func:`~.transcription.curve_checks`). A parametric curve's error is the signed distance to the closest point, which is
not a function of (x, y) in closed form: the closest-point parameter ``w*_k`` of every node is a decision
variable, tied to the node's position from ``t_s`` on by the orthogonality condition
``(r(w*_k) - p_k)·r'(w*_k)/|r'| = 0`` and the local-minimum condition ``F'/|r'|² = 1 - kappa e >= delta``
(0.05: off the evolute), and held within :data:`~.transcription.CURVE_WINDOW` of the domain around the warm start's closest
parameter, so that the stationary point is the closest one on the same branch (not the far side of a loop,
nor the other branch at a figure-eight's crossing). Then ``e = d((x - X)Y' - (y - Y)X')/|r'|`` and
``chi_t = atan2(d Y', d X')`` at ``w*_k``. Before ``t_s`` the parameters enter no bounded row and are fixed
at the warm start's. The replay and the check compare each node's error with the one at the true closest
point (a dense global search).

Transcription (:class:`Transcription`): direct multiple shooting, ``N`` intervals of ``h = T/N``, the
control constant on each interval, one RK4 step per interval with the effort integrated as a quadrature
in the same step; IPOPT with the exact Hessian (:func:`ocp_benchmark` times it).

The problem is non-convex, so it is solved from several warm starts — every registered law's
closed-loop trajectory, the same law flown after a held course (straight flight for a quarter of the
settle-by time, :mod:`.warm_starts`), plus rollouts of perturbed copies of their course-rate histories — and the best
converged result is kept (:func:`solve_ocp`). The starts are solved in planned order, on one process or
several (:mod:`.pool`, ``jobs``), until a stated rule is met (:class:`StoppingRule`: by default, once the
best has been reached by the starts of 3 different laws); the result names the rule and how many of the
planned starts it used, and is the same for any number of processes. That is the *best bound found*, a
local optimum of the discretised problem, not a certified minimum. The discretisation is checked by solving again at ``2N``
from the ``N`` solution (:func:`refine_solution`).

Modules, in the order of the flow: :mod:`.problem` (the request, :class:`OcpProblem`), :mod:`.transcription`
(the NLP, what a curve adds to it, one solve, the replay and the curve checks), :mod:`.pool` (worker
processes that build the NLP once each), :mod:`.warm_starts` (the law runs and the starts made from them),
:mod:`.multistart` (:func:`solve_ocp`: the plan, the stopping rule, the 2N check and :class:`OcpResult`) and
:mod:`.benchmark` (``acvf bench``'s timings).
"""

from __future__ import annotations

from acvf_design.analysis.ocp.benchmark import multistart_benchmark, ocp_benchmark
from acvf_design.analysis.ocp.multistart import BOUND_KIND, DEFAULT_STOPPING, LawGap, OcpResult, StoppingRule, refine_solution, solve_ocp
from acvf_design.analysis.ocp.pool import close_pool
from acvf_design.analysis.ocp.problem import OcpProblem
from acvf_design.analysis.ocp.transcription import Transcription
from acvf_design.analysis.ocp.warm_starts import LawRun, law_runs

__all__ = [
    "BOUND_KIND",
    "DEFAULT_STOPPING",
    "LawGap",
    "LawRun",
    "OcpProblem",
    "OcpResult",
    "StoppingRule",
    "Transcription",
    "close_pool",
    "law_runs",
    "multistart_benchmark",
    "ocp_benchmark",
    "refine_solution",
    "solve_ocp",
]
