"""The closed loop of an explicit path as SymPy expressions: identities, symbolic proofs, enclosures and the interval certificate.

The expressions are the derivation's analysis outputs with ``y = f(x) - e_box`` (so the error is a
coordinate of the box) and the ground speed from the wind triangle; they are walked node by node by
:mod:`acvf_design.analysis.interval` for rigorous enclosures, never printed or re-parsed.

**Symbolic proofs.** Both proofs split the error's sign (e = σε with ε > 0 a positive symbol, σ = ±1, and y = f(x) − e), so
``Abs`` and ``sign`` disappear, and then reduce with SymPy's assumption-respecting rewrites only
(``expand``, ``expand_trig``, ``powdenest``, ``powsimp``, ``cancel`` — never ``force=True``):

- **Proposition 1** (:func:`manifold_sign_proof`): V̇₁ on χ = χ_d divided by −ε·v_g·(1 − e^{−kε}) reduces
  to a factor q(x) that SymPy proves positive, or a root sqrt(A) with A − (1 + f′²) expanding to a
  number d, |d| < 1/2 (0, or the rounding of float coefficients: recorded), so A >= 1 − |d| > 0. So
  V̇₁ = −|e|·√(1 + f′²)·(1 − e^{−k|e|})·v_g(χ_d) with v_g ≥ v_a − v_w > 0 (the wind triangle's minimum):
  V̇₁ < 0 for every x where f is defined, every e ≠ 0, every k > 0 and every wind below the airspeed.
- **Reaching condition** (:func:`reaching_field_proof`): dχ̃/dt is computed by differentiating
  χ̃ = wrap(χ − χ_d(x, y)) along the closed-loop vector field — ẋ = v_g cos χ, ẏ = v_g sin χ, and the
  course rate the model flies (:func:`~acvf_design.sim.model.course_rate` of the law's χ_c) — not from
  the program's own χ̇_d term; the residual dχ̃/dt + η·switch(χ̃/ε) is reduced to 0 (with
  e^{kε} = 1 + W, W > 0).

Where the reduction does not reach the form (an expression too large for :data:`SYMBOLIC_BUDGET_OPS`,
or a residual SymPy cannot cancel) the proof is ``undecided`` and the caller falls back to interval
certificates or samples, saying which.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import sympy as sp

from acvf_design import symbols as sym
from acvf_design.analysis.boxes import Box
from acvf_design.analysis.branch_and_bound import PROOF_CERTIFIED, PROOF_REFUTED, prove_negative
from acvf_design.analysis.interval import METHOD as INTERVAL_METHOD
from acvf_design.analysis.interval import IntervalDomainError, IntervalUnsupported, interval, interval_eval, lower, upper
from acvf_design.analysis.verify.evaluate import rate_correction, require_static_model, turn_limited
from acvf_design.analysis.verify.options import DEFAULT_E_MIN
from acvf_design.analysis.verify.violations import STATUS_CERTIFIED, STATUS_COUNTEREXAMPLE, STATUS_NOT_ATTEMPTED, STATUS_UNDECIDED
from acvf_design.errors import ParameterError
from acvf_design.laws import SlidingModeLaw
from acvf_design.laws.base import sat
from acvf_design.laws.derive import MU, Derivation
from acvf_design.sim.closed_loop import SymbolicNamespace
from acvf_design.sim.model import Model, course_rate, crab_cosine, ground_speed

#: The error e as a coordinate of the box (``y = f(x) - e_box``).
E_BOX = sp.Symbol("e_box", real=True)


def require_explicit(derivation: Derivation) -> None:
    """Raise :class:`ParameterError` unless the derivation is on an explicit path y = f(x).

    Parameters
    ----------
    derivation
        A derived law.

    Raises
    ------
    ParameterError
        On an implicit or parametric curve.

    Examples
    --------
    >>> from acvf_design.analysis.verify.symbolic import require_explicit
    >>> from acvf_design.laws.derive import derive
    >>> require_explicit(derive("10*sin(0.05*x)"))
    >>> require_explicit(derive("implicit: x**2 + y**2 - 2500"))
    Traceback (most recent call last):
    ...
    acvf_design.errors.ParameterError: verification samples explicit paths y = f(x); 'implicit: x**2 + y**2 - 2500' is implicit
    """
    if derivation.spec.is_curve:
        raise ParameterError(f"verification samples explicit paths y = f(x); '{derivation.spec.text}' is {derivation.spec.kind}")


def _on_box(expr: sp.Expr, derivation: Derivation) -> sp.Expr:
    """``expr`` with y = f(x) - e_box (so e becomes a coordinate of the box)."""
    return expr.xreplace({sym.y: derivation.spec.expr - E_BOX})


def switch(law: SlidingModeLaw, z: Any, xp: Any = np) -> Any:
    """The law's switching function of ``z``: ``sat`` (clip to [-1, 1]) or ``sign``, in NumPy or SymPy (``xp``).

    Parameters
    ----------
    law
        The sliding-mode law (its ``switching``: ``sat`` or ``sign``).
    z
        The argument: χ̃/ε under sat, χ̃ under sign (arrays, or an expression with ``xp`` SymPy).
    xp
        ``numpy`` or ``sympy``.

    Returns
    -------
    numpy.ndarray or sympy.Expr
        The switching function of ``z``.

    Examples
    --------
    >>> import numpy as np
    >>> import sympy as sp
    >>> from acvf_design.analysis.verify.symbolic import switch
    >>> from acvf_design.laws import get_law
    >>> z = np.array([-2.0, 0.5, 3.0])
    >>> switch(get_law("proposed"), z).tolist(), switch(get_law("proposed-sign"), z).tolist()
    ([-1.0, 0.5, 1.0], [-1.0, 1.0, 1.0])
    >>> switch(get_law("proposed"), sp.Symbol("z"), sp)
    Min(1, Max(-1, z))
    """
    if law.switching == "sat":
        return sat(z) if xp is sp else np.clip(z, -1.0, 1.0)
    return sp.sign(z) if xp is sp else np.sign(z)


def reaching_identity(derivation: Derivation) -> bool:
    """True when the generated closed loop reduces symbolically to dχ̃/dt = −η·switch(χ̃/ε).

    This checks the analysis program's own ``chi_tilde_dot`` term; :func:`reaching_field_proof` checks
    it along the closed-loop vector field.

    Parameters
    ----------
    derivation
        A sliding-mode law derived on a path.

    Returns
    -------
    bool
        Whether the difference expands to 0.

    Examples
    --------
    >>> from acvf_design.analysis.verify.symbolic import reaching_identity
    >>> from acvf_design.laws.derive import derive
    >>> reaching_identity(derive("10*sin(0.05*x)"))
    True
    """
    law = derivation.law
    assert isinstance(law, SlidingModeLaw)
    analysis = derivation.analysis
    chi_tilde = analysis.expression("chi_tilde")
    gain = law.param_symbol(law.gain_name)
    arg = chi_tilde / law.param_symbol("eps") if law.switching == "sat" else chi_tilde
    target = -gain * switch(law, arg, sp)
    difference = analysis.expression("chi_tilde_dot") - target
    return difference == 0 or sp.expand(difference) == 0


def manifold_expression(derivation: Derivation, model: Model) -> sp.Expr:
    """V̇₁ on χ = χ_d as an expression in x, ``e_box`` and the gains, with v_g the ground speed along χ_d.

    Parameters
    ----------
    derivation
        A sliding-mode law derived on an explicit path y = f(x).
    model
        Airspeed and wind (the ground speed along χ_d).

    Returns
    -------
    sympy.Expr
        V̇₁ with ``y = f(x) - e_box`` (:data:`E_BOX`), ready for interval evaluation over (x, e).

    Raises
    ------
    ParameterError
        On an implicit or parametric curve.

    Examples
    --------
    >>> from acvf_design.analysis.verify import manifold_expression
    >>> from acvf_design.laws.derive import derive
    >>> from acvf_design.sim.model import Model
    >>> sorted(str(s) for s in manifold_expression(derive("0.008*x**2"), Model()).free_symbols)
    ['e_box', 'k', 'x']
    """
    require_explicit(derivation)
    wind_x, wind_y = model.wind
    chi_d = _on_box(derivation.program.expression("chi_d"), derivation)
    v_g = ground_speed(chi_d, sp.Float(model.airspeed), sp.Float(wind_x), sp.Float(wind_y), xp=sp)
    expr = _on_box(derivation.analysis.expression("v1dot_manifold"), derivation)
    return expr.xreplace({sym.v_g: v_g, sym.chi: chi_d})


def composite_expression(derivation: Derivation, model: Model) -> sp.Expr:
    """The composite V̇ as an expression in x, ``e_box``, chi and the gains (μ included).

    With a turn limit in the model (``a_max``, ``bank_limit``) the realised course rate's difference
    from the commanded one is added (:func:`~acvf_design.analysis.verify.evaluate.rate_correction`).

    Parameters
    ----------
    derivation
        A sliding-mode law derived on an explicit path y = f(x).
    model
        Airspeed, wind and turn limits; a roll lag is refused.

    Returns
    -------
    sympy.Expr
        V̇ = e ė + μ χ̃ dχ̃/dt with ``y = f(x) - e_box`` (:data:`E_BOX`) and v_g from the wind triangle along chi.

    Raises
    ------
    ParameterError
        On an implicit or parametric curve, or for a model with ``roll_tau > 0``.

    Examples
    --------
    >>> from acvf_design.analysis.verify import composite_expression
    >>> from acvf_design.laws.derive import derive
    >>> from acvf_design.sim.model import Model
    >>> sorted(str(s) for s in composite_expression(derive("0.008*x**2"), Model()).free_symbols)
    ['chi', 'e_box', 'eps', 'eta', 'k', 'mu', 'x']
    """
    require_explicit(derivation)
    require_static_model(model)
    wind_x, wind_y = model.wind
    v_g = ground_speed(sym.chi, sp.Float(model.airspeed), sp.Float(wind_x), sp.Float(wind_y), xp=sp)
    vdot = derivation.analysis.expression("vdot")
    if turn_limited(model):
        law = derivation.law
        assert isinstance(law, SlidingModeLaw)
        chi_c = derivation.program.expression("chi_c")
        delta = rate_correction(model, sym.chi, chi_c, law.param_symbol("alpha"), sym.v_g, SymbolicNamespace)
        vdot = vdot + MU.symbol * derivation.analysis.expression("chi_tilde") * delta
    return _on_box(vdot, derivation).xreplace({sym.v_g: v_g})


def param_symbols(derivation: Derivation, params: Mapping[str, float]) -> dict[sp.Symbol, float]:
    """The analysis program's parameter symbols with their values.

    Parameters
    ----------
    derivation
        A derived law.
    params
        Values by name (every parameter of the analysis program, e.g. ``derivation.analysis.resolve({})``).

    Returns
    -------
    dict
        ``{sympy.Symbol: value}``, the constants of :func:`interval_at` and the interval certificate.

    Examples
    --------
    >>> from acvf_design.analysis.verify.symbolic import param_symbols
    >>> from acvf_design.laws.derive import derive
    >>> derivation = derive("10*sin(0.05*x)")
    >>> param_symbols(derivation, derivation.analysis.resolve({}))
    {k: 0.12, eta: 1.0, eps: 1.0, alpha: 1.0, mu: 1.0}
    """
    return {p.symbol: params[p.name] for p in derivation.analysis.params}


def interval_at(expr: sp.Expr, constants: Mapping[sp.Symbol, float], x: float, e: float, chi: float) -> tuple[float, float] | None:
    """Rigorous enclosure ``(lo, hi)`` of ``expr`` at one point, or None where it cannot be enclosed.

    Parameters
    ----------
    expr
        An expression in x, :data:`E_BOX`, chi and the parameters (e.g. :func:`composite_expression`).
    constants
        The parameter symbols with their values (:func:`param_symbols`).
    x, e, chi
        The point: position along the path (m), error (m) and course (rad).

    Returns
    -------
    tuple of float or None
        ``(lo, hi)`` containing the exact value, or None where interval arithmetic does not support a
        function of ``expr`` or it is undefined there.

    Examples
    --------
    >>> from acvf_design.analysis.verify.symbolic import composite_expression, interval_at, param_symbols
    >>> from acvf_design.laws.derive import derive
    >>> from acvf_design.sim.model import Model
    >>> derivation = derive("10*sin(0.05*x)")
    >>> expr = composite_expression(derivation, Model())
    >>> lo, hi = interval_at(expr, param_symbols(derivation, derivation.analysis.resolve({})), 0.0, 5.0, 0.0)
    >>> round(lo, 6), 0 < hi - lo < 1e-9  # V̇ > 0 there, proven
    (34.163316, True)
    """
    env = {sym: interval(value) for sym, value in constants.items()}
    env.update({sym.x: interval(x), E_BOX: interval(e), sym.chi: interval(chi)})
    try:
        value = interval_eval(expr, env)
    except (IntervalUnsupported, IntervalDomainError):
        return None
    return lower(value), upper(value)


@dataclass
class ManifoldCertificate:
    """Outcome of the interval proof of Proposition 1 on ``|e| >= e_min``.

    Attributes
    ----------
    status
        ``certified``, ``counterexample`` (a point where V̇₁ > 0 is proven), ``undecided`` or
        ``not_attempted`` (:class:`~acvf_design.analysis.verify.violations.Status` values; ``reason`` says why).
    e_min
        Smallest |e| (m) of the certified region.
    boxes
        Interval evaluations spent over all regions.
    regions
        One JSON-ready proof record per region of e (its x and e ranges and the proof's statistics).
    reason
        Why the proof was not attempted, else None.

    Examples
    --------
    >>> from acvf_design.analysis.verify.symbolic import ManifoldCertificate
    >>> certificate = ManifoldCertificate("not_attempted", 0.01, 0, reason="the box has no |e| >= e_min")
    >>> certificate
    ManifoldCertificate('not_attempted', |e| >= 0.01 m, 0 boxes)
    >>> certificate.to_dict()["reason"]
    'the box has no |e| >= e_min'
    """

    status: str
    e_min: float
    boxes: int
    regions: list[dict[str, Any]] = field(default_factory=list)
    reason: str | None = None

    METHOD = f"{INTERVAL_METHOD}: branch-and-bound over (x, e)"

    def __repr__(self) -> str:
        return f"ManifoldCertificate({self.status!r}, |e| >= {self.e_min:g} m, {self.boxes} boxes)"

    def to_dict(self) -> dict[str, Any]:
        """The JSON section ``manifold.certificate``: the region, the method, each region's proof record, the status and the boxes spent."""
        return {
            "e_min": self.e_min,
            "method": self.METHOD,
            "regions": self.regions,
            "status": self.status,
            "reason": self.reason,
            "boxes": self.boxes,
        }


class IntervalCertificate:
    """The interval branch-and-bound check of Proposition 1: V̇₁ < 0 on χ = χ_d for x in the box and ``|e| >= e_min``.

    :meth:`finish` runs the proof on each region of e that meets the box and gives the :class:`ManifoldCertificate`.

    Parameters
    ----------
    derivation
        A sliding-mode law derived on an explicit path y = f(x).
    params
        The resolved law parameters.
    model
        Airspeed and wind (the ground speed along χ_d).
    box
        The box: its x range and e range are certified.
    e_min
        Smallest |e| (m) of the certified region (V̇₁ = 0 at e = 0).
    max_boxes
        Budget of the branch-and-bound (boxes per region of e).

    Raises
    ------
    ParameterError
        For a non-positive or non-finite ``e_min``.

    Examples
    --------
    >>> from acvf_design.analysis.boxes import Box
    >>> from acvf_design.analysis.verify.symbolic import IntervalCertificate
    >>> from acvf_design.laws.derive import derive
    >>> from acvf_design.sim.model import Model
    >>> derivation = derive("10*sin(0.05*x)")
    >>> box = Box(x=(0.0, 20.0), e=(-5.0, 5.0))
    >>> certificate = IntervalCertificate(derivation, derivation.analysis.resolve({}), Model(), box, e_min=0.5).finish()
    >>> certificate.status, len(certificate.regions)  # e in [0.5, 5] and [-5, -0.5]
    ('certified', 2)
    """

    def __init__(
        self,
        derivation: Derivation,
        params: Mapping[str, float],
        model: Model,
        box: Box,
        e_min: float = DEFAULT_E_MIN,
        max_boxes: int = 20000,
    ) -> None:
        if not (math.isfinite(e_min) and e_min > 0):
            raise ParameterError(f"e_min must be positive, got {e_min:g} m")
        self.derivation, self.params, self.model, self.box = derivation, params, model, box
        self.e_min, self.max_boxes = e_min, max_boxes

    def finish(self) -> ManifoldCertificate:
        """Prove the sign on each region of e (``e >= e_min`` and ``e <= -e_min``) that meets the box."""
        box, e_min = self.box, self.e_min
        e_ranges = []
        if box.e[1] > e_min:
            e_ranges.append((max(e_min, box.e[0]), box.e[1]))
        if box.e[0] < -e_min:
            e_ranges.append((box.e[0], min(-e_min, box.e[1])))
        if not e_ranges:
            return ManifoldCertificate(STATUS_NOT_ATTEMPTED, e_min, 0, reason="the box has no |e| >= e_min")
        try:
            expr = manifold_expression(self.derivation, self.model)
        except ParameterError as exc:
            return ManifoldCertificate(STATUS_NOT_ATTEMPTED, e_min, 0, reason=str(exc))
        constants = param_symbols(self.derivation, self.params)
        regions: list[dict[str, Any]] = []
        statuses, total = [], 0
        for e_range in e_ranges:
            try:
                proof = prove_negative(expr, [sym.x, E_BOX], [box.x, e_range], constants, max_boxes=self.max_boxes)
            except IntervalUnsupported as exc:
                return ManifoldCertificate(STATUS_NOT_ATTEMPTED, e_min, total, regions, reason=str(exc))
            total += proof.boxes
            statuses.append(proof.status)
            regions.append({"x": list(box.x), "e": list(e_range), **proof.to_dict()})
        if all(s == PROOF_CERTIFIED for s in statuses):
            status = STATUS_CERTIFIED
        elif PROOF_REFUTED in statuses:
            status = STATUS_COUNTEREXAMPLE
        else:
            status = STATUS_UNDECIDED
        return ManifoldCertificate(status, e_min, total, regions)


def certify_manifold(
    derivation: Derivation, params: Mapping[str, float], model: Model, box: Box, e_min: float = DEFAULT_E_MIN, max_boxes: int = 20000
) -> dict[str, Any]:
    """Interval branch-and-bound proof that V̇₁ < 0 on χ = χ_d for every x in the box and ``e_min <= |e|`` in the box.

    Returns a JSON-ready dict with ``status`` (certified, counterexample, undecided or not_attempted with a
    ``reason``), the sub-regions and their proof statistics.
    """
    return IntervalCertificate(derivation, params, model, box, e_min, max_boxes).finish().to_dict()


#: The largest expression (``sympy.count_ops``) the symbolic proofs take on; larger ones are left to intervals.
SYMBOLIC_BUDGET_OPS = 3000
#: The positive magnitude of the error in the proofs (e = ±ε).
EPS_POS = sp.Symbol("epsilon_e", positive=True)
_W = sp.Symbol("W_pos", positive=True)
_VG = sp.Symbol("v_g_pos", positive=True)

MANIFOLD_SCOPE = "every x where f and f' are defined, every e != 0, every k > 0, every wind speed below the airspeed"
REACHING_SCOPE = "every state with e != 0 off the wrap chi~ = pi, every k, eta, eps, alpha > 0 and every wind below the airspeed"


def _no_expm1(expr: sp.Expr) -> sp.Expr:
    return expr.replace(lambda n: n.func.__name__ == "expm1", lambda n: sp.exp(n.args[0]) - 1)


def _on_side(expr: sp.Expr, derivation: Derivation, sign: int) -> sp.Expr:
    """``expr`` at e = sign·ε (y = f(x) − e), with expm1 written as exp − 1."""
    return _no_expm1(expr.xreplace({sym.y: derivation.spec.expr - sign * EPS_POS}))


def _too_large(*exprs: sp.Expr) -> bool:
    return sum(sp.count_ops(e) for e in exprs) > SYMBOLIC_BUDGET_OPS


def manifold_sign_proof(derivation: Derivation) -> dict[str, Any]:
    """The symbolic proof that V̇₁ < 0 on χ = χ_d for every x and e ≠ 0 (JSON-ready; ``status`` certified or undecided).

    Parameters
    ----------
    derivation
        A sliding-mode law derived on an explicit path y = f(x).

    Returns
    -------
    dict
        ``method``, ``identity`` and ``status``: ``certified`` with the ``factor`` q(x), whether q² is
        1 + f'² (and by how much it differs: ``factor_squared_offset``), whether ė off the manifold has the
        form the cascade bounds, and the ``scope``; else ``undecided`` or ``not_attempted`` with a ``reason``.

    Examples
    --------
    >>> from acvf_design.analysis.verify.symbolic import manifold_sign_proof
    >>> from acvf_design.laws.derive import derive
    >>> proof = manifold_sign_proof(derive("10*sin(0.05*x)"))
    >>> proof["status"], proof["factor"], proof["factor_squared_is_1_plus_fprime_squared"]
    ('certified', 'sqrt(0.25*cos(0.05*x)**2 + 1)', True)
    """
    law = derivation.law
    assert isinstance(law, SlidingModeLaw)
    expr = derivation.analysis.expression("v1dot_manifold")
    out: dict[str, Any] = {
        "method": "symbolic (SymPy): V1dot / (-|e| v_g (1 - exp(-k|e|))) = q(x) with q > 0 and q^2 = 1 + f'^2",
        "identity": "V1dot = -|e| sqrt(1 + f'^2) (1 - exp(-k|e|)) v_g(chi_d), v_g >= v_a - v_w > 0",
    }
    if _too_large(expr):
        return {**out, "status": STATUS_NOT_ATTEMPTED, "reason": f"the expression has more than {SYMBOLIC_BUDGET_OPS} operations"}
    k = law.param_symbol("k") if any(p.name == "k" for p in law.params) else None
    if k is None or not k.is_positive:
        return {**out, "status": STATUS_NOT_ATTEMPTED, "reason": "the law has no positive gain k"}
    slope = sp.diff(derivation.spec.expr, sym.x)
    factors, offsets = [], []
    for sign in (1, -1):
        side = _on_side(expr, derivation, sign).xreplace({sym.v_g: _VG})
        q = sp.cancel(sp.powsimp(side / (-EPS_POS * _VG * (1 - sp.exp(-k * EPS_POS)))))
        # q = sqrt(A) (a principal root) with A - (1 + f'^2) a number d, |d| < 1/2 (float rounding of the
        # coefficients): then A >= 1 - |d| > 0; or SymPy shows q > 0 directly
        offset = sp.expand(q**2 - 1 - slope**2) if q.is_Pow and q.exp == sp.Rational(1, 2) else None
        root = offset is not None and offset.is_number and abs(float(offset)) < 0.5
        if q.free_symbols - {sym.x} or not (q.is_positive is True or root):
            return {
                **out,
                "status": STATUS_UNDECIDED,
                "reason": f"for e {'>' if sign > 0 else '<'} 0 the quotient {q} is not shown positive",
            }
        factors.append(q)
        offsets.append(abs(float(offset)) if root else None)
    square = all(o is not None for o in offsets)
    # off the manifold: edot = v_g (f' cos chi - sin chi) = |grad phi| v_g sin(chi_t - chi), the form the cascade bounds
    e_dot = derivation.analysis.expression("e_dot").xreplace({sym.y: derivation.spec.expr - EPS_POS})
    off_form = sp.expand(sp.expand_trig(e_dot - sym.v_g * (slope * sp.cos(sym.chi) - sp.sin(sym.chi)))) == 0
    return {
        **out,
        "status": STATUS_CERTIFIED,
        "factor": str(factors[0]),
        "factor_squared_is_1_plus_fprime_squared": bool(square),
        "factor_squared_offset": max(offsets) if square else None,
        "e_dot_is_v_g_times_fprime_cos_chi_minus_sin_chi": bool(off_form),
        "same_factor_both_sides": bool(sp.expand(factors[0] - factors[1]) == 0),
        "scope": MANIFOLD_SCOPE,
    }


def field_residual(derivation: Derivation, model: Model, command: sp.Expr | None = None) -> sp.Expr:
    """dχ̃/dt along the closed-loop vector field plus η·switch(χ̃/ε), in x, y, χ, v_g and the gains (0 when (18) holds exactly).

    Parameters
    ----------
    derivation
        A sliding-mode law derived on an explicit path y = f(x).
    model
        Airspeed, wind and turn limits (the course rate the model flies).
    command
        An expression to use instead of the program's χ_c (to check that a wrong command is caught), or None.

    Returns
    -------
    sympy.Expr
        The residual; it reduces to 0 on each side e = ±ε where (18) holds (:func:`reaching_field_proof`).

    Examples
    --------
    >>> from acvf_design import symbols as sym
    >>> from acvf_design.analysis.verify.symbolic import field_residual
    >>> from acvf_design.laws.derive import derive
    >>> from acvf_design.sim.model import Model
    >>> residual = field_residual(derive("10*sin(0.05*x)"), Model())
    >>> point = {sym.x: 0, sym.y: -5, sym.chi: 0, sym.v_g: 14}
    >>> value = residual.subs(point).subs({s: 1 for s in residual.free_symbols - set(point)})
    >>> abs(float(value.subs("k", 0.12))) < 1e-12  # k = 0.12, every other gain 1
    True
    """
    law = derivation.law
    assert isinstance(law, SlidingModeLaw)
    program = derivation.program
    chi_d = program.expression("chi_d")
    chi_c = program.expression("chi_c") if command is None else command
    chi_tilde = derivation.analysis.expression("chi_tilde")
    alpha, gain = law.param_symbol("alpha"), law.param_symbol(law.gain_name)
    wind_x, wind_y = model.wind
    cos_crab = crab_cosine(sym.chi, sp.Float(model.airspeed), sp.Float(wind_x), sp.Float(wind_y), SymbolicNamespace)
    rate = course_rate(
        sym.chi,
        chi_c,
        alpha,
        sym.v_g,
        model.a_max,
        SymbolicNamespace,
        bank_limit=model.bank_limit,
        cos_crab=cos_crab if model.bank_limit is not None else None,
    )
    chi_d_rate = sp.diff(chi_d, sym.x) * sym.v_g * sp.cos(sym.chi) + sp.diff(chi_d, sym.y) * sym.v_g * sp.sin(sym.chi)
    switched = sat(chi_tilde / law.param_symbol("eps")) if law.switching == "sat" else sp.sign(chi_tilde)
    return rate - chi_d_rate + gain * switched


def reaching_field_proof(derivation: Derivation, model: Model, command: sp.Expr | None = None) -> dict[str, Any]:
    """The symbolic proof of dχ̃/dt = −η·switch(χ̃/ε) along the closed-loop vector field (JSON-ready; ``command``: see :func:`field_residual`).

    Parameters
    ----------
    derivation
        A sliding-mode law derived on an explicit path y = f(x).
    model
        Airspeed, wind and turn limits; with a turn limit the proof is not attempted (where the limit
        binds, (18) does not hold).
    command
        An expression to use instead of the program's χ_c, or None.

    Returns
    -------
    dict
        ``method`` and ``status``: ``certified`` with the ``scope``, else ``undecided`` or
        ``not_attempted`` with a ``reason``.

    Examples
    --------
    >>> from acvf_design.analysis.verify.symbolic import reaching_field_proof
    >>> from acvf_design.laws.derive import derive
    >>> from acvf_design.sim.model import Model
    >>> derivation = derive("10*sin(0.05*x)")
    >>> reaching_field_proof(derivation, Model())["status"]
    'certified'
    >>> reaching_field_proof(derivation, Model(a_max=3.0))["status"]
    'not_attempted'
    """
    law = derivation.law
    assert isinstance(law, SlidingModeLaw)
    out: dict[str, Any] = {
        "method": "symbolic (SymPy): d/dt wrap(chi - chi_d(x, y)) = chi_dot - grad(chi_d).(v_g cos chi, v_g sin chi), "
        "chi_dot the model's course rate for the law's chi_c; the residual + eta switch(chi~/eps) reduced to 0 on each side e = +-epsilon",
    }
    if turn_limited(model):
        return {
            **out,
            "status": STATUS_NOT_ATTEMPTED,
            "reason": "the model limits the turn (a_max or bank_limit): where it binds, (18) does not hold",
        }
    residual = field_residual(derivation, model, command)
    if _too_large(residual):
        return {**out, "status": STATUS_NOT_ATTEMPTED, "reason": f"the expression has more than {SYMBOLIC_BUDGET_OPS} operations"}
    k = law.param_symbol("k")
    for sign in (1, -1):
        side = sp.expand(sp.expand_trig(sp.expand(_on_side(residual, derivation, sign))))
        side = side.subs(sp.exp(-EPS_POS * k), 1 / (1 + _W)).subs(sp.exp(EPS_POS * k), 1 + _W)
        reduced = sp.cancel(sp.together(sp.powsimp(sp.powdenest(side))))
        if reduced != 0:
            return {**out, "status": STATUS_UNDECIDED, "reason": f"for e {'>' if sign > 0 else '<'} 0 the residual did not reduce to 0"}
    return {**out, "status": STATUS_CERTIFIED, "scope": REACHING_SCOPE}


__all__ = [
    "E_BOX",
    "SYMBOLIC_BUDGET_OPS",
    "IntervalCertificate",
    "ManifoldCertificate",
    "composite_expression",
    "field_residual",
    "interval_at",
    "manifold_expression",
    "manifold_sign_proof",
    "param_symbols",
    "reaching_field_proof",
    "reaching_identity",
    "require_explicit",
    "switch",
]
