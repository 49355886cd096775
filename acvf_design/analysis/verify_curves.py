"""Stability verification on implicit and parametric curves: V₁ sampled over (x, y), named guard regions excluded.

The explicit-path verification (:mod:`acvf_design.analysis.verify`) samples a box in (x, e, χ) with
``y = f(x) - e``; a curve has no such chart, so here the box is over the plane, (x, y) for the
manifold check and (x, y, χ) for the composite one. Every quantity comes from the derivation's analysis
program (:attr:`acvf_design.laws.derive.Derivation.analysis`), as for explicit paths.

**Which V₁** (``shared/GENERAL_CURVES.md`` §1–2, :func:`acvf_design.laws.derive.lyapunov_v1`):

- implicit curves with the normalised error ``e = s phi/|grad phi|``: ``V₁ = phi²/2``, with
  ``d/dt(phi²/2) = phi grad(phi)·v = -|phi| |grad phi| v_g (1 - exp(-k|e|)) < 0`` on the manifold
  ``chi = chi_d`` wherever ``phi != 0`` and ``grad phi != 0`` ("Proposition 1, generalised"). The normalised
  ``e²/2`` is sampled beside it, to show where it is *not* a Lyapunov function (near a saddle of phi
  its rate has the curvature term ``-e v_g grad(phi)ᵀ H c/|grad phi|²`` and can be positive);
- parametric curves (closest point): ``V₁ = e²/2`` with ``e_dot = v_g sin(chi_t - chi)``.

**Excluded, and named** (never silently): the guard regions where the generated law holds course —
for implicit curves the discs around each critical point of phi and the gradient floor (the program's
``guard`` output); for parametric curves the evolute band ``1 - kappa e < delta`` (the program's
``evolute`` output) and the medial axis, where the closest point is not unique (a second local minimum of
the distance within :data:`MEDIAL_TOLERANCE_M` of the first, found on the curve's 4000 trace samples). Points
on the curve itself (``e = 0``, where V̇₁ = 0) are counted, not violations.

**Placement of the projection state.** For a parametric curve the program's ``w_prev`` input is the
true closest parameter of each sample (:func:`acvf_design.geometry.parametric.project_points`), so the program's
warm branch starts at the global closest point; its ``w_star`` is then checked against it.

Statuses are empirical: ``"no violation in N samples (outside the guard regions)"`` or
``"counterexample found"``; nothing here is a proof.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from acvf_design.analysis.boxes import check_sides, parse_box_text
from acvf_design.errors import ParameterError
from acvf_design.laws import Law, SlidingModeLaw
from acvf_design.laws.derive import Derivation, derive
from acvf_design.paths.language import PathSpec, parse_path
from acvf_design.sim.model import Model, ground_speed

#: A rate counts as a violation where it exceeds this fraction of the size of its terms.
TOLERANCE = 1e-10
#: Default number of samples of each check.
DEFAULT_CURVE_SAMPLES = 2**14
#: Samples evaluated at once.
CURVE_CHUNK = 2**13
#: The closest point is not unique (medial axis) where a second local minimum of the distance is within this of the first (m).
MEDIAL_TOLERANCE_M = 0.05
#: Margin (m, and fraction of the curve's size) the default box adds around the traced curve.
BOX_MARGIN_M, BOX_MARGIN_FRACTION = 20.0, 0.25

STATUS_COUNTEREXAMPLE = "counterexample found"


def status_outside_guards(n: int) -> str:
    """The status of a check with no violation among ``n`` samples outside the guard regions."""
    return f"no violation in {n} samples (outside the guard regions)"


@dataclass(frozen=True)
class CurveBox:
    """The sampled region for a curve: ranges of x and y (m) and of the course chi (rad)."""

    x: tuple[float, float]
    y: tuple[float, float]
    chi: tuple[float, float] = (-math.pi, math.pi)

    def __post_init__(self) -> None:
        check_sides(self, ("x", "y", "chi"))

    @classmethod
    def from_text(cls, text: str) -> CurveBox:
        """``"XMIN,XMAX,YMIN,YMAX"`` or ``"XMIN,XMAX,YMIN,YMAX,CHIMIN_DEG,CHIMAX_DEG"`` (degrees)."""
        return cls(*parse_box_text(text, "--box on a curve needs XMIN,XMAX,YMIN,YMAX[,CHIMIN_DEG,CHIMAX_DEG] (finite numbers)"))

    @classmethod
    def around(cls, spec: PathSpec) -> CurveBox:
        """The traced curve's bounding box grown by ``max(BOX_MARGIN_M, BOX_MARGIN_FRACTION × size)`` on every side."""
        pts = spec.meta["trace"].points
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        margin = max(BOX_MARGIN_M, BOX_MARGIN_FRACTION * float(np.max(hi - lo)))
        return cls((float(lo[0] - margin), float(hi[0] + margin)), (float(lo[1] - margin), float(hi[1] + margin)))

    @property
    def full_circle(self) -> bool:
        """True when chi covers every course."""
        return self.chi[1] - self.chi[0] >= 2 * math.pi - 1e-12

    def to_dict(self) -> dict[str, list[float]]:
        """JSON-ready form (chi in radians and degrees)."""
        return {"x": list(self.x), "y": list(self.y), "chi": list(self.chi), "chi_deg": [math.degrees(c) for c in self.chi]}


