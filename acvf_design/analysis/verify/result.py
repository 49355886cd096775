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
        The status of the composite check (Theorem 1's claim; a :class:`~acvf_design.analysis.verify.common.Status` value).
    verdict
        What holds and what does not, in a few sentences.
    timing
        Wall-clock seconds of each stage (``total``, ``sampling``, ``refinement``, ``certificate``, ``montecarlo``).
    statuses
        Every check's status by name (``composite``, ``manifold``, ``reaching``, ``cascade``).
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
    statuses: dict[str, str] = field(default_factory=dict)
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
                "statuses": self.statuses,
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
        lines.append("    region: no certified sublevel set of V")
        lines.append(f"  Proposition 1 (V1dot on chi = chi_d): {m['status']} ({m['proof']}); max sampled V1dot = {m['max_vdot']:.6g}")
        cert = m.get("certificate")
        if cert:
            lines.append(f"    interval certificate on |e| >= {cert['e_min']:g} m: {cert['status']} ({cert['boxes']} boxes)")
        lines.append(f"  reaching condition: {r['status']} ({r['proof']}); max sampled residual {r['max_abs_residual_sampled']:.3g} rad/s")
        lines.append(f"  cascade (convergence): {self.cascade['status']}")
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
        """The worst samples of V̇ in (x, e) coloured by V̇, the counterexample and the manifold's argmax.

        Draws on ``ax`` (a new figure when None) without changing the matplotlib backend; returns the Axes.
        """
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(6.0, 4.0))
        c, m = self.composite, self.manifold
        worst = c.get("worst_samples") or []
        if worst:
            points = ax.scatter([w["x"] for w in worst], [w["e"] for w in worst], c=[w["vdot"] for w in worst], cmap="viridis", s=18)
            ax.figure.colorbar(points, ax=ax, label="sampled V̇ (m²/s)")
        ce = c.get("counterexample")
        if ce:
            ax.plot(ce["x"], ce["e"], "rx", markersize=10, label=f"counterexample (Vdot = {ce['vdot']:.3g})")
        argmax = m.get("argmax")
        if argmax:
            ax.plot(argmax["x"], argmax["e"], "k^", label="max V1dot on the manifold")
        ax.set_xlim(*self.problem["box"]["x"])
        ax.set_ylim(*self.problem["box"]["e"])
        ax.set_xlabel("x (m)")
        ax.set_ylabel("e (m)")
        ax.set_title(f"{self.problem['law']} on y = {self.problem['path']}: {self.status}")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="best", fontsize="small")
        return ax


def verdict_text(composite: dict, manifold: dict, reaching: dict, cascade: dict, mc: dict | None, mu: float) -> str:
    """What holds and what does not on an explicit path, in a few sentences, each from the computed sections."""
    lines = [_theorem1_text(composite, mu)]
    threshold = composite.get("local_mu_threshold")
    if threshold:
        side = "below" if mu <= threshold else "above"
        lines.append(
            f"Near the origin the quadratic part of Vdot is negative definite only for mu > {threshold:.4g} (linearisation, sampled along "
            f"the path); mu = {mu:g} is {side} it. No sublevel set of V is certified."
        )
    lines.append(_reaching_text(reaching))
    lines.append(_manifold_text(manifold))
    lines.append(_cascade_text(cascade))
    if mc:
        lines.append(
            f"Monte Carlo: {mc['settled']} of {mc['cases']} random starts in the box settled (|e| <= 0.2 m) within {mc['duration_s']:g} s."
        )
    return "\n".join(lines)


