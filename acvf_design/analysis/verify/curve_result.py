"""The result of verifying a law on an implicit or parametric curve: its JSON sections, summary, verdict and figure."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from acvf_design.analysis.boxes import CurveBox
from acvf_design.analysis.verify.checks import CompositeSamples, ManifoldSamples, ReachingSamples
from acvf_design.analysis.verify.common import sampled_status
from acvf_design.fileio import jsonable
from acvf_design.laws import SlidingModeLaw
from acvf_design.laws.derive import Derivation
from acvf_design.sim.model import Model


@dataclass
class CurveVerificationResult:
    """What :func:`~acvf_design.analysis.verify.verify_curve` found, serialisable to strict JSON (:meth:`to_dict`).

    Attributes
    ----------
    problem
        Path, kind, direction, law, parameters (with μ), airspeed (m/s), wind (m/s, deg) and the (x, y, chi) box.
    sampling
        Sobol seed, samples per check, chunk size, and how samples are placed.
    manifold
        Proposition 1, generalised: V₁ (``phi^2/2`` or ``e^2/2``) on χ = χ_d over (x, y), outside the guard regions.
    manifold_e2
        The normalised e²/2 on the manifold beside V₁ = φ²/2 (not claimed; shown for comparison), or None.
    composite
        Theorem 1's composite V̇ over (x, y, χ): max, its point, violations.
    reaching
        dχ̃/dt = −η switch(χ̃/ε) outside the guard regions: the sampled residual (rad/s).
    guards
        The named guard regions and the samples each excluded.
    status
        The status of Theorem 1's composite claim (as on explicit paths; each check has its own ``status``).
    verdict
        What holds and what does not, in a few sentences.
    timing
        Wall-clock seconds of each stage (``total``, ``manifold``, ``composite``).
    versions
        Versions of the toolkit and the libraries (provenance).
    statuses
        Every check's status by name (``composite``, ``manifold``, ``manifold_e2``, ``reaching``).
    points
        Up to ``keep_points`` sample points (n, 2) of each kind: ``"v1_violations"``, ``"e2_violations"``, ``"excluded"``.
    """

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
    statuses: dict[str, str] = field(default_factory=dict)
    points: dict[str, np.ndarray] = field(default_factory=dict, repr=False)

    def __repr__(self) -> str:
        p = self.problem
        return (
            f"CurveVerificationResult({p['law']} on {p['path']} ({p['kind']}): {self.status!r}; "
            f"composite {self.composite['status']!r}; reaching {self.reaching['status']!r})"
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (no NaN: missing values are None; :attr:`points` are not included)."""
        return jsonable(
            {
                "status": self.status,
                "statuses": self.statuses,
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

    def plot(self, ax: Any = None) -> Any:
        """The kept manifold samples in (x, y): violations of V₁ and of the normalised e²/2, and the excluded ones.

        Needs ``keep_points`` > 0 for points to show. Draws on ``ax`` (a new figure when None) without
        changing the matplotlib backend; returns the Axes.
        """
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(5.5, 4.5))
        styles = {
            "excluded": ("0.7", "excluded (guard regions)"),
            "e2_violations": ("tab:orange", "e^2/2 grows"),
            "v1_violations": ("tab:red", "V1 grows"),
        }
        for key, (colour, label) in styles.items():
            pts = self.points.get(key)
            if pts is not None and len(pts):
                ax.scatter(pts[:, 0], pts[:, 1], s=4, color=colour, label=f"{label} ({len(pts)})")
        argmax = self.manifold.get("argmax")
        if argmax:
            ax.plot(argmax["x"], argmax["y"], "k^", label="max V1dot on the manifold")
        ax.set_xlim(*self.problem["box"]["x"])
        ax.set_ylim(*self.problem["box"]["y"])
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_title(f"{self.problem['law']} on {self.problem['path']}: {self.status}", fontsize="small")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="best", fontsize="small")
        return ax


def _finite(value: float) -> float | None:
    return value if math.isfinite(value) else None


