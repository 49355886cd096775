"""The result of verifying a law on an explicit path: the JSON-ready sections, a summary for people, the verdict, a figure."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from acvf_design.analysis.verify.common import versions
from acvf_design.fileio import jsonable


@dataclass
class VerificationResult:
    """Everything a verification of an explicit path found, serialisable to strict JSON (:meth:`to_dict`).

    Attributes
    ----------
    problem
        Path, law, parameters (with μ), airspeed (m/s), wind (m/s, deg) and the box.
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
        What does hold when the composite claim fails: reaching time (s), decay rate (1/s), bounds (m).
    montecarlo
        Convergence of many closed-loop runs (:meth:`~acvf_design.analysis.montecarlo.MonteCarloResult.to_dict`), or None.
    status
        The status of the composite check (Theorem 1's claim).
    verdict
        What holds and what does not, in a few sentences.
    timing
        Wall-clock seconds of each stage (``total``, ``sampling``, ``refinement``, ``certificate``, ``montecarlo``).
    versions
        Versions of the toolkit and the libraries (provenance).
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

    def __repr__(self) -> str:
        p = self.problem
        return (
            f"VerificationResult({p['law']} on y = {p['path']}: {self.status!r}, max Vdot = {self.composite['max_vdot']:.6g}; "
            f"manifold {self.manifold['status']!r}; reaching {self.reaching['status']!r})"
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (no NaN: missing values are None)."""
        return jsonable(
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

    def plot(self, ax: Any = None) -> Any:
        """The worst samples of V̇ in (x, e) coloured by V̇, the counterexample, the manifold's argmax and the region's |e| bound.

        Draws on ``ax`` (a new figure when None) without changing the matplotlib backend; returns the Axes.
        """
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(6.0, 4.0))
        c, m = self.composite, self.manifold
        worst = c.get("worst_samples") or []
        if worst:
            points = ax.scatter([w["x"] for w in worst], [w["e"] for w in worst], c=[w["vdot"] for w in worst], cmap="viridis", s=18)
            ax.figure.colorbar(points, ax=ax, label="sampled Vdot")
        ce = c.get("counterexample")
        if ce:
            ax.plot(ce["x"], ce["e"], "rx", markersize=10, label=f"counterexample (Vdot = {ce['vdot']:.3g})")
        argmax = m.get("argmax")
        if argmax:
            ax.plot(argmax["x"], argmax["e"], "k^", label="max V1dot on the manifold")
        bound = (c.get("region") or {}).get("e_bound_m")
        if bound is not None:
            for sign in (1, -1):
                ax.axhline(sign * bound, color="0.4", linestyle="--", linewidth=0.8)
        ax.set_xlim(*self.problem["box"]["x"])
        ax.set_ylim(*self.problem["box"]["e"])
        ax.set_xlabel("x (m)")
        ax.set_ylabel("e (m)")
        ax.set_title(f"{self.problem['law']} on y = {self.problem['path']}: {self.status}")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="best", fontsize="small")
        return ax


def verdict_text(composite: dict, manifold: dict, reaching: dict, mc: dict | None, mu: float) -> str:
    """What holds and what does not on an explicit path, in a few sentences (the failing step of Theorem 1's proof named)."""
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
                f"Region estimate: {_region_text(composite.get('region', {}))}."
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


__all__ = ["VerificationResult", "verdict_text"]


def _region_text(region: dict) -> str:
    """``c = LEVEL (limited by ...)``, or why there is no level (a box that does not contain e = 0)."""
    if region.get("c") is None:
        return f"none ({region.get('limited_by', 'the box does not contain e = 0')})"
    return f"c = {region['c']:.6g} ({region.get('limited_by')})"
