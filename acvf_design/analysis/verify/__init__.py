"""Stability verification: Lyapunov-derivative sampling, counterexample refinement, interval certificates.

Three claims are checked on a box — over (position along the path x, error e, course chi) for an
explicit path y = f(x), over (x, y) and (x, y, chi) for an implicit or parametric curve:

1. **Proposition 1** — V̇₁ < 0 on the sliding manifold χ = χ_d (:class:`~.checks.ManifoldCheck`);
   on explicit paths also *certified* with interval branch-and-bound on ``|e| >= e_min``
   (:class:`~.symbolic.IntervalCertificate`).
2. **Reaching condition (18)** — dχ̃/dt = −η·switch(χ̃/ε), symbolically and sampled (:class:`~.checks.ReachingCheck`).
3. **Theorem 1** — the composite V = V₁ + μχ̃²/2 and its V̇ over the whole box (:class:`~.checks.CompositeCheck`);
   on explicit paths the worst samples are refined with IPOPT to a counterexample checked in interval
   arithmetic (:class:`~.refine.CounterexampleSearch`), the largest violation-free level set is estimated
   (:class:`~.region.RegionCheck`) and Monte Carlo starts are flown.

Modules: :mod:`~.common` (tolerance, statuses, trackers, provenance), :mod:`~.evaluate` (the closed
loop on samples), :mod:`~.checks`, :mod:`~.symbolic`, :mod:`~.refine`, :mod:`~.region`,
:mod:`~.cascade`, :mod:`~.explicit` with :mod:`~.result`, :mod:`~.guards` and :mod:`~.curves` with
:mod:`~.curve_result`, and :mod:`~.api` (:func:`verify`, which parses text once and dispatches).
"""

from acvf_design.analysis.boxes import BOX_MARGIN_FRACTION, BOX_MARGIN_M, Box, CurveBox
from acvf_design.analysis.verify.api import verify
from acvf_design.analysis.verify.cascade import local_mu_threshold
from acvf_design.analysis.verify.common import (
    STATUS_CERTIFIED,
    STATUS_COUNTEREXAMPLE,
    TOLERANCE,
    status_empirical,
    status_outside_guards,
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
    "STATUS_CERTIFIED",
    "STATUS_COUNTEREXAMPLE",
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
    "status_empirical",
    "status_outside_guards",
    "verify",
    "verify_curve",
    "verify_path",
    "versions",
    "violation_mask",
]
