"""The closed loop of an explicit path as SymPy expressions in (x, e, chi): identities, enclosures and the interval certificate.

The expressions are the derivation's analysis outputs with ``y = f(x) - e_box`` (so the error is a
coordinate of the box) and the ground speed from the wind triangle; they are walked node by node by
:mod:`acvf_design.analysis.interval` for rigorous enclosures, never printed or re-parsed.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import sympy as sp

from acvf_design import symbols as S
from acvf_design.analysis.boxes import Box
from acvf_design.analysis.branch_and_bound import PROOF_CERTIFIED, PROOF_REFUTED, prove_negative
from acvf_design.analysis.interval import METHOD as INTERVAL_METHOD
from acvf_design.analysis.interval import IntervalDomainError, IntervalUnsupported, interval, interval_eval, lower, upper
from acvf_design.analysis.verify.common import STATUS_CERTIFIED, STATUS_COUNTEREXAMPLE, STATUS_NOT_ATTEMPTED, STATUS_UNDECIDED
from acvf_design.analysis.verify.evaluate import rate_correction, require_static_model, turn_limited
from acvf_design.errors import ParameterError
from acvf_design.laws import SlidingModeLaw
from acvf_design.laws.base import sat
from acvf_design.laws.derive import MU, Derivation
from acvf_design.sim.closed_loop import SymbolicNamespace
from acvf_design.sim.model import Model, ground_speed

#: The error e as a coordinate of the box (``y = f(x) - e_box``).
E_BOX = sp.Symbol("e_box", real=True)
#: Default smallest |e| (m) of the certified manifold region (V̇₁ = 0 at e = 0).
DEFAULT_E_MIN = 0.01


def require_explicit(derivation: Derivation) -> None:
    """Raise :class:`ParameterError` unless the derivation is on an explicit path y = f(x)."""
    if derivation.spec.is_curve:
        raise ParameterError(f"verification samples explicit paths y = f(x); '{derivation.spec.text}' is {derivation.spec.kind}")


def _on_box(expr: sp.Expr, derivation: Derivation) -> sp.Expr:
    """``expr`` with y = f(x) - e_box (so e becomes a coordinate of the box)."""
    return expr.xreplace({S.y: derivation.spec.expr - E_BOX})


def switch(law: SlidingModeLaw, z: Any, xp: Any = np) -> Any:
    """The law's switching function of ``z``: ``sat`` (clip to [-1, 1]) or ``sign``, in NumPy or SymPy (``xp``)."""
    if law.switching == "sat":
        return sat(z) if xp is sp else np.clip(z, -1.0, 1.0)
    return sp.sign(z) if xp is sp else np.sign(z)


def reaching_identity(derivation: Derivation) -> bool:
    """True when the generated closed loop reduces symbolically to dχ̃/dt = −η·switch(χ̃/ε)."""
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
    """V̇₁ on χ = χ_d as an expression in x, ``e_box`` and the gains, with v_g the ground speed along χ_d."""
    require_explicit(derivation)
    wind_x, wind_y = model.wind
    chi_d = _on_box(derivation.program.expression("chi_d"), derivation)
    v_g = ground_speed(chi_d, sp.Float(model.airspeed), sp.Float(wind_x), sp.Float(wind_y), xp=sp)
    expr = _on_box(derivation.analysis.expression("v1dot_manifold"), derivation)
    return expr.xreplace({S.v_g: v_g, S.chi: chi_d})


def composite_expression(derivation: Derivation, model: Model) -> sp.Expr:
    """The composite V̇ as an expression in x, ``e_box``, chi and the gains (μ included).

    With a turn limit in the model (``a_max``, ``bank_limit``) the realised course rate's difference
    from the commanded one is added (:func:`~acvf_design.analysis.verify.evaluate.rate_correction`).
    """
    require_explicit(derivation)
    require_static_model(model)
    wind_x, wind_y = model.wind
    v_g = ground_speed(S.chi, sp.Float(model.airspeed), sp.Float(wind_x), sp.Float(wind_y), xp=sp)
    vdot = derivation.analysis.expression("vdot")
    if turn_limited(model):
        law = derivation.law
        assert isinstance(law, SlidingModeLaw)
        chi_c = derivation.program.expression("chi_c")
        delta = rate_correction(model, S.chi, chi_c, law.param_symbol("alpha"), S.v_g, SymbolicNamespace)
        vdot = vdot + MU.symbol * derivation.analysis.expression("chi_tilde") * delta
    return _on_box(vdot, derivation).xreplace({S.v_g: v_g})


def param_symbols(derivation: Derivation, params: Mapping[str, float]) -> dict[sp.Symbol, float]:
    """The analysis program's parameter symbols with their values."""
    return {p.symbol: params[p.name] for p in derivation.analysis.params}


def interval_at(expr: sp.Expr, constants: Mapping[sp.Symbol, float], x: float, e: float, chi: float) -> tuple[float, float] | None:
    """Rigorous enclosure ``(lo, hi)`` of ``expr`` at one point, or None where it cannot be enclosed."""
    env = {sym: interval(value) for sym, value in constants.items()}
    env.update({S.x: interval(x), E_BOX: interval(e), S.chi: interval(chi)})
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
        ``not_attempted`` (:class:`~acvf_design.analysis.verify.common.Status` values; ``reason`` says why).
    e_min
        Smallest |e| (m) of the certified region.
    boxes
        Interval evaluations spent over all regions.
    regions
        One JSON-ready proof record per region of e (its x and e ranges and the proof's statistics).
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
        """JSON-ready form."""
        return {
            "e_min": self.e_min,
            "method": self.METHOD,
            "regions": self.regions,
            "status": self.status,
            "reason": self.reason,
            "boxes": self.boxes,
        }


class IntervalCertificate:
    """The interval branch-and-bound check of Proposition 1: V̇₁ < 0 on χ = χ_d for x in the box and ``|e| >= e_min``."""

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
                proof = prove_negative(expr, [S.x, E_BOX], [box.x, e_range], constants, max_boxes=self.max_boxes)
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


__all__ = [
    "DEFAULT_E_MIN",
    "E_BOX",
    "IntervalCertificate",
    "ManifoldCertificate",
    "certify_manifold",
    "composite_expression",
    "interval_at",
    "manifold_expression",
    "param_symbols",
    "reaching_identity",
    "require_explicit",
    "switch",
]