def _theorem1_text(composite: dict, mu: float) -> str:
    ce = composite["counterexample"]
    if not ce:
        return f"Theorem 1's composite Vdot: no violation in {composite['samples']} samples (sampled; not a proof)."
    proven = (
        "its sign proven with interval arithmetic"
        if ce["proven_by_interval_arithmetic"]
        else "its sign not proven with interval arithmetic"
    )
    parts = [
        f"The step Vdot < 0 of Theorem 1's proof fails: Vdot = {ce['vdot']:.6g} > 0 at x = {ce['x']:.4f} m, y = {ce['y']:.4f} m, "
        f"chi = {ce['chi_deg']:.3f} deg (e = {ce['e']:.4f} m, chi~ = {ce['chi_tilde_deg']:.3f} deg), {proven}; "
        f"{composite['violations']} of {composite['samples']} samples have Vdot > 0. There e*edot = {ce['e_edot']:.6g} > 0 (off the "
        f"manifold; on it at the same (x, e) V1dot = {ce['v1dot_manifold_same_x_e']:.6g}) and mu*V2dot = {ce['mu_v2dot']:.6g} does not compensate."
    ]
    w = composite.get("any_mu")
    if w and w["bound_applies"] and w["proven_by_interval_arithmetic"]:
        parts.append(
            f"V = V1 + mu V2 is a Lyapunov function for no mu: Vdot >= e (v_a - v_w) - mu eta pi > 0 at chi = chi_t - pi/2 once "
            f"e > mu eta pi/(v_a - v_w) = {w['e_threshold_m']:.4g} m for mu = {mu:g} (at e = {w['point']['e']:.4g} m, x = {w['point']['x']:.4g} m "
            f"Vdot is in [{w['vdot_interval'][0]:.6g}, {w['vdot_interval'][1]:.6g}])."
        )
    run = composite.get("run_from_counterexample")
    if run:
        if run["settled"]:
            outcome = f"settles (|e| <= 0.2 m) at t = {run['settling_time_s']:.3g} s"
        else:
            outcome = f"has not settled after {run['duration_s']:g} s (final |e| = {abs(run['final_error_m']):.3g} m)"
        rise = (
            f"V rises first, from {run['v_start']:.4g} to {run['v_max']:.4g} at t = {run['t_v_max_s']:.3g} s"
            if run["v_rises_first"]
            else "V does not rise"
        )
        parts.append(
            f"The theorem's conclusion is {'not refuted' if run['settled'] else 'not shown by this run'}: the run from the counterexample "
            f"state {outcome}; {rise}."
        )
    return " ".join(parts)


def _reaching_text(reaching: dict) -> str:
    if reaching["status"] == "certified":
        return f"Reaching condition: proven ({reaching['proof']}) for {reaching['scope']}: {reaching['claim'].split(': ', 1)[1]}."
    field = reaching["field_proof"]
    why = f"the proof along the vector field is {field['status']}: {field.get('reason', '')}"
    residual, n = reaching["max_abs_residual_sampled"], reaching["samples"]
    if reaching["status"] == "counterexample":
        return (
            f"Reaching condition: counterexample: d chi~/dt differs from -eta switch(chi~/eps) by up to {residual:.3g} rad/s over "
            f"{n} samples ({why})."
        )
    return f"Reaching condition: no violation in {n} samples (max residual {residual:.3g} rad/s; sampled, not a proof; {why})."


def _manifold_text(manifold: dict) -> str:
    status, proof = manifold["status"], manifold["proof"]
    if status == "certified" and proof == "symbolic":
        sp_ = manifold["symbolic_proof"]
        return (
            f"Proposition 1: proven symbolically: V1dot on chi = chi_d is -|e| q(x) (1 - exp(-k|e|)) v_g(chi_d) with q(x) = {sp_['factor']} > 0 "
            f"and v_g >= v_a - v_w > 0, so V1dot < 0 for {manifold['scope']}."
        )
    sym = manifold["symbolic_proof"]
    sym_text = f"the symbolic proof is {sym['status']} ({sym.get('reason', '')})"
    if status == "certified":
        cert = manifold["certificate"]
        return f"Proposition 1: certified with interval arithmetic ({cert['boxes']} boxes) on {manifold['scope']}; {sym_text}."
    if status == "counterexample" and manifold["violations"]:
        return f"Proposition 1: counterexample: V1dot > 0 on the manifold at {manifold['violations']} of {manifold['samples']} samples."
    if status == "counterexample":
        return f"Proposition 1: counterexample: the interval certificate proves V1dot > 0 at a point of the box; {sym_text}."
    if status == "undecided":
        return (
            f"Proposition 1: undecided: the interval certificate spent its budget ({manifold['certificate']['boxes']} boxes); {sym_text}."
        )
    return f"Proposition 1: no violation in {manifold['samples']} samples (max V1dot = {manifold['max_vdot']:.3g}; sampled, not a proof); {sym_text}."


def _cascade_text(cascade: dict) -> str:
    if cascade["status"] != "certified":
        return f"Convergence (the cascade argument): not proven here; it needs {cascade.get('reason', cascade['status'])}."
    decay = cascade["decay_rate_in_layer_per_s"]
    phase = (
        f"chi~ enters the boundary layer |chi~| <= eps within {cascade['time_to_boundary_layer_s']:.4g} s and then decays exponentially at rate {decay:.4g} /s"
        if decay is not None
        else f"chi~ reaches 0 within {cascade['time_to_boundary_layer_s']:.4g} s and stays there"
    )
    return (
        f"Proven (the cascade): {phase}; e^2 decreases whenever |e| > -ln(1 - c|chi~|)/k with c = {cascade['iss_constant_per_rad']:.4g} /rad "
        f"(an ISS gain of the e-subsystem), and |chi~| < 1/c = {cascade['chi_tilde_iss_threshold_rad']:.4g} rad from "
        f"t = {cascade['time_to_iss_region_s']:.4g} s on; so e -> 0 and chi~ -> 0 from every start ({cascade['scope']})."
    )


__all__ = ["VerificationResult", "verdict_text"]
