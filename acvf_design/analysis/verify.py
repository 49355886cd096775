"""Stability verification: Lyapunov-derivative sampling, counterexample refinement, interval certificates.

The closed loop is never re-typed: every quantity comes from the analysis
:class:`~acvf_design.program.Program` of :func:`acvf_design.laws.derive.derive` (outputs ``e``,
``chi_tilde``, ``e_dot``, ``chi_tilde_dot``, ``e_dot_manifold``, ``v1dot_manifold``, ``v2dot``,
``vdot``), loaded as generated NumPy code for sampling, as CasADi for refinement with IPOPT, and
walked as a SymPy tree by :mod:`acvf_design.analysis.interval` for proofs.

Three checks on a box over (position along the path x, error e, course chi), with
``y = f(x) - e`` for explicit paths and the ground speed from the wind triangle:

1. **Proposition 1** — V̇₁ = e ė on the sliding manifold χ = χ_d, with v_g along χ_d. Sampled, and
   *certified* with interval branch-and-bound on ``|e| >= e_min`` (V̇₁ = 0 at e = 0).
2. **Reaching condition (18)** — V̇₂ = χ̃ dχ̃/dt against −η|χ̃| (sign law) or −η χ̃ sat(χ̃/ε) (sat law).
   The generated closed loop is checked to reduce *symbolically* to dχ̃/dt = −η·switch(χ̃/ε).
3. **Theorem 1** — the composite V = e²/2 + μχ̃²/2 and its V̇ = e ė + μ V̇₂ over the whole box. The
   worst samples are refined with IPOPT to a counterexample, which is then checked in interval
   arithmetic; the largest level c with {V <= c} inside the box and free of sampled (and refined)
   violations is the region estimate.

Statuses are honest: ``"counterexample found"``, ``"no violation in N samples"`` (empirical), or
``"certified"`` only where interval arithmetic proved the sign on every sub-box.

Implicit and parametric curves have no (x, e) chart: :func:`verify` hands them to
:mod:`acvf_design.analysis.verify_curves` (V₁ = φ²/2 or e²/2 over (x, y), the composite over (x, y, χ)).
"""

from __future__ import annotations

import math
import platform
import sys
import time
import warnings
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from importlib import metadata
from typing import Any

import numpy as np
import sympy as sp

from acvf_design import symbols as S
from acvf_design.analysis.boxes import check_sides, parse_box_text
from acvf_design.analysis.interval import IntervalDomainError, IntervalUnsupported, interval, interval_eval, lower, prove_negative, upper
from acvf_design.codegen.numpy_backend import load_program
from acvf_design.errors import ParameterError, PathDomainError
from acvf_design.laws import Law, SlidingModeLaw
from acvf_design.laws.base import sat
from acvf_design.laws.derive import Derivation, derive
from acvf_design.paths.language import PathSpec
from acvf_design.sim.model import Model, ground_speed
from acvf_design.version import __version__

#: V̇ counts as a violation where it exceeds this fraction of the size of its terms (|e|(v_g + |ė|) +
#: μ|χ̃|(η + |dχ̃/dt|)): far above rounding, and scale-free so violations near the origin still count.
TOLERANCE = 1e-10
#: The IPOPT search for the smallest violated level asks for V̇ >= RATE * V (1/s).
LEVEL_RATE = 1e-3
#: Default number of samples.
DEFAULT_SAMPLES = 2**16
#: Samples evaluated at once (memory stays flat in the total).
DEFAULT_CHUNK = 2**16
#: At most this many of the kept worst samples are refined (IPOPT, ray shrink); the rest are only reported.
MAX_REFINED = 16
#: Default smallest |e| (m) of the certified manifold region (V̇₁ = 0 at e = 0).
DEFAULT_E_MIN = 0.01

STATUS_COUNTEREXAMPLE = "counterexample found"
STATUS_CERTIFIED = "certified"


def status_empirical(n: int) -> str:
    """The status of a check with no violation among ``n`` samples (empirical, not a proof)."""
    return f"no violation in {n} samples"


@dataclass(frozen=True)
class Box:
    """The sampled region: ranges of x (m), the tracking error e (m) and the course chi (rad).

    Every side must have positive width; chi spans at most one turn.
    """

    x: tuple[float, float] = (-150.0, 150.0)
    e: tuple[float, float] = (-40.0, 40.0)
    chi: tuple[float, float] = (-math.pi, math.pi)

    def __post_init__(self) -> None:
        check_sides(self, ("x", "e", "chi"))

    @classmethod
    def from_text(cls, text: str) -> Box:
        """``"XMIN,XMAX,EMIN,EMAX"`` or ``"XMIN,XMAX,EMIN,EMAX,CHIMIN_DEG,CHIMAX_DEG"`` (degrees)."""
        return cls(*parse_box_text(text, "--box needs XMIN,XMAX,EMIN,EMAX[,CHIMIN_DEG,CHIMAX_DEG] (finite numbers)"))

    @property
    def full_circle(self) -> bool:
        """True when chi covers every course."""
        return self.chi[1] - self.chi[0] >= 2 * math.pi - 1e-12

    def bounds(self) -> list[tuple[float, float]]:
        """``[(x_lo, x_hi), (e_lo, e_hi), (chi_lo, chi_hi)]``."""
        return [self.x, self.e, self.chi]

    def to_dict(self) -> dict[str, list[float]]:
        """JSON-ready form (chi in radians and in degrees)."""
        return {"x": list(self.x), "e": list(self.e), "chi": list(self.chi), "chi_deg": [math.degrees(c) for c in self.chi]}


def versions() -> dict[str, str]:
    """Versions of the toolkit and of the libraries a verification result depends on."""
    out = {"acvf_design": __version__, "python": platform.python_version()}
    for name in ("numpy", "scipy", "sympy", "casadi", "mpmath"):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


class _TopK:
    """The ``k`` largest values seen so far, with their points."""

    def __init__(self, k: int, dims: int) -> None:
        self.k = k
        self.values = np.empty(0)
        self.points = np.empty((0, dims))

    def update(self, values: np.ndarray, points: np.ndarray) -> None:
        if self.k <= 0 or values.size == 0:
            return
        take = min(self.k, values.size)
        idx = np.argpartition(values, values.size - take)[values.size - take :]
        allv = np.concatenate([self.values, values[idx]])
        allp = np.vstack([self.points, points[idx]])
        keep = np.argsort(allv)[::-1][: self.k]
        self.values, self.points = allv[keep], allp[keep]


