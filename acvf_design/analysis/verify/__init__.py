"""Stability verification: Lyapunov-derivative sampling, counterexample refinement, interval certificates.

Three claims are checked on a box — over (position along the path x, error e, course chi) for an
explicit path y = f(x), over (x, y) and (x, y, chi) for an implicit or parametric curve:

1. **Proposition 1** — V̇₁ < 0 on the sliding manifold χ = χ_d (:class:`~.checks.ManifoldCheck`);
   on explicit paths *proven* symbolically for every x and e ≠ 0 where SymPy reduces it
   (:func:`~.proofs.manifold_sign_proof`), else certified with interval branch-and-bound on
   ``|e| >= e_min`` over the box (:class:`~.symbolic.IntervalCertificate`); the verdict names which.
2. **Reaching condition (18)** — dχ̃/dt = −η·switch(χ̃/ε), proven by differentiating χ̃ along the
   closed-loop vector field (:func:`~.proofs.reaching_field_proof`) and sampled (:class:`~.checks.ReachingCheck`).
3. **Theorem 1** — the composite V = V₁ + μχ̃²/2 and its V̇ over the whole box (:class:`~.checks.CompositeCheck`);
   on explicit paths the worst samples are refined with IPOPT to a counterexample checked in interval
   arithmetic (:class:`~.refine.CounterexampleSearch`), the run from the counterexample is flown and the
   bound that holds for every μ is evaluated (:mod:`~.theorem1`); no sublevel set is certified
   (:class:`~.region.RegionCheck` only estimates one). What is proven instead is the cascade
   (:func:`~.cascade.cascade_section`); Monte Carlo starts are flown.

Modules: :mod:`~.common` (tolerance, statuses, trackers, provenance), :mod:`~.evaluate` (the closed
loop on samples), :mod:`~.checks`, :mod:`~.symbolic`, :mod:`~.refine`, :mod:`~.region`,
:mod:`~.cascade`, :mod:`~.proofs`, :mod:`~.theorem1`, :mod:`~.explicit` with :mod:`~.result`, :mod:`~.guards` and :mod:`~.curves` with
:mod:`~.curve_result`, and :mod:`~.api` (:func:`verify`, which parses text once and dispatches).
"""

from acvf_design.analysis.boxes import BOX_MARGIN_FRACTION, BOX_MARGIN_M, Box, CurveBox
from acvf_design.analysis.verify.api import verify
from acvf_design.analysis.verify.cascade import local_mu_threshold
from acvf_design.analysis.verify.common import (
    MAX_SAMPLES,
    STATUS_CERTIFIED,
    STATUS_COUNTEREXAMPLE,
    STATUS_NO_VIOLATION,
    STATUS_NOT_ATTEMPTED,
    STATUS_UNDECIDED,
    STATUSES,
    TOLERANCE,
    VERIFIED_LAWS,
    Status,
    sampled_status,
    versions,
    violation_mask,
)
from acvf_design.analysis.verify.curve_result import CurveVerificationResult
from acvf_design.analysis.verify.curves import CURVE_CHUNK, DEFAULT_CURVE_SAMPLES, verify_curve
from acvf_design.analysis.verify.explicit import DEFAULT_CHUNK, DEFAULT_SAMPLES, verify_path
from acvf_design.analysis.verify.guards import MEDIAL_TOLERANCE_M, medial_axis_mask
from acvf_design.analysis.verify.refine import LEVEL_RATE, MAX_REFINED
from acvf_design.analysis.verify.result import VerificationResult
from acvf_design.analysis.verify.symbolic import (
    DEFAULT_E_MIN,
    E_BOX,
    certify_manifold,
    composite_expression,
    interval_at,
    manifold_expression,
)

__all__ = [
    "BOX_MARGIN_FRACTION",
    "BOX_MARGIN_M",
    "CURVE_CHUNK",
    "DEFAULT_CHUNK",
    "DEFAULT_CURVE_SAMPLES",
    "DEFAULT_E_MIN",
    "DEFAULT_SAMPLES",
    "E_BOX",
    "LEVEL_RATE",
    "MAX_REFINED",
    "MEDIAL_TOLERANCE_M",
    "MAX_SAMPLES",
    "STATUSES",
    "STATUS_CERTIFIED",
    "STATUS_COUNTEREXAMPLE",
    "STATUS_NOT_ATTEMPTED",
    "STATUS_NO_VIOLATION",
    "STATUS_UNDECIDED",
    "VERIFIED_LAWS",
    "Status",
    "TOLERANCE",
    "Box",
    "CurveBox",
    "CurveVerificationResult",
    "VerificationResult",
    "certify_manifold",
    "composite_expression",
    "interval_at",
    "local_mu_threshold",
    "manifold_expression",
    "medial_axis_mask",
    "sampled_status",
    "verify",
    "verify_curve",
    "verify_path",
    "versions",
    "violation_mask",
]
