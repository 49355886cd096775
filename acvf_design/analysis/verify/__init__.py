"""Stability verification: Lyapunov-derivative sampling, counterexample refinement, interval certificates.

Three claims are checked on a box — over (position along the path x, error e, course chi) for an
explicit path y = f(x), over (x, y) and (x, y, chi) for an implicit or parametric curve:

1. **Proposition 1** — V̇₁ < 0 on the sliding manifold χ = χ_d (:class:`~.checks.ManifoldCheck`);
   on explicit paths *proven* symbolically for every x and e ≠ 0 where SymPy reduces it
   (:func:`~.symbolic.manifold_sign_proof`), else certified with interval branch-and-bound on
   ``|e| >= e_min`` over the box (:class:`~.symbolic.IntervalCertificate`); the verdict names which.
2. **Reaching condition (18)** — dχ̃/dt = −η·switch(χ̃/ε), proven by differentiating χ̃ along the
   closed-loop vector field (:func:`~.symbolic.reaching_field_proof`) and sampled (:class:`~.checks.ReachingCheck`).
3. **Theorem 1** — the composite V = V₁ + μχ̃²/2 and its V̇ over the whole box (:class:`~.checks.CompositeCheck`);
   on explicit paths the worst samples are refined with IPOPT to a counterexample checked in interval
   arithmetic (:class:`~.counterexample.CounterexampleSearch`), the run from the counterexample is flown and
   the bound that holds for every μ is evaluated; no sublevel set is certified (:class:`~.region.RegionCheck`
   only estimates one). What is proven instead is the cascade (:func:`~.cascade.cascade_section`); Monte
   Carlo starts are flown.

:func:`verify` takes its settings as one :class:`VerifyOptions` and returns one :class:`VerificationResult`
with a typed result per claim (:class:`ManifoldClaim`, :class:`ReachingClaim`, :class:`CompositeClaim`,
:class:`CascadeClaim`, :class:`RegionEstimate`, :class:`~acvf_design.analysis.montecarlo.MonteCarloResult`).

Modules: :mod:`~.options` (the settings, limits and input checks), :mod:`~.violations` (the tolerance and
the statuses), :mod:`~.evaluate` (the closed loop on samples), :mod:`~.checks` (the sampled checks and their
trackers), :mod:`~.symbolic` (expressions, symbolic proofs, the interval certificate),
:mod:`~.counterexample` (Theorem 1's counterexample: search, the bound for every μ, the run from it),
:mod:`~.region`, :mod:`~.cascade`, :mod:`~.claims` (the result types, summary and verdict),
:mod:`~.explicit` (the run on y = f(x)), :mod:`~.planar` (the run on curves, with the guard regions) and
:mod:`~.api` (:func:`verify`, which parses text once and dispatches).
"""

from acvf_design.analysis.boxes import Box, CurveBox
from acvf_design.analysis.verify.api import verify
from acvf_design.analysis.verify.claims import (
    CascadeClaim,
    CompositeClaim,
    GuardRegions,
    ManifoldClaim,
    NormalisedErrorClaim,
    Problem,
    ReachingClaim,
    Sampling,
    VerificationResult,
)
from acvf_design.analysis.verify.counterexample import AnyMuBound, CounterexampleRun
from acvf_design.analysis.verify.options import DEFAULT_SAMPLES, MAX_SAMPLES, VERIFIED_LAWS, VerifyOptions, require_verified_law
from acvf_design.analysis.verify.planar import medial_axis_mask
from acvf_design.analysis.verify.region import RegionEstimate
from acvf_design.analysis.verify.symbolic import E_BOX, composite_expression, manifold_expression
from acvf_design.analysis.verify.violations import (
    STATUS_CERTIFIED,
    STATUS_COUNTEREXAMPLE,
    STATUS_NO_VIOLATION,
    STATUS_NOT_ATTEMPTED,
    STATUS_UNDECIDED,
    STATUSES,
    TOLERANCE,
    Status,
)

__all__ = [
    "DEFAULT_SAMPLES",
    "E_BOX",
    "MAX_SAMPLES",
    "STATUSES",
    "STATUS_CERTIFIED",
    "STATUS_COUNTEREXAMPLE",
    "STATUS_NOT_ATTEMPTED",
    "STATUS_NO_VIOLATION",
    "STATUS_UNDECIDED",
    "TOLERANCE",
    "VERIFIED_LAWS",
    "AnyMuBound",
    "Box",
    "CascadeClaim",
    "CompositeClaim",
    "CounterexampleRun",
    "CurveBox",
    "GuardRegions",
    "ManifoldClaim",
    "NormalisedErrorClaim",
    "Problem",
    "ReachingClaim",
    "RegionEstimate",
    "Sampling",
    "Status",
    "VerificationResult",
    "VerifyOptions",
    "composite_expression",
    "manifold_expression",
    "medial_axis_mask",
    "require_verified_law",
    "verify",
]