class _Evaluator:
    """Evaluates the analysis program on arrays of (x, e, chi) with the model's ground speed."""

    def __init__(
        self, derivation: Derivation, params: Mapping[str, float], model: Model, backend: str = "numpy", samples: int | None = None
    ) -> None:
        from acvf_design.codegen.program_kernel import program_function

        self.derivation = derivation
        self.spec = derivation.spec
        self.params = dict(params)
        self.model = model
        self.wind_x, self.wind_y = model.wind
        analysis = derivation.analysis
        # compiled array kernels of the same programs where backend allows (acvf_design.codegen.program_kernel), else NumPy
        self.analysis = program_function(analysis, backend, samples)
        manifold = analysis.subset(("e", "e_dot_manifold", "v1dot_manifold"), name="acvf_manifold")
        self.manifold = program_function(manifold, backend, samples)

    def ground_speed(self, chi: np.ndarray) -> np.ndarray:
        return ground_speed(chi, self.model.airspeed, self.wind_x, self.wind_y)

    def __call__(self, x: np.ndarray, e: np.ndarray, chi: np.ndarray) -> dict[str, np.ndarray]:
        f = self.spec.evaluate(x)["f"]
        y = f - e
        v_g = self.ground_speed(chi)
        out = {key: np.asarray(val, dtype=float) for key, val in self.analysis(x, y, chi, v_g, **self.params).items()}
        chi_d = chi - out["chi_tilde"]
        on_s = self.manifold(x, y, chi_d, self.ground_speed(chi_d), **self.params)
        out["v1dot_manifold"] = np.broadcast_to(np.asarray(on_s["v1dot_manifold"], dtype=float), x.shape)
        out.update(x=x, y=y, chi=chi, chi_d=chi_d, v_g=v_g)
        bad = ~(np.isfinite(out["vdot"]) & np.isfinite(out["v1dot_manifold"]) & np.isfinite(out["v2dot"]))
        if np.any(bad):
            i = int(np.argmax(bad))
            raise PathDomainError(
                f"the closed loop of {self.derivation.law.name!r} on '{self.spec.text}' is not finite at "
                f"x = {x[i]:g}, e = {e[i]:g}, chi = {math.degrees(chi[i]):g} deg"
            )
        return out

    def point(self, x: float, e: float, chi: float) -> dict[str, float]:
        out = self(np.array([x], dtype=float), np.array([e], dtype=float), np.array([chi], dtype=float))
        return {key: float(np.ravel(val)[0]) for key, val in out.items()}


def violation_mask(out: Mapping[str, np.ndarray], mu: float, gain: float) -> np.ndarray:
    """Where V̇ > 0 beyond rounding: ``vdot > TOLERANCE * (|e|(v_g + |ė|) + μ|χ̃|(η + |dχ̃/dt|))``."""
    scale = np.abs(out["e"]) * (out["v_g"] + np.abs(out["e_dot"])) + mu * np.abs(out["chi_tilde"]) * (gain + np.abs(out["chi_tilde_dot"]))
    return np.asarray(out["vdot"]) > TOLERANCE * scale


def _violates(point: Mapping[str, float], mu: float, gain: float) -> bool:
    return bool(violation_mask({k: np.asarray([v]) for k, v in point.items()}, mu, gain)[0])


def _chunks(design: str, n: int, chunk: int, box: Box, seed: int) -> Iterator[np.ndarray]:
    """Points of the sampling design, ``chunk`` at a time, each an ``(m, 3)`` array in the box."""
    bounds = box.bounds()
    lo = np.array([b[0] for b in bounds])
    hi = np.array([b[1] for b in bounds])
    if design == "sobol":
        from scipy.stats import qmc

        sampler = qmc.Sobol(d=3, scramble=True, seed=seed)
        done = 0
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            while done < n:
                m = min(chunk, n - done)
                yield lo + sampler.random(m) * (hi - lo)
                done += m
    else:
        per_axis = _grid_size(n)
        axes = [np.linspace(a, b, per_axis) for a, b in bounds]
        total = per_axis**3
        for start in range(0, total, chunk):
            idx = np.arange(start, min(total, start + chunk))
            i, j, k = np.unravel_index(idx, (per_axis,) * 3)
            yield np.column_stack([axes[0][i], axes[1][j], axes[2][k]])


def _grid_size(n: int) -> int:
    return max(2, int(round(n ** (1.0 / 3.0))))


def _point_dict(ev: Mapping[str, float]) -> dict[str, float]:
    return {
        "x": ev["x"],
        "y": ev["y"],
        "chi": ev["chi"],
        "chi_deg": math.degrees(ev["chi"]),
        "e": ev["e"],
        "chi_tilde": ev["chi_tilde"],
        "chi_tilde_deg": math.degrees(ev["chi_tilde"]),
    }