def curve_sections(
    derivation: Derivation,
    params: Mapping[str, float],
    model: Model,
    box: CurveBox,
    samples: int,
    chunk: int,
    seed: int,
    v1: ManifoldSamples,
    e2: ManifoldSamples | None,
    composite: CompositeSamples,
    reaching: ReachingSamples,
    projection_gap: float | None,
    regions: Sequence[dict[str, Any]],
    region_manifold: Sequence[int],
    region_composite: Sequence[int],
) -> dict[str, Any]:
    """The JSON sections of a curve's verification from its checks' results (keyword arguments of :class:`CurveVerificationResult`)."""
    spec, law = derivation.spec, derivation.law
    assert isinstance(law, SlidingModeLaw)
    v1_name = derivation.lyapunov_function
    checked, c_checked = v1.checked, composite.checked
    manifold = {
        "claim": f"Proposition 1, generalised: d/dt({v1_name}) < 0 on the manifold chi = chi_d wherever it is not 0"
        + (" (phi != 0, grad phi != 0)" if v1_name == "phi^2/2" else " (e != 0, off the evolute and the medial axis)"),
        "lyapunov_function": v1_name,
        "rate": "phi grad(phi).v = -|phi| |grad phi| v_g (1 - exp(-k|e|))"
        if v1_name == "phi^2/2"
        else "e e_dot = -|e| v_g (1 - exp(-k|e|))",
        "status": sampled_status(v1.violations),
        "scope": "the sampled (x, y) box outside the guard regions",
        "samples": samples,
        "samples_checked": checked,
        "samples_on_curve": v1.on_level_set,
        "violations": v1.violations,
        "violation_region": v1.extent.to_dict() if v1.extent is not None else None,
        "max_vdot": _finite(v1.peak_value),
        "argmax": v1.peak_record,
        "ground_speed": "v_g along chi_d from the wind triangle",
    }
    if projection_gap is not None:
        manifold["projection_check_max_abs_w_star_minus_true"] = projection_gap
    manifold_e2 = None
    if e2 is not None:
        manifold_e2 = {
            "claim": "e^2/2 with the normalised e = s phi/|grad phi| decreases on the manifold (NOT claimed: shown for comparison)",
            "lyapunov_function": "e^2/2 (normalised e)",
            "status": sampled_status(e2.violations),
            "violations": e2.violations,
            "violation_region": e2.extent.to_dict() if e2.extent is not None else None,
            "max_vdot": _finite(e2.max_rate),
        }
    composite_section = {
        "claim": f"Theorem 1 with V = {v1_name} + mu chi~^2/2: Vdot < 0 off (phi, chi~) = 0",
        "status": sampled_status(composite.violations),
        "scope": "the sampled (x, y, chi) box outside the guard regions",
        "samples": samples,
        "samples_checked": c_checked,
        "violations": composite.violations,
        "max_vdot": _finite(composite.peak_value),
        "counterexample": composite.peak_record if composite.violations else None,
        "argmax": composite.peak_record,
    }
    switch_text = "sat(chi~/eps)" if law.switching == "sat" else "sign(chi~)"
    residual = reaching.max_abs_rate_residual
    reaching_section = {
        "claim": f"d chi~/dt = -eta {switch_text} outside the guard regions (inside them the law holds course)",
        "status": sampled_status(int(residual > 1e-6)),
        "samples_checked": c_checked,
        "max_abs_residual_sampled": residual,
    }
    guards = {
        "regions": [
            {**region, "manifold_samples": region_manifold[i], "composite_samples": region_composite[i]} for i, region in enumerate(regions)
        ],
        "excluded_fraction_manifold": (samples - checked) / samples,
        "excluded_fraction_composite": (samples - c_checked) / samples,
    }
    problem = {
        "path": spec.text,
        "path_description": spec.describe(),
        "kind": spec.kind,
        "direction": spec.direction,
        "law": law.name,
        "params": dict(params),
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
        + ("; w_prev = the true closest parameter of each sample" if spec.has_projection_state else ""),
    }
    if samples & (samples - 1):
        sampling["note"] = "Sobol balance properties are exact only for powers of two"
    return {
        "problem": problem,
        "sampling": sampling,
        "manifold": manifold,
        "manifold_e2": manifold_e2,
        "composite": composite_section,
        "reaching": reaching_section,
        "guards": guards,
        "status": composite_section["status"],
        "statuses": {
            "composite": composite_section["status"],
            "manifold": manifold["status"],
            **({"manifold_e2": manifold_e2["status"]} if manifold_e2 is not None else {}),
            "reaching": reaching_section["status"],
        },
        "verdict": curve_verdict(manifold, manifold_e2, composite_section, reaching_section, guards),
    }


def curve_verdict(manifold: dict, manifold_e2: dict | None, composite: dict, reaching: dict, guards: dict) -> str:
    """What holds and what does not on a curve, in a few sentences (the excluded guard regions named)."""
    names = "; ".join(f"{r['name']} ({r['manifold_samples']} samples)" for r in guards["regions"] if r["manifold_samples"])
    lines = [
        f"Proposition 1 with V1 = {manifold['lyapunov_function']}: "
        + (
            f"counterexample: V1 grows on the manifold at {manifold['violations']} of {manifold['samples_checked']} samples"
            if manifold["violations"]
            else f"no violation in {manifold['samples_checked']} samples"
        )
        + (f", excluding {names}" if names else ", nothing excluded")
        + " (sampled; not a proof)."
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
            f"The step Vdot < 0 of Theorem 1's proof fails here as on explicit paths: Vdot = {ce['vdot']:.6g} > 0 at x = {ce['x']:.4f}, "
            f"y = {ce['y']:.4f}, chi = {ce['chi_deg']:.3f} deg ({composite['violations']} of {composite['samples_checked']} samples); "
            "that does not refute convergence."
        )
    else:
        lines.append(f"Composite Vdot: no violation in {composite['samples_checked']} samples (sampled; not a proof).")
    residual = reaching["max_abs_residual_sampled"]
    lines.append(
        f"Reaching condition: {'residual above 1e-6 rad/s' if residual > 1e-6 else 'holds at every sample'} "
        f"(max residual {residual:.3g} rad/s over {reaching['samples_checked']} samples; sampled, not a proof)."
    )
    return "\n".join(lines)


__all__ = ["CurveVerificationResult", "curve_sections", "curve_verdict"]