def medial_axis_mask(spec: PathSpec, x: np.ndarray, y: np.ndarray, tolerance: float = MEDIAL_TOLERANCE_M) -> np.ndarray:
    """True where the closest point of a parametric curve is not unique (to ``tolerance`` m): the medial axis.

    On the 4000 trace samples the distance from each point has local minima along the curve; the point is
    on the medial axis when the second smallest of them is within ``tolerance`` of the smallest (local
    minima next to the smallest one, within a hundredth of the samples, are the same one).
    """
    trace = spec.meta["trace"]
    pts = trace.points
    m = len(pts)
    closed = bool(trace.closed)
    out = np.zeros(np.shape(x), dtype=bool).ravel()
    xs, ys = np.ravel(x), np.ravel(y)
    near = max(2, m // 100)
    for start in range(0, xs.size, 256):
        sl = slice(start, start + 256)
        d = np.hypot(pts[None, :, 0] - xs[sl, None], pts[None, :, 1] - ys[sl, None])
        if closed:
            prev, nxt = np.roll(d, 1, axis=1), np.roll(d, -1, axis=1)
        else:
            prev = np.concatenate([np.full((d.shape[0], 1), np.inf), d[:, :-1]], axis=1)
            nxt = np.concatenate([d[:, 1:], np.full((d.shape[0], 1), np.inf)], axis=1)
        local = (d <= prev) & (d <= nxt)
        best = np.argmin(d, axis=1)
        j = np.arange(m)[None, :]
        gap = np.abs(j - best[:, None])
        if closed:
            gap = np.minimum(gap, m - gap)
        others = np.where(local & (gap > near), d, np.inf)
        second = np.min(others, axis=1)
        out[sl] = second - d[np.arange(d.shape[0]), best] <= tolerance
    return out.reshape(np.shape(x))


class _CurveEvaluator:
    """The analysis program on arrays of (x, y, chi), with the ground speed from the wind triangle."""

    def __init__(self, derivation: Derivation, params: Mapping[str, float], model: Model) -> None:
        from acvf_design.codegen.numpy_backend import load_program

        self.derivation = derivation
        self.spec = derivation.spec
        self.params = dict(params)
        self.model = model
        self.analysis = load_program(derivation.analysis)
        self.parametric = self.spec.kind == "parametric"

    def ground_speed(self, chi: np.ndarray) -> np.ndarray:
        wx, wy = self.model.wind
        return ground_speed(chi, self.model.airspeed, wx, wy)

    def __call__(self, x: np.ndarray, y: np.ndarray, chi: np.ndarray, w: np.ndarray | None = None) -> dict[str, np.ndarray]:
        state = (w,) if self.parametric else ()
        with np.errstate(all="ignore"):
            out = self.analysis(x, y, chi, self.ground_speed(chi), *state, **self.params)
        return {key: np.broadcast_to(np.asarray(value, dtype=float), x.shape) for key, value in out.items()}

    def projection(self, x: np.ndarray, y: np.ndarray) -> np.ndarray | None:
        if not self.parametric:
            return None
        from acvf_design.geometry.parametric import project_points

        return project_points(self.spec, x, y)


def _sobol(dims: int, n: int, chunk: int, lo: np.ndarray, hi: np.ndarray, seed: int) -> Iterator[np.ndarray]:
    from scipy.stats import qmc

    sampler = qmc.Sobol(d=dims, scramble=True, seed=seed)
    done = 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        while done < n:
            m = min(chunk, n - done)
            yield lo + sampler.random(m) * (hi - lo)
            done += m


class _Extent:
    """Count, worst value and bounding box of the points of a set."""

    def __init__(self) -> None:
        self.count = 0
        self.lo = np.full(2, np.inf)
        self.hi = np.full(2, -np.inf)
        self.worst = -math.inf
        self.worst_point: list[float] | None = None

    def update(self, mask: np.ndarray, x: np.ndarray, y: np.ndarray, value: np.ndarray | None = None) -> None:
        if not np.any(mask):
            return
        self.count += int(np.count_nonzero(mask))
        self.lo = np.minimum(self.lo, [np.min(x[mask]), np.min(y[mask])])
        self.hi = np.maximum(self.hi, [np.max(x[mask]), np.max(y[mask])])
        if value is not None:
            i = int(np.argmax(np.where(mask, value, -np.inf)))
            if value[i] > self.worst:
                self.worst, self.worst_point = float(value[i]), [float(x[i]), float(y[i])]

    def to_dict(self) -> dict[str, Any]:
        if not self.count:
            return {"samples": 0, "x_range": None, "y_range": None}
        out: dict[str, Any] = {
            "samples": self.count,
            "x_range": [float(self.lo[0]), float(self.hi[0])],
            "y_range": [float(self.lo[1]), float(self.hi[1])],
        }
        if self.worst_point is not None:
            out.update(max_value=self.worst, at={"x": self.worst_point[0], "y": self.worst_point[1]})
        return out


@dataclass
class CurveVerificationResult:
    """What :func:`verify_curve` found, serialisable to JSON (:meth:`to_dict`)."""

    problem: dict[str, Any]
    sampling: dict[str, Any]
    manifold: dict[str, Any]
    manifold_e2: dict[str, Any] | None
    composite: dict[str, Any]
    reaching: dict[str, Any]
    guards: dict[str, Any]
    status: str
    verdict: str
    timing: dict[str, float]
    versions: dict[str, str] = field(default_factory=dict)
    #: Up to ``keep_points`` sample points (n, 2) of each kind: ``"v1_violations"``, ``"e2_violations"``, ``"excluded"``.
    points: dict[str, np.ndarray] = field(default_factory=dict, repr=False)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (no NaN: missing values are None)."""
        from acvf_design.analysis.verify import _clean

        return _clean(
            {
                "status": self.status,
                "verdict": self.verdict,
                "problem": self.problem,
                "sampling": self.sampling,
                "manifold": self.manifold,
                "manifold_e2": self.manifold_e2,
                "composite": self.composite,
                "reaching": self.reaching,
                "guards": self.guards,
                "timing_s": self.timing,
                "versions": self.versions,
            }
        )

    def summary(self) -> str:
        """A few lines for people."""
        p, m, c = self.problem, self.manifold, self.composite
        lines = [
            f"verify {p['law']} on {p['path']} ({p['kind']}, {'s' if p['kind'] == 'implicit' else 'd'} = {p['direction']:+d}): "
            f"k = {p['params'].get('k')}, eta = {p['params'].get('eta')}, eps = {p['params'].get('eps')}, mu = {p['params']['mu']}, "
            f"v_a = {p['airspeed']:g} m/s, wind {p['wind_speed']:g} m/s toward {p['wind_direction_deg']:g} deg",
            f"  box: x {p['box']['x']}, y {p['box']['y']}, chi {[round(v, 3) for v in p['box']['chi_deg']]} deg; "
            f"{self.sampling['samples']} Sobol samples per check (seed {self.sampling['seed']})",
            f"  Proposition 1 (V1 = {m['lyapunov_function']} on chi = chi_d): {m['status']}; max V1dot = {m['max_vdot']:.6g} "
            f"over {m['samples_checked']} samples outside the guard regions",
        ]
        if self.manifold_e2 is not None:
            e2 = self.manifold_e2
            lines.append(
                f"  e^2/2 (normalised e) on chi = chi_d: {e2['status']}; {e2['violations']} violations"
                + (f" within x {e2['violation_region']['x_range']}, y {e2['violation_region']['y_range']}" if e2["violations"] else "")
            )
        lines.append(f"  composite V = V1 + mu chi~^2/2 over (x, y, chi): {c['status']}; max Vdot = {c['max_vdot']:.6g}")
        lines.append(f"  reaching: {self.reaching['status']}")
        for region in self.guards["regions"]:
            lines.append(f"  excluded: {region['name']}: {region['manifold_samples']} + {region['composite_samples']} samples")
        lines += ["", self.verdict]
        return "\n".join(lines)


def _resolve(path: PathSpec | str | Derivation, law: Law | str, direction: str | int | None) -> Derivation:
    if isinstance(path, Derivation):
        derivation = path
    else:
        spec = parse_path(path, direction=direction) if isinstance(path, str) else path
        derivation = derive(spec, law)
    if derivation.spec.kind not in ("implicit", "parametric"):
        raise ParameterError(f"verify_curve takes implicit and parametric curves; '{derivation.spec.text}' is {derivation.spec.kind}")
    if not isinstance(derivation.law, SlidingModeLaw):
        raise ParameterError(
            f"law {derivation.law.name!r} is not a vector-field sliding-mode law; verification needs its manifold and V (e.g. --law proposed)"
        )
    return derivation


def _guard_regions(derivation: Derivation) -> list[dict[str, Any]]:
    """The named guard regions of the curve (what the checks exclude)."""
    spec = derivation.spec
    if spec.kind == "implicit":
        geom = derivation.geometry
        regions = [
            {
                "name": f"guard disc r = {p.guard_radius_m:g} m around the {p.kind} of phi at ({p.x:g}, {p.y:g})",
                "x": p.x,
                "y": p.y,
                "radius_m": p.guard_radius_m,
            }
            for p in geom.critical.points  # type: ignore[attr-defined]
            if p.guard_radius_m > 0
        ]
        regions.append({"name": "gradient floor (|grad phi| below 1e-3 of its minimum on the curve, or not finite)"})
        return regions
    return [
        {"name": "evolute band (1 - kappa e < delta = 0.05 at the closest point: the projection is singular, the law holds course)"},
        {"name": f"medial axis (closest point not unique to {MEDIAL_TOLERANCE_M:g} m)"},
    ]


def _classify(derivation: Derivation, out: Mapping[str, np.ndarray], x: np.ndarray, y: np.ndarray) -> list[np.ndarray]:
    """One mask per named guard region (in :func:`_guard_regions` order)."""
    spec = derivation.spec
    guard = np.asarray(out["guard"]) > 0.5
    if spec.kind == "implicit":
        masks = []
        claimed = np.zeros_like(guard)
        for p in derivation.geometry.critical.points:  # type: ignore[attr-defined]
            if p.guard_radius_m > 0:
                disc = guard & (np.hypot(x - p.x, y - p.y) < p.guard_radius_m)
                masks.append(disc)
                claimed |= disc
        masks.append(guard & ~claimed)
        return masks
    return [guard, medial_axis_mask(spec, x, y) & ~guard]


def verify_curve(
    path: PathSpec | str | Derivation,
    law: Law | str = "proposed",
    params: Mapping[str, float] | None = None,
    model: Model | None = None,
    box: CurveBox | None = None,
    *,
    direction: str | int | None = None,
    samples: int = DEFAULT_CURVE_SAMPLES,
    seed: int = 0,
    chunk: int = CURVE_CHUNK,
    progress: bool = False,
    keep_points: int = 0,
) -> CurveVerificationResult:
    """Sample Proposition 1's V₁ (``phi²/2`` or ``e²/2``), the composite V̇ and the reaching condition on a curve.

    Parameters
    ----------
    path
        An implicit or parametric curve (text, :class:`PathSpec` or :class:`Derivation`).
    law
        A sliding-mode law (``"proposed"`` or ``"proposed-sign"``).
    params
        Law parameters and ``mu``.
    model
        Airspeed and wind (default 10 m/s, 5 m/s toward 30°).
    box
        The (x, y, chi) box (default :meth:`CurveBox.around` the traced curve, every course).
    direction
        ``"ccw"``/``"cw"`` when ``path`` is text.
    samples
        Sobol samples of the (x, y) manifold check and, separately, of the (x, y, chi) composite check.
    keep_points
        Keep up to this many manifold sample points of each kind (violations of V₁, of the normalised
        e²/2, excluded ones) in :attr:`CurveVerificationResult.points`, for figures.

    Raises
    ------
    ParameterError
        For an explicit path, a law without a manifold, bad gains or sample counts.
    """
    from acvf_design.analysis.verify import versions

    started = time.perf_counter()
    derivation = _resolve(path, law, direction)
    spec = derivation.spec
    sm_law = derivation.law
    assert isinstance(sm_law, SlidingModeLaw)
    model = model or Model()
    box = box or CurveBox.around(spec)
    resolved = derivation.analysis.resolve(params or {})
    if int(samples) != samples or samples < 1:
        raise ParameterError(f"samples must be a positive whole number, got {samples!r}")
    if int(chunk) != chunk or chunk < 1:
        raise ParameterError(f"chunk must be a positive whole number, got {chunk!r}")
    samples, chunk = int(samples), int(chunk)
    mu, gain, eps = resolved["mu"], resolved[sm_law.gain_name], resolved.get("eps")
    ev = _CurveEvaluator(derivation, resolved, model)
    v1_name = derivation.lyapunov_function
    regions = _guard_regions(derivation)
    bar = _bar(2 * samples, progress)

    # ---- manifold: V1 and e^2/2 on chi = chi_d over (x, y) -------------------------------------
    t_manifold = time.perf_counter()
    lo, hi = np.array([box.x[0], box.y[0]]), np.array([box.x[1], box.y[1]])
    region_manifold = [0] * len(regions)
    v1_violations, e2_violations, checked, on_curve = _Extent(), _Extent(), 0, 0
    v1_max, e2_max, v1_arg = -math.inf, -math.inf, None
    projection_gap = 0.0
    kept: dict[str, list[np.ndarray]] = {"v1_violations": [], "e2_violations": [], "excluded": []}
    for points in _sobol(2, samples, chunk, lo, hi, seed):
        x, y = points[:, 0], points[:, 1]
        w = ev.projection(x, y)
        first = ev(x, y, np.zeros_like(x), w)
        chi_d = np.asarray(first["chi_tilde"]) * -1.0  # chi = 0: chi_tilde = wrap(0 - chi_d)
        out = ev(x, y, chi_d, w)
        masks = _classify(derivation, out, x, y)
        excluded = np.zeros_like(x, dtype=bool)
        for i, mask in enumerate(masks):
            region_manifold[i] += int(np.count_nonzero(mask))
            excluded |= mask
        keep = ~excluded
        checked += int(np.count_nonzero(keep))
        v1 = np.asarray(out["v1dot_manifold"])
        e2 = np.asarray(out["e2dot_manifold"])
        e = np.asarray(out["e"])
        v_g = ev.ground_speed(chi_d)
        if v1_name == "phi^2/2":
            phi = spec.direction * e * _grad(derivation, x, y)
            scale = np.abs(phi) * _grad(derivation, x, y) * v_g
        else:
            scale = np.abs(e) * v_g
        on_curve += int(np.count_nonzero(keep & (scale == 0)))
        bad_v1 = keep & (v1 > TOLERANCE * scale)
        bad_e2 = keep & (e2 > TOLERANCE * np.abs(e) * v_g)
        v1_violations.update(bad_v1, x, y, v1)
        e2_violations.update(bad_e2, x, y, e2)
        if keep_points:
            for key, mask in (("v1_violations", bad_v1), ("e2_violations", bad_e2), ("excluded", excluded)):
                have = sum(len(a) for a in kept[key])
                if have < keep_points:
                    kept[key].append(points[mask][: keep_points - have])
        if np.any(keep):
            i = int(np.argmax(np.where(keep, v1, -np.inf)))
            if v1[i] > v1_max:
                v1_max, v1_arg = (
                    float(v1[i]),
                    {"x": float(x[i]), "y": float(y[i]), "e": float(e[i]), "chi_d_deg": math.degrees(float(chi_d[i]))},
                )
            e2_max = max(e2_max, float(np.max(np.where(keep, e2, -np.inf))))
        if w is not None:
            from acvf_design.geometry.parametric import ParametricGeometry

            span = ParametricGeometry(spec).span
            diff = np.asarray(out["w_star"]) - w
            if spec.closed:
                diff = diff - span * np.round(diff / span)
            projection_gap = max(projection_gap, float(np.max(np.abs(np.where(keep, diff, 0.0)))))
        bar.update(points.shape[0])
    t_manifold = time.perf_counter() - t_manifold
    v1_status = STATUS_COUNTEREXAMPLE if v1_violations.count else status_outside_guards(checked)
    manifold = {
        "claim": f"Proposition 1, generalised: d/dt({v1_name}) < 0 on the manifold chi = chi_d wherever it is not 0"
        + (" (phi != 0, grad phi != 0)" if v1_name == "phi^2/2" else " (e != 0, off the evolute and the medial axis)"),
        "lyapunov_function": v1_name,
        "rate": "phi grad(phi).v = -|phi| |grad phi| v_g (1 - exp(-k|e|))"
        if v1_name == "phi^2/2"
        else "e e_dot = -|e| v_g (1 - exp(-k|e|))",
        "status": v1_status,
        "samples": samples,
        "samples_checked": checked,
        "samples_on_curve": on_curve,
        "violations": v1_violations.count,
        "violation_region": v1_violations.to_dict(),
        "max_vdot": v1_max if math.isfinite(v1_max) else None,
        "argmax": v1_arg,
        "ground_speed": "v_g along chi_d from the wind triangle",
    }
    if spec.kind == "parametric":
        manifold["projection_check_max_abs_w_star_minus_true"] = projection_gap
    manifold_e2 = None
    if v1_name == "phi^2/2":
        manifold_e2 = {
            "claim": "e^2/2 with the normalised e = s phi/|grad phi| decreases on the manifold (NOT claimed: shown for comparison)",
            "lyapunov_function": "e^2/2 (normalised e)",
            "status": STATUS_COUNTEREXAMPLE if e2_violations.count else status_outside_guards(checked),
            "violations": e2_violations.count,
            "violation_region": e2_violations.to_dict(),
            "max_vdot": e2_max if math.isfinite(e2_max) else None,
        }

    # ---- composite over (x, y, chi) and the reaching condition ------------------------------------
    t_composite = time.perf_counter()
    lo3 = np.array([box.x[0], box.y[0], box.chi[0]])
    hi3 = np.array([box.x[1], box.y[1], box.chi[1]])
    region_composite = [0] * len(regions)
    c_violations, c_checked = 0, 0
    c_max, c_arg = -math.inf, None
    reach_residual = 0.0
    for points in _sobol(3, samples, chunk, lo3, hi3, seed + 1):
        x, y, chi = points[:, 0], points[:, 1], points[:, 2]
        w = ev.projection(x, y)
        out = ev(x, y, chi, w)
        masks = _classify(derivation, out, x, y)
        excluded = np.zeros_like(x, dtype=bool)
        for i, mask in enumerate(masks):
            region_composite[i] += int(np.count_nonzero(mask))
            excluded |= mask
        keep = ~excluded
        c_checked += int(np.count_nonzero(keep))
        vdot, chi_tilde, v2dot = (np.asarray(out[key]) for key in ("vdot", "chi_tilde", "v2dot"))
        v1dot = vdot - mu * v2dot
        scale = np.abs(v1dot) + mu * np.abs(chi_tilde) * (gain + np.abs(np.asarray(out["chi_tilde_dot"])))
        bad = keep & (vdot > TOLERANCE * scale)
        c_violations += int(np.count_nonzero(bad))
        if np.any(keep):
            i = int(np.argmax(np.where(keep, vdot, -np.inf)))
            if vdot[i] > c_max:
                c_max = float(vdot[i])
                c_arg = {
                    "x": float(x[i]),
                    "y": float(y[i]),
                    "chi": float(chi[i]),
                    "chi_deg": math.degrees(float(chi[i])),
                    "e": float(out["e"][i]),
                    "chi_tilde_deg": math.degrees(float(chi_tilde[i])),
                    "vdot": float(vdot[i]),
                    "v1dot": float(v1dot[i]),
                    "mu_v2dot": float(mu * v2dot[i]),
                }
            switch = np.clip(chi_tilde / eps, -1.0, 1.0) if sm_law.switching == "sat" else np.sign(chi_tilde)
            residual = np.abs(np.asarray(out["chi_tilde_dot"]) + gain * switch)
            reach_residual = max(reach_residual, float(np.max(np.where(keep, residual, 0.0))))
        bar.update(points.shape[0])
    bar.close()
    t_composite = time.perf_counter() - t_composite
    composite = {
        "claim": f"Theorem 1 with V = {v1_name} + mu chi~^2/2: Vdot < 0 off (phi, chi~) = 0",
        "status": STATUS_COUNTEREXAMPLE if c_violations else status_outside_guards(c_checked),
        "samples": samples,
        "samples_checked": c_checked,
        "violations": c_violations,
        "max_vdot": c_max if math.isfinite(c_max) else None,
        "counterexample": c_arg if c_violations else None,
        "argmax": c_arg,
    }
    switch_text = "sat(chi~/eps)" if sm_law.switching == "sat" else "sign(chi~)"
    reaching = {
        "claim": f"d chi~/dt = -eta {switch_text} outside the guard regions (inside them the law holds course)",
        "status": status_outside_guards(c_checked) if reach_residual <= 1e-6 else STATUS_COUNTEREXAMPLE,
        "max_abs_residual_sampled": reach_residual,
    }
    guards = {
        "regions": [
            {**region, "manifold_samples": region_manifold[i], "composite_samples": region_composite[i]} for i, region in enumerate(regions)
        ],
        "excluded_fraction_manifold": (samples - checked) / samples,
        "excluded_fraction_composite": (samples - c_checked) / samples,
    }
    verdict = _verdict(manifold, manifold_e2, composite, reaching, guards)
    problem = {
        "path": spec.text,
        "path_description": spec.describe(),
        "kind": spec.kind,
        "direction": spec.direction,
        "law": sm_law.name,
        "params": dict(resolved),
        "airspeed": model.airspeed,
        "wind_speed": model.wind_speed,
        "wind_direction_deg": math.degrees(model.wind_direction),
        "box": box.to_dict(),
    }
    sampling = {
        "design": "sobol",
        "scrambled": True,
        "seed": seed,
        "samples": samples,
        "chunk": chunk,
        "dimensions": {"manifold": ["x", "y"], "composite": ["x", "y", "chi"]},
        "placement": "chi = chi_d(x, y) on the manifold; v_g from the wind triangle"
        + ("; w_prev = the true closest parameter of each sample" if spec.kind == "parametric" else ""),
    }
    if samples & (samples - 1):
        sampling["note"] = "Sobol balance properties are exact only for powers of two"
    timing = {"total": time.perf_counter() - started, "manifold": t_manifold, "composite": t_composite}
    status = manifold["status"]
    kept_points = {key: np.vstack(value) if value else np.empty((0, 2)) for key, value in kept.items()}
    return CurveVerificationResult(
        problem, sampling, manifold, manifold_e2, composite, reaching, guards, status, verdict, timing, versions(), kept_points
    )


def _grad(derivation: Derivation, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """|grad phi| at (x, y) (implicit curves)."""
    from acvf_design.codegen.numpy_backend import load_function
    from acvf_design.symbols import x as sx
    from acvf_design.symbols import y as sy

    cache = derivation.__dict__.setdefault("_grad_fn", {})
    if "fn" not in cache:
        cache["fn"] = load_function({"g": derivation.geometry.grad_norm}, (sx, sy))
    with np.errstate(all="ignore"):
        return np.broadcast_to(np.asarray(cache["fn"](x, y)["g"], dtype=float), np.shape(x))


def _verdict(manifold: dict, manifold_e2: dict | None, composite: dict, reaching: dict, guards: dict) -> str:
    names = "; ".join(f"{r['name']} ({r['manifold_samples']} samples)" for r in guards["regions"] if r["manifold_samples"])
    lines = [
        f"Proposition 1 with V1 = {manifold['lyapunov_function']}: {manifold['status']}"
        + (f", excluding {names}" if names else ", nothing excluded")
        + " (empirical; not a proof)."
    ]
    if manifold_e2 is not None:
        if manifold_e2["violations"]:
            r = manifold_e2["violation_region"]
            lines.append(
                f"e^2/2 with the normalised error is not a Lyapunov function here: it grows on the manifold at {manifold_e2['violations']} samples "
                f"within x in [{r['x_range'][0]:.3g}, {r['x_range'][1]:.3g}], y in [{r['y_range'][0]:.3g}, {r['y_range'][1]:.3g}] m."
            )
        else:
            lines.append("e^2/2 with the normalised error also decreased at every sample here (it is not a Lyapunov function in general).")
    ce = composite["counterexample"]
    if ce:
        lines.append(
            f"Theorem 1's composite claim fails here as on explicit paths: Vdot = {ce['vdot']:.6g} > 0 at x = {ce['x']:.4f}, y = {ce['y']:.4f}, "
            f"chi = {ce['chi_deg']:.3f} deg; what holds is the cascade (chi~ reaches the boundary layer, then Proposition 1)."
        )
    else:
        lines.append(f"Composite Vdot: {composite['status']}.")
    lines.append(f"Reaching condition: {reaching['status']} (max residual {reaching['max_abs_residual_sampled']:.3g} rad/s).")
    return "\n".join(lines)


def _bar(total: int, enabled: bool) -> Any:
    import sys

    from tqdm import tqdm

    return tqdm(total=total, unit="samples", unit_scale=True, disable=not (enabled and sys.stderr.isatty()), file=sys.stderr, desc="verify")


__all__ = [
    "CURVE_CHUNK",
    "DEFAULT_CURVE_SAMPLES",
    "MEDIAL_TOLERANCE_M",
    "CurveBox",
    "CurveVerificationResult",
    "medial_axis_mask",
    "verify_curve",
]