@dataclass
class VerificationResult:
    """Everything a verification found, serialisable to JSON (:meth:`to_dict`).

    Attributes
    ----------
    problem
        Path, law, parameters (with μ), airspeed, wind and the box.
    sampling
        Design (Sobol or grid), seed, number of samples and chunk size.
    composite
        Theorem 1: max V̇, its point, violation count, worst samples, the refined counterexample
        (with an interval enclosure of V̇ there), the region estimate and the status.
    manifold
        Proposition 1: max V̇₁ on χ = χ_d, the interval certificate on ``|e| >= e_min``, the status.
    reaching
        Condition (18): the symbolic identity for dχ̃/dt, sampled residuals, the status.
    cascade
        What does hold when the composite claim fails: reaching time, decay rate, bounds.
    montecarlo
        Convergence of many closed-loop runs (:class:`~acvf_design.analysis.montecarlo.MonteCarloResult`), or None.
    status
        The status of the composite check (Theorem 1's claim).
    """

    problem: dict[str, Any]
    sampling: dict[str, Any]
    composite: dict[str, Any]
    manifold: dict[str, Any]
    reaching: dict[str, Any]
    cascade: dict[str, Any]
    montecarlo: dict[str, Any] | None
    status: str
    verdict: str
    timing: dict[str, float]
    versions: dict[str, str] = field(default_factory=versions)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (no NaN: missing values are None)."""
        return _clean(
            {
                "status": self.status,
                "verdict": self.verdict,
                "problem": self.problem,
                "sampling": self.sampling,
                "composite": self.composite,
                "manifold": self.manifold,
                "reaching": self.reaching,
                "cascade": self.cascade,
                "montecarlo": self.montecarlo,
                "timing_s": self.timing,
                "versions": self.versions,
            }
        )

    def summary(self) -> str:
        """A few lines for people."""
        c, m, r = self.composite, self.manifold, self.reaching
        p = self.problem
        lines = [
            f"verify {p['law']} on y = {p['path']}: k = {p['params'].get('k')}, eta = {p['params'].get('eta')}, "
            f"eps = {p['params'].get('eps')}, mu = {p['params']['mu']}, v_a = {p['airspeed']:g} m/s, "
            f"wind {p['wind_speed']:g} m/s toward {p['wind_direction_deg']:g} deg",
            f"  box: x {p['box']['x']}, e {p['box']['e']}, chi {[round(v, 3) for v in p['box']['chi_deg']]} deg; "
            f"{self.sampling['samples']} {self.sampling['design']} samples (seed {self.sampling['seed']})",
            f"  Theorem 1 (composite V = e^2/2 + mu chi~^2/2): {c['status']}; max Vdot = {c['max_vdot']:.6g}, "
            f"{c['violations']} of {c['samples']} samples with Vdot > 0",
        ]
        ce = c.get("counterexample")
        if ce:
            lines.append(
                f"    counterexample: x = {ce['x']:.4f}, y = {ce['y']:.4f}, chi = {ce['chi_deg']:.3f} deg "
                f"(e = {ce['e']:.4f} m, chi~ = {ce['chi_tilde_deg']:.3f} deg): Vdot = {ce['vdot']:.6g} "
                f"= e*edot {ce['e_edot']:.6g} + mu*V2dot {ce['mu_v2dot']:.6g}"
            )
        region = c.get("region", {})
        if region.get("c") is not None:
            lines.append(f"    region estimate: largest level c = {region['c']:.6g} ({region['limited_by']})")
        if c.get("local_mu_threshold") is not None:
            lines.append(f"    linearisation at the origin: V is locally a Lyapunov function only for mu > {c['local_mu_threshold']:.4g}")
        lines.append(f"  Proposition 1 (V1dot on chi = chi_d): {m['status']}; max V1dot = {m['max_vdot']:.6g}")
        cert = m.get("certificate")
        if cert:
            lines.append(f"    interval certificate on |e| >= {cert['e_min']:g} m: {cert['status']} ({cert['boxes']} boxes)")
        lines.append(f"  reaching condition: {r['status']}; {r['identity']}")
        if self.montecarlo:
            mc = self.montecarlo
            lines.append(
                f"  Monte Carlo: {mc['settled']} of {mc['cases']} starts settled within {mc['duration_s']:g} s"
                + (
                    f"; settling time median {mc['settling_time_quantiles_s']['p50']:.3f} s, max {mc['settling_time_quantiles_s']['p100']:.3f} s"
                    if mc["settling_time_quantiles_s"]
                    else ""
                )
            )
        lines += ["", self.verdict]
        return "\n".join(lines)


def _clean(value: Any) -> Any:
    """Replace NaN/inf by None and NumPy scalars by Python ones, recursively."""
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, np.ndarray):
        return _clean(value.tolist())
    if isinstance(value, (np.floating, float)):
        number = float(value)
        return number if math.isfinite(number) else None
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


# --------------------------------------------------------------------------------------------
# Symbolic pieces: the closed-loop expressions in (x, e, chi), for proofs and identities
# --------------------------------------------------------------------------------------------

E_BOX = sp.Symbol("e_box", real=True)


def _explicit(derivation: Derivation) -> None:
    if derivation.spec.kind != "explicit":
        raise ParameterError(f"verification samples explicit paths y = f(x); '{derivation.spec.text}' is {derivation.spec.kind}")


def _on_box(expr: sp.Expr, derivation: Derivation) -> sp.Expr:
    """``expr`` with y = f(x) - e_box (so e becomes a coordinate of the box)."""
    return expr.xreplace({S.y: derivation.spec.expr - E_BOX})


def _switch(law: SlidingModeLaw, z: Any, xp: Any = np) -> Any:
    if law.switching == "sat":
        return sat(z) if xp is sp else np.clip(z, -1.0, 1.0)
    return sp.sign(z) if xp is sp else np.sign(z)


def _reaching_identity(derivation: Derivation) -> bool:
    """True when the generated closed loop reduces symbolically to dχ̃/dt = −η·switch(χ̃/ε)."""
    law = derivation.law
    assert isinstance(law, SlidingModeLaw)
    analysis = derivation.analysis
    chi_tilde = analysis.expression("chi_tilde")
    gain = law.param_symbol(law.gain_name)
    arg = chi_tilde / law.param_symbol("eps") if law.switching == "sat" else chi_tilde
    target = -gain * _switch(law, arg, sp)
    difference = analysis.expression("chi_tilde_dot") - target
    return difference == 0 or sp.expand(difference) == 0


def manifold_expression(derivation: Derivation, model: Model) -> sp.Expr:
    """V̇₁ on χ = χ_d as an expression in x, ``e_box`` and the gains, with v_g the ground speed along χ_d."""
    _explicit(derivation)
    wind_x, wind_y = model.wind
    chi_d = _on_box(derivation.program.expression("chi_d"), derivation)
    v_g = ground_speed(chi_d, sp.Float(model.airspeed), sp.Float(wind_x), sp.Float(wind_y), xp=sp)
    expr = _on_box(derivation.analysis.expression("v1dot_manifold"), derivation)
    return expr.xreplace({S.v_g: v_g, S.chi: chi_d})


def composite_expression(derivation: Derivation, model: Model) -> sp.Expr:
    """The composite V̇ as an expression in x, ``e_box``, chi and the gains (μ included)."""
    _explicit(derivation)
    wind_x, wind_y = model.wind
    v_g = ground_speed(S.chi, sp.Float(model.airspeed), sp.Float(wind_x), sp.Float(wind_y), xp=sp)
    return _on_box(derivation.analysis.expression("vdot"), derivation).xreplace({S.v_g: v_g})


def _param_symbols(derivation: Derivation, params: Mapping[str, float]) -> dict[sp.Symbol, float]:
    return {p.symbol: params[p.name] for p in derivation.analysis.params}


def certify_manifold(
    derivation: Derivation, params: Mapping[str, float], model: Model, box: Box, e_min: float = DEFAULT_E_MIN, max_boxes: int = 20000
) -> dict[str, Any]:
    """Interval branch-and-bound proof that V̇₁ < 0 on χ = χ_d for every x in the box and ``e_min <= |e|`` in the box.

    Returns a JSON-ready dict with ``status`` ("certified", "refuted", "undecided" or
    "not attempted: ..."), the sub-regions and their proof statistics.
    """
    if not (math.isfinite(e_min) and e_min > 0):
        raise ParameterError(f"e_min must be positive, got {e_min:g} m")
    regions = []
    if box.e[1] > e_min:
        regions.append((max(e_min, box.e[0]), box.e[1]))
    if box.e[0] < -e_min:
        regions.append((box.e[0], min(-e_min, box.e[1])))
    out: dict[str, Any] = {"e_min": e_min, "method": "mpmath.iv interval branch-and-bound over (x, e)", "regions": []}
    if not regions:
        out.update(status="not attempted: the box has no |e| >= e_min", boxes=0)
        return out
    try:
        expr = manifold_expression(derivation, model)
    except ParameterError as exc:
        out.update(status=f"not attempted: {exc}", boxes=0)
        return out
    constants = _param_symbols(derivation, params)
    statuses, total = [], 0
    for e_range in regions:
        try:
            proof = prove_negative(expr, [S.x, E_BOX], [box.x, e_range], constants, max_boxes=max_boxes)
        except IntervalUnsupported as exc:
            out.update(status=f"not attempted: {exc}", boxes=total)
            return out
        total += proof.boxes
        statuses.append(proof.status)
        out["regions"].append({"x": list(box.x), "e": list(e_range), **proof.to_dict()})
    if all(s == "certified" for s in statuses):
        status = STATUS_CERTIFIED
    elif "refuted" in statuses:
        status = "refuted"
    else:
        status = "undecided"
    out.update(status=status, boxes=total)
    return out


def interval_at(expr: sp.Expr, constants: Mapping[sp.Symbol, float], x: float, e: float, chi: float) -> tuple[float, float] | None:
    """Rigorous enclosure ``(lo, hi)`` of ``expr`` at one point, or None where it cannot be enclosed."""
    env = {sym: interval(value) for sym, value in constants.items()}
    env.update({S.x: interval(x), E_BOX: interval(e), S.chi: interval(chi)})
    try:
        value = interval_eval(expr, env)
    except (IntervalUnsupported, IntervalDomainError):
        return None
    return lower(value), upper(value)


# --------------------------------------------------------------------------------------------
# Refinement with CasADi + IPOPT
# --------------------------------------------------------------------------------------------


class _Refiner:
    """Local maximisation of V̇ and minimisation of V over violations, on the CasADi form of the analysis program."""

    def __init__(self, derivation: Derivation, params: Mapping[str, float], model: Model, box: Box) -> None:
        import casadi as ca

        from acvf_design.codegen.casadi_backend import casadi_terms, to_casadi

        z = ca.SX.sym("z", 3)
        x, e, chi = z[0], z[1], z[2]
        y = to_casadi(derivation.spec.expr, {S.x: x}) - e
        wind_x, wind_y = model.wind
        v_g = ground_speed(chi, model.airspeed, wind_x, wind_y, xp=ca)
        terms = casadi_terms(derivation.analysis, {"x": x, "y": y, "chi": chi, "v_g": v_g, **params})
        level = 0.5 * e**2 + 0.5 * params["mu"] * terms["chi_tilde"] ** 2
        opts = {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes", "ipopt.max_iter": 300, "ipopt.tol": 1e-10}
        self.lbx = [b[0] for b in box.bounds()]
        self.ubx = [b[1] for b in box.bounds()]
        self.max_vdot = ca.nlpsol("acvf_max_vdot", "ipopt", {"x": z, "f": -terms["vdot"]}, opts)
        self.min_level = ca.nlpsol("acvf_min_level", "ipopt", {"x": z, "f": level, "g": terms["vdot"] - LEVEL_RATE * level}, opts)

    def _solve(self, solver: Any, start: np.ndarray, **bounds: Any) -> tuple[np.ndarray, str, int]:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sol = solver(x0=list(map(float, start)), lbx=self.lbx, ubx=self.ubx, **bounds)
        stats = solver.stats()
        point = np.clip(np.array(sol["x"]).ravel(), self.lbx, self.ubx)
        return point, str(stats.get("return_status", "unknown")), int(stats.get("iter_count", -1))

    def maximise(self, start: np.ndarray) -> tuple[np.ndarray, str, int]:
        return self._solve(self.max_vdot, start)

    def minimise_level(self, start: np.ndarray) -> tuple[np.ndarray, str, int]:
        return self._solve(self.min_level, start, lbg=0.0, ubg=math.inf)


# --------------------------------------------------------------------------------------------
# The verification
# --------------------------------------------------------------------------------------------


def _resolve(path: PathSpec | str | Derivation, law: Law | str) -> Derivation:
    derivation = path if isinstance(path, Derivation) else derive(path, law)
    if not isinstance(derivation.law, SlidingModeLaw):
        raise ParameterError(
            f"law {derivation.law.name!r} is not a vector-field sliding-mode law; verification needs its manifold and V (e.g. --law proposed)"
        )
    _explicit(derivation)
    return derivation


def local_mu_threshold(derivation: Derivation, params: Mapping[str, float], model: Model, box: Box, n: int = 4097) -> dict[str, Any]:
    """Where the quadratic part of V̇ at the origin is negative definite (sat law).

    Near e = 0, χ̃ = 0: ė ≈ −a(s e + χ̃) with a = |∇φ| v_g and s = dχ_d/de at e = 0 (k for the
    arccosine field), and μχ̃ dχ̃/dt = −(μη/ε)χ̃², so V̇ ≈ −a s e² − a e χ̃ − (μη/ε) χ̃², negative
    definite iff μ > a ε /(4 s η). The threshold is the largest a/s over ``n`` points of the path in
    the box (sampled, so indicative). The sign law's −μη|χ̃| is first order and dominates near the
    origin for every μ > 0, so its threshold is 0.
    """
    law = derivation.law
    assert isinstance(law, SlidingModeLaw)
    x = np.linspace(box.x[0], box.x[1], n)
    local = load_program(derivation.program.subset(("grad_norm", "chi_t", "ddelta_de"), name="acvf_local"))
    y = derivation.spec.evaluate(x)["f"]
    law_params = {k: v for k, v in params.items() if k in derivation.program.param_names}
    terms = local(x, y, np.zeros_like(x), np.ones_like(x), **law_params)
    grad, chi_t, slope = (np.broadcast_to(np.asarray(terms[key], dtype=float), x.shape) for key in ("grad_norm", "chi_t", "ddelta_de"))
    wind_x, wind_y = model.wind
    a = grad * ground_speed(chi_t, model.airspeed, wind_x, wind_y)
    ratio = a / slope
    i = int(np.argmax(ratio))
    out: dict[str, Any] = {
        "max_grad_norm": float(np.max(grad)),
        "a_at_max": float(a[i]),
        "slope_at_e0": float(slope[i]),
        "at_x": float(x[i]),
        "path_points": n,
    }
    if law.switching == "sat":
        out["threshold"] = float(ratio[i] * params["eps"] / (4 * params[law.gain_name]))
    else:
        out["threshold"] = 0.0
    return out


def verify(
    path: PathSpec | str | Derivation,
    law: Law | str = "proposed",
    params: Mapping[str, float] | None = None,
    model: Model | None = None,
    box: Box | Any | None = None,
    *,
    samples: int = DEFAULT_SAMPLES,
    design: str = "sobol",
    seed: int = 0,
    chunk: int = DEFAULT_CHUNK,
    worst: int = 5,
    refine: bool = True,
    certify: bool = True,
    e_min: float = DEFAULT_E_MIN,
    max_boxes: int = 20000,
    montecarlo_cases: int = 0,
    montecarlo_duration: float = 30.0,
    montecarlo_dt: float = 1e-3,
    progress: bool = False,
    backend: str = "auto",
) -> VerificationResult:
    """Verify Proposition 1, the reaching condition (18) and Theorem 1 of a sliding-mode law on a path.

    On an implicit or parametric curve this is :func:`acvf_design.analysis.verify_curves.verify_curve` (V₁ = φ²/2
    or e²/2 sampled over an (x, y, χ) :class:`~acvf_design.analysis.verify_curves.CurveBox`, the guard regions
    excluded and named), which returns a :class:`~acvf_design.analysis.verify_curves.CurveVerificationResult`;
    the refinement, certificate and Monte Carlo options are those of explicit paths.

    Parameters
    ----------
    path
        Path text, a :class:`~acvf_design.paths.language.PathSpec` or a :class:`~acvf_design.laws.derive.Derivation`.
    law
        A sliding-mode law (``"proposed"`` or ``"proposed-sign"``).
    params
        Law parameters and ``mu`` (μ of eq. (21)); defaults are the paper's (k 0.12, η 1, ε 1, μ 1).
    model
        Airspeed and wind (default 10 m/s, 5 m/s toward 30°).
    box
        The sampled region over (x, e, chi) (default x ∈ [−150, 150] m, e ∈ [−40, 40] m, every course).
    samples
        Number of samples (Sobol) or approximate number (grid: the nearest cube).
    design
        ``"sobol"`` (scrambled, seeded) or ``"grid"``.
    worst
        Number of worst samples kept (the largest V̇, and the violations of smallest V); the first
        :data:`MAX_REFINED` of each are refined.
    refine
        Refine the worst samples with IPOPT.
    certify
        Attempt the interval certificate of Proposition 1 on ``|e| >= e_min``.
    montecarlo_cases
        Number of closed-loop runs from random starts in the box (0: none).
    backend
        Sampling on the compiled array kernels (``"compiled"``), on the generated NumPy code
        (``"numpy"``), or ``"auto"``: compiled for large runs where a C compiler exists.

    Raises
    ------
    ParameterError
        For μ <= 0 or another bad gain, a zero-width box, no samples, or a law without a manifold.
    PathDomainError
        Where the path or the closed loop is undefined in the box.
    """
    if _is_curve(path):
        # implicit and parametric curves: V1 = phi^2/2 or e^2/2 over an (x, y, chi) box (acvf_design.analysis.verify_curves)
        from acvf_design.analysis.verify_curves import CurveBox, verify_curve

        if box is not None and not isinstance(box, CurveBox):
            raise ParameterError("on an implicit or parametric curve the box is over (x, y, chi): pass a verify_curves.CurveBox")
        return verify_curve(path, law, params, model, box, samples=samples, seed=seed, progress=progress)  # type: ignore[return-value]
    started = time.perf_counter()
    derivation = _resolve(path, law)
    sm_law = derivation.law
    assert isinstance(sm_law, SlidingModeLaw)
    model = model or Model()
    box = box or Box()
    resolved = derivation.analysis.resolve(params or {})
    if design not in ("sobol", "grid"):
        raise ParameterError(f"design must be 'sobol' or 'grid', got {design!r}")
    if int(samples) != samples or samples < 1:
        raise ParameterError(f"samples must be a positive whole number, got {samples!r}")
    if int(chunk) != chunk or chunk < 1:
        raise ParameterError(f"chunk must be a positive whole number, got {chunk!r}")
    if int(worst) != worst or worst < 1:
        raise ParameterError(f"worst must be a positive whole number, got {worst!r}")
    if not (math.isfinite(e_min) and e_min > 0):
        raise ParameterError(f"e_min must be positive, got {e_min:g} m")
    samples, chunk, worst = int(samples), int(chunk), int(worst)
    total = samples if design == "sobol" else _grid_size(samples) ** 3
    mu = resolved["mu"]
    gain = resolved[sm_law.gain_name]
    eps = resolved.get("eps")
    evaluator = _Evaluator(derivation, resolved, model, backend, total)
    derivation.spec.evaluate(np.linspace(box.x[0], box.x[1], 257))  # a path undefined in the box fails early, by name

    # ---- sampling --------------------------------------------------------------------------
    top = _TopK(worst, 3)
    top_values_v1 = _TopK(1, 3)
    violations = 0
    lowest = _TopK(worst, 3)  # the violations of smallest V (largest -V)
    v1_max, v1_max_far, v1_pos = -math.inf, -math.inf, 0
    reach_residual, reach_literal_fail, reach_outside = 0.0, 0, -math.inf
    box_chi_margin = math.inf
    bar = _progress_bar(total, progress)
    t_sample = time.perf_counter()
    for points in _chunks(design, samples, chunk, box, seed):
        x, e, chi = points[:, 0], points[:, 1], points[:, 2]
        out = evaluator(x, e, chi)
        vdot, v2dot, chi_tilde, v1 = out["vdot"], out["v2dot"], out["chi_tilde"], out["v1dot_manifold"]
        top.update(vdot, points)
        bad = violation_mask(out, mu, gain)
        violations += int(np.count_nonzero(bad))
        if np.any(bad):
            level = 0.5 * e[bad] ** 2 + 0.5 * mu * chi_tilde[bad] ** 2
            lowest.update(-level, points[bad])
        top_values_v1.update(v1, points)
        v1_max = max(v1_max, float(np.max(v1)))
        far = np.abs(e) >= e_min
        if np.any(far):
            v1_max_far = max(v1_max_far, float(np.max(v1[far])))
        v1_pos += int(np.count_nonzero(v1 > 0))
        switch_arg = chi_tilde / eps if sm_law.switching == "sat" else chi_tilde
        bound = -gain * chi_tilde * _switch(sm_law, switch_arg)
        reach_residual = max(reach_residual, float(np.max(np.abs(v2dot - bound))))
        literal = -gain * np.abs(chi_tilde)
        reach_literal_fail += int(np.count_nonzero(v2dot > literal + TOLERANCE * (np.abs(literal) + np.abs(v2dot))))
        outside = np.abs(chi_tilde) >= (eps if eps is not None else 0.0)
        if np.any(outside):
            reach_outside = max(reach_outside, float(np.max(v2dot[outside] - literal[outside])))
        if not box.full_circle:
            chi_d = out["chi_d"]
            wrapped = chi_d + 2 * math.pi * np.round((0.5 * (box.chi[0] + box.chi[1]) - chi_d) / (2 * math.pi))
            margin = np.minimum(wrapped - box.chi[0], box.chi[1] - wrapped)
            box_chi_margin = min(box_chi_margin, float(np.min(margin)))
        bar.update(points.shape[0])
    bar.close()
    t_sample = time.perf_counter() - t_sample

    # ---- composite: worst cases, refinement, interval check ---------------------------------
    t_refine = time.perf_counter()
    at_worst = evaluator(top.points[:, 0], top.points[:, 1], top.points[:, 2])
    worst_cases = [
        {**_point_dict({key: float(at_worst[key][i]) for key in ("x", "y", "chi", "e", "chi_tilde")}), "vdot": float(v)}
        for i, v in enumerate(top.values)
    ]
    best_value, best_point = float(top.values[0]), top.points[0].copy()
    refinements = []
    refiner = _Refiner(derivation, resolved, model, box) if refine else None
    if refiner is not None:
        for start in top.points[:MAX_REFINED]:
            point, status, iters = refiner.maximise(start)
            value = evaluator.point(*point)["vdot"]
            refinements.append(
                {
                    "start": [float(v) for v in start],
                    "point": [float(v) for v in point],
                    "vdot": value,
                    "solver_status": status,
                    "iterations": iters,
                }
            )
            if value > best_value:
                best_value, best_point = value, point
    composite_expr = composite_expression(derivation, model)
    constants = _param_symbols(derivation, resolved)
    max_ev = evaluator.point(*best_point)
    counterexample = None
    if _violates(max_ev, mu, gain):
        enclosure = interval_at(composite_expr, constants, *best_point)
        on_s = max_ev["v1dot_manifold"]
        counterexample = {
            **_point_dict(max_ev),
            "vdot": best_value,
            "e_edot": max_ev["e"] * max_ev["e_dot"],
            "mu_v2dot": mu * max_ev["v2dot"],
            "e_dot": max_ev["e_dot"],
            "v1dot_manifold_same_x_e": on_s,
            "chi_d": max_ev["chi_d"],
            "chi_d_deg": math.degrees(max_ev["chi_d"]),
            "refined": bool(refinements) and best_value > float(top.values[0]),
            "vdot_interval": list(enclosure) if enclosure else None,
            "proven_by_interval_arithmetic": bool(enclosure and enclosure[0] > 0),
        }
    # region estimate: the smallest V among violations (sampled, then minimised with IPOPT)
    region_level, region_point = (float(-lowest.values[0]), lowest.points[0].copy()) if lowest.values.size else (math.inf, None)
    region_refinements = []
    for start in lowest.points[:MAX_REFINED]:
        shrunk = _shrink_along_ray(evaluator, start, mu, gain, box)
        if shrunk is not None and shrunk[0] < region_level:
            region_level, region_point = shrunk
    if refiner is not None:
        for start in lowest.points[:MAX_REFINED]:
            point, status, iters = refiner.minimise_level(start)
            ev = evaluator.point(*point)
            level = 0.5 * ev["e"] ** 2 + 0.5 * mu * ev["chi_tilde"] ** 2
            enclosure = interval_at(composite_expr, constants, *point)
            proven = bool(enclosure and enclosure[0] > 0)
            accepted = _violates(ev, mu, gain) or proven
            region_refinements.append(
                {
                    "start": [float(v) for v in start],
                    "point": [float(v) for v in point],
                    "level": level,
                    "vdot": ev["vdot"],
                    "vdot_interval": list(enclosure) if enclosure else None,
                    "proven_by_interval_arithmetic": proven,
                    "solver_status": status,
                    "iterations": iters,
                    "accepted": accepted,
                }
            )
            if accepted and level < region_level:
                region_level, region_point = level, point
    region = _region(box, mu, region_level, region_point, box_chi_margin, evaluator)
    region["refinements"] = region_refinements
    if region_point is not None:
        enclosure = interval_at(composite_expr, constants, *region_point)
        region["violation_vdot_interval"] = list(enclosure) if enclosure else None
        region["violation_proven"] = bool(enclosure and enclosure[0] > 0)
    t_refine = time.perf_counter() - t_refine
    local = local_mu_threshold(derivation, resolved, model, box)
    composite_status = STATUS_COUNTEREXAMPLE if counterexample else status_empirical(total)
    composite = {
        "claim": "Theorem 1: Vdot < 0 for (e, chi~) != 0 with V = e^2/2 + mu chi~^2/2 (eq. 21)",
        "status": composite_status,
        "samples": total,
        "violations": violations,
        "violation_fraction": violations / total,
        "max_vdot": best_value,
        "max_vdot_sampled": float(top.values[0]),
        "argmax": _point_dict(max_ev),
        "counterexample": counterexample,
        "worst_samples": worst_cases,
        "refinements": refinements,
        "region": region,
        "local_mu_threshold": local["threshold"] if sm_law.switching == "sat" else None,
        "local_analysis": local,
        "tolerance": f"Vdot > {TOLERANCE:g} x (|e|(v_g + |edot|) + mu|chi~|(eta + |d chi~/dt|)) counts as a violation",
    }

    # ---- manifold --------------------------------------------------------------------------
    t_cert = time.perf_counter()
    certificate = certify_manifold(derivation, resolved, model, box, e_min, max_boxes) if certify else None
    t_cert = time.perf_counter() - t_cert
    v1_point = evaluator.point(*top_values_v1.points[0])
    if v1_pos > 0:
        manifold_status = STATUS_COUNTEREXAMPLE
    elif certificate is not None and certificate["status"] == STATUS_CERTIFIED:
        manifold_status = STATUS_CERTIFIED
    else:
        manifold_status = status_empirical(total)
    manifold = {
        "claim": "Proposition 1: V1dot = e edot < 0 on the manifold chi = chi_d for e != 0 (eq. 10)",
        "status": manifold_status,
        "samples": total,
        "violations": v1_pos,
        "max_vdot": v1_max,
        "max_vdot_abs_e_ge_e_min": v1_max_far if math.isfinite(v1_max_far) else None,
        "e_min": e_min,
        "argmax": {
            "x": v1_point["x"],
            "y": v1_point["y"],
            "e": v1_point["e"],
            "chi_d": v1_point["chi_d"],
            "chi_d_deg": math.degrees(v1_point["chi_d"]),
        },
        "certificate": certificate,
        "ground_speed": "v_g along chi_d from the wind triangle",
    }

    # ---- reaching condition ------------------------------------------------------------------
    identity = _reaching_identity(derivation)
    if sm_law.switching == "sat":
        identity_text = "d chi~/dt = -eta sat(chi~/eps) exactly (symbolic identity of the generated closed loop)"
        holds_literal = reach_literal_fail == 0
        reaching_status = STATUS_CERTIFIED if identity else ("counterexample found" if reach_residual > 1e-6 else status_empirical(total))
        reaching_note = (
            "(18) Vdot2 <= -eta|chi~| is the sign law's; under sat it holds for |chi~| >= eps and inside the boundary layer "
            "Vdot2 = -(eta/eps) chi~^2 > -eta|chi~|: reaching the layer takes at most (pi - eps)/eta s, then chi~ decays exponentially. "
            "The paper's (24) writes -(mu eta/eps)|chi~| for |chi~| >= eps; the correct term is -mu eta |chi~| (equal at eps = 1)."
        )
    else:
        identity_text = "d chi~/dt = -eta sign(chi~) exactly (symbolic identity of the generated closed loop)"
        holds_literal = reach_literal_fail == 0
        reaching_status = STATUS_CERTIFIED if identity else ("counterexample found" if reach_residual > 1e-6 else status_empirical(total))
        reaching_note = "(18) holds with equality: Vdot2 = -eta|chi~|, so chi~ reaches 0 within |chi~(0)|/eta <= pi/eta s."
    reaching = {
        "claim": "(18): Vdot2 = chi~ d chi~/dt <= -eta |chi~| (sign law); -eta chi~ sat(chi~/eps) for the sat law (19)",
        "status": reaching_status,
        "identity": identity_text if identity else "the closed loop did NOT reduce symbolically to -eta switch(chi~/eps)",
        "symbolic_identity": identity,
        "max_abs_residual_sampled": reach_residual,
        "literal_18_violations": reach_literal_fail,
        "literal_18_holds_in_samples": holds_literal,
        "max_vdot2_plus_eta_abs_chi_tilde_outside_layer": reach_outside if math.isfinite(reach_outside) else None,
        "note": reaching_note,
    }

    # ---- cascade: what holds ---------------------------------------------------------------
    v_max = model.airspeed + model.wind_speed
    if sm_law.switching == "sat":
        t_reach = (math.pi - eps) / gain if eps < math.pi else 0.0
        decay = gain / eps
    else:
        t_reach, decay = math.pi / gain, None
    e_max = max(abs(box.e[0]), abs(box.e[1]))
    cascade = {
        "chi_tilde_dot": identity_text if identity else None,
        "time_to_boundary_layer_s": t_reach,
        "decay_rate_in_layer_per_s": decay,
        "max_grad_norm_sampled": local["max_grad_norm"],
        "e_rate_bound_m_per_s": local["max_grad_norm"] * v_max,
        "e_bound_at_layer_m": e_max + local["max_grad_norm"] * v_max * t_reach,
        "manifold_status": manifold_status,
        "argument": (
            "chi~ obeys its own equation, independent of e: it reaches the boundary layer |chi~| <= eps within (pi - eps)/eta s "
            "and then decays like exp(-eta t/eps); over that finite time |edot| <= |grad phi| (v_a + v_w) keeps e bounded; on the "
            "manifold Proposition 1 makes e -> 0. The cascade (e-dynamics driven by a decaying chi~) is the argument that replaces "
            "Theorem 1's; the Monte Carlo runs check it from many starts. The tool does not prove the cascade step."
        ),
    }

    # ---- Monte Carlo -------------------------------------------------------------------------
    t_mc = time.perf_counter()
    mc_dict = None
    if montecarlo_cases:
        from acvf_design.analysis.montecarlo import monte_carlo

        mc_bar = _progress_bar(100, progress, desc="monte carlo", unit="%")

        def step(i: int, n_steps: int) -> None:
            mc_bar.update(int(100 * i / max(n_steps, 1)) - mc_bar.n)

        mc = monte_carlo(
            derivation,
            resolved,
            model,
            box,
            n=montecarlo_cases,
            duration=montecarlo_duration,
            dt=montecarlo_dt,
            seed=seed + 1,
            progress=step,
        )
        mc_bar.close()
        mc_dict = mc.to_dict()
    t_mc = time.perf_counter() - t_mc

    verdict = _verdict(composite, manifold, reaching, mc_dict, mu, local)
    problem = {
        "path": derivation.spec.text,
        "path_description": derivation.spec.describe(),
        "law": sm_law.name,
        "params": dict(resolved),
        "airspeed": model.airspeed,
        "wind_speed": model.wind_speed,
        "wind_direction_deg": math.degrees(model.wind_direction),
        "box": box.to_dict(),
    }
    sampling = {
        "design": design,
        "scrambled": design == "sobol",
        "seed": seed,
        "samples": total,
        "chunk": chunk,
        "dimensions": ["x", "e", "chi"],
        "placement": "y = f(x) - e; v_g from the wind triangle along chi",
    }
    if design == "sobol" and total & (total - 1):
        sampling["note"] = "Sobol balance properties are exact only for powers of two"
    if design == "grid":
        sampling["per_axis"] = _grid_size(samples)
    timing = {
        "total": time.perf_counter() - started,
        "sampling": t_sample,
        "refinement": t_refine,
        "certificate": t_cert,
        "montecarlo": t_mc,
        "samples_per_s": total / t_sample if t_sample > 0 else None,
    }
    return VerificationResult(problem, sampling, composite, manifold, reaching, cascade, mc_dict, composite_status, verdict, timing)


def _is_curve(path: PathSpec | str | Derivation) -> bool:
    """True for an implicit or parametric curve (text, spec or derivation)."""
    if isinstance(path, Derivation):
        return path.spec.kind != "explicit"
    if isinstance(path, PathSpec):
        return path.kind != "explicit"
    from acvf_design.paths.curves import split_kind

    return isinstance(path, str) and split_kind(path)[0] != "explicit"


def _shrink_along_ray(
    evaluator: _Evaluator, point: np.ndarray, mu: float, gain: float, box: Box, steps: int = 64
) -> tuple[float, np.ndarray] | None:
    """The violation of smallest V on the ray from the manifold point (x, e = 0, χ̃ = 0) through ``point``.

    Scales (e, χ̃) by 2^-j, j = 1..steps, at the same x. Near the origin V̇ and V are both quadratic,
    so a violation along a direction of the indefinite quadratic form persists all the way down.
    """
    x, e, chi = (float(v) for v in point)
    chi_tilde = evaluator.point(x, e, chi)["chi_tilde"]
    scale = 2.0 ** -np.arange(1, steps + 1)
    xs, es = np.full(steps, x), e * scale
    chi_d = evaluator(xs, es, np.zeros(steps))["chi_d"]
    chis = chi_d + chi_tilde * scale
    if not box.full_circle:
        chis = chis + 2 * math.pi * np.round((0.5 * (box.chi[0] + box.chi[1]) - chis) / (2 * math.pi))
    out = evaluator(xs, es, chis)
    inside = np.ones(steps, dtype=bool) if box.full_circle else (chis >= box.chi[0]) & (chis <= box.chi[1])
    bad = violation_mask(out, mu, gain) & inside
    if not np.any(bad):
        return None
    levels = np.where(bad, 0.5 * out["e"] ** 2 + 0.5 * mu * out["chi_tilde"] ** 2, np.inf)
    j = int(np.argmin(levels))
    return float(levels[j]), np.array([x, es[j], chis[j]])


def _region(box: Box, mu: float, level: float, point: np.ndarray | None, chi_margin: float, evaluator: _Evaluator) -> dict[str, Any]:
    """The largest c with {V <= c} inside the box and below every violation found."""
    if not (box.e[0] < 0 < box.e[1]):
        return {"c": None, "limited_by": "the box does not contain e = 0", "violation_point": None}
    c_box = 0.5 * min(box.e[0] ** 2, box.e[1] ** 2)
    limited = "the box's e range"
    if not box.full_circle:
        c_chi = 0.5 * mu * max(chi_margin, 0.0) ** 2
        if c_chi < c_box:
            c_box, limited = c_chi, "the box's chi range"
    c = c_box
    violation = None
    if point is not None:
        violation = {**_point_dict(evaluator.point(*point)), "level": level}
        if level <= c:
            c, limited = level, "a violation (Vdot > 0) at that level"
    return {
        "c": c,
        "limited_by": limited,
        "e_bound_m": math.sqrt(2 * c),
        "chi_tilde_bound_rad": math.sqrt(2 * c / mu),
        "violation_point": violation,
        "kind": "estimate: no violation was found below c (sampled and refined; not a proof that none exists)",
        "violation_proven": False,
        "degenerate": bool(point is not None and c < 1e-12),
    }


def _verdict(composite: dict, manifold: dict, reaching: dict, mc: dict | None, mu: float, local: dict) -> str:
    lines = []
    ce = composite["counterexample"]
    if ce:
        lines.append(
            f"Theorem 1 does not hold as stated: Vdot = {ce['vdot']:.6g} > 0 at x = {ce['x']:.4f} m, y = {ce['y']:.4f} m, "
            f"chi = {ce['chi_deg']:.3f} deg (e = {ce['e']:.4f} m, chi~ = {ce['chi_tilde_deg']:.3f} deg)"
            + (", proven with interval arithmetic" if ce["proven_by_interval_arithmetic"] else "")
            + "."
        )
        lines.append(
            "Failing step: after (24) the proof takes e*edot < 0 for all e != 0 'from Proposition 1', but Proposition 1 "
            "evaluates edot on the manifold chi = chi_d; off it edot = |grad phi| v_g sin(chi_t - chi) and "
            f"e*edot = {ce['e_edot']:.6g} > 0 at the counterexample, while V1dot on the manifold at the same (x, e) is "
            f"{ce['v1dot_manifold_same_x_e']:.6g}. The mu*V2dot term ({ce['mu_v2dot']:.6g}) does not compensate."
        )
        threshold = composite.get("local_mu_threshold")
        if threshold:
            more = "below" if mu <= threshold else "above"
            lines.append(
                f"Near the origin V is a Lyapunov function only for mu > {threshold:.4g} (linearisation); mu = {mu:g} is {more} it. "
                f"Region estimate: c = {composite['region']['c']:.6g} ({composite['region']['limited_by']})."
            )
    else:
        lines.append(f"Theorem 1's composite Vdot: {composite['status']} (empirical; not a proof).")
    lines.append(f"What holds: reaching condition — {reaching['status']}: {reaching['identity']}.")
    cert = manifold.get("certificate")
    cert_text = f"; interval certificate on |e| >= {cert['e_min']:g} m: {cert['status']}" if cert else ""
    lines.append(f"Proposition 1 on the manifold — {manifold['status']} (max sampled V1dot = {manifold['max_vdot']:.3g}{cert_text}).")
    if mc:
        lines.append(
            f"Monte Carlo — {mc['settled']} of {mc['cases']} random starts in the box settled (|e| <= 0.2 m) within {mc['duration_s']:g} s."
        )
    return "\n".join(lines)


def _progress_bar(total: int, enabled: bool, desc: str = "verify", unit: str = "samples") -> Any:
    from tqdm import tqdm

    return tqdm(
        total=total, unit=unit, unit_scale=unit == "samples", disable=not (enabled and sys.stderr.isatty()), file=sys.stderr, desc=desc
    )


__all__ = [
    "DEFAULT_E_MIN",
    "DEFAULT_SAMPLES",
    "STATUS_CERTIFIED",
    "STATUS_COUNTEREXAMPLE",
    "TOLERANCE",
    "Box",
    "VerificationResult",
    "certify_manifold",
    "composite_expression",
    "local_mu_threshold",
    "manifold_expression",
    "status_empirical",
    "verify",
    "versions",
]
