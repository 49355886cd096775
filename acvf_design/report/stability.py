"""The Stability section: what is proven about the law, what of the paper's proof fails, Monte Carlo, a sweep map.

Everything comes from :func:`acvf_design.analysis.verify.verify`: Proposition 1 proven symbolically (or certified
by interval branch-and-bound, its scope named), the reaching condition proven along the closed-loop vector field,
the cascade argument checked (convergence from every start, with its computed constants), Theorem 1's composite
V̇ sampled and refined to a counterexample checked in interval arithmetic, the run flown from that
counterexample, and Monte Carlo from random starts; and from
:func:`acvf_design.sweep.stability_map.stability_maps` (a small map over gains and winds). The headline
sentences are built from the statuses and numbers in the results.
"""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Any

from acvf_design.analysis.verify import (
    STATUS_CERTIFIED,
    STATUS_COUNTEREXAMPLE,
    STATUS_NO_VIOLATION,
    STATUS_NOT_ATTEMPTED,
    STATUSES,
    VerifyOptions,
    verify,
)
from acvf_design.errors import ParameterError
from acvf_design.report.config import Context
from acvf_design.report.section import Section
from acvf_design.report.tables import Table
from acvf_design.sim.scenarios import load_scenario

#: Paper cases: (key, label, scenario whose path and wind are used, law).
PAPER_CASES = (
    ("sinusoid", "Table I sinusoid, sat law (19)", "table1", "proposed"),
    ("sinusoid_sign", "Table I sinusoid, sign law (16)", "table1", "proposed-sign"),
    ("parabola", "parabola (Fig. 3), sat law (19)", "parabola1", "proposed"),
    ("cubic", "cubic (Fig. 4), sat law (19)", "polynomial1", "proposed"),
)


def _cases(ctx: Context) -> list[tuple[str, str, Any, Any, str]]:
    """(key, label, path, model, law) of every verification run."""
    if ctx.options.user is not None:
        u = ctx.options.user
        return [("user", f"your path {u.path}, sat law (19)", u.spec(), u.model, "proposed")]
    out = []
    for key, label, scenario, law in PAPER_CASES:
        sc = load_scenario(scenario)
        out.append((key, label, sc.path, sc.model, law))
    return out


def build(ctx: Context, sec: Section) -> None:
    """Fill ``sec``: verify each case of :data:`PAPER_CASES` (or the user's path), then the headline, the tables and the map.

    Parameters
    ----------
    ctx
        The report's context: its settings (samples, Monte Carlo starts, the map's grid) and the user's path, if any.
    sec
        The Stability section; each case's :meth:`~acvf_design.analysis.verify.VerificationResult.to_dict` goes under
        ``verification.KEY`` of ``results.json``.

    Examples
    --------
    >>> from acvf_design.report.stability import PAPER_CASES
    >>> [key for key, *_ in PAPER_CASES]
    ['sinusoid', 'sinusoid_sign', 'parabola', 'cubic']
    """
    cases = _cases(ctx)
    done = []
    for key, label, path, model, law in cases:
        with sec.part(f"verification of {label}"):
            ctx.step(f"stability: verify {key}")
            result = verify(path, law, {"mu": 1.0}, model, options=_options(ctx, path))
            data = result.to_dict()
            data["label"] = label
            sec.put(["verification", key], data)
            done.append(key)
    _headline(sec, done)
    _tables(sec, done)
    for key in done[:1]:
        sec.details(f"Verdict text of {sec.value(['verification', key, 'label'])} (from results.json)")
        sec.code(sec.value(["verification", key, "verdict"]), title="verify verdict")
        sec.end()
    with sec.part("stability map"):
        ctx.step("stability: sweep map")
        _maps(ctx, sec)


def _options(ctx: Context, path: Any) -> VerifyOptions:
    """The verification settings of a case: the report's sample count; Monte Carlo starts on explicit paths (they are drawn at y = f(x) − e)."""
    s = ctx.settings
    if getattr(path, "is_curve", False):  # a user's curve (a PathSpec); the paper's paths are explicit
        return VerifyOptions(samples=s.verify_samples)
    return VerifyOptions(samples=s.verify_samples, montecarlo_cases=s.mc_cases, montecarlo_duration=s.mc_duration_s)


def _counts(statuses: dict[str, str | None]) -> dict[str, int]:
    """How many cases have each status (every :data:`~acvf_design.analysis.verify.STATUSES` value, 0 where none)."""
    return {status: sum(1 for v in statuses.values() if v == status) for status in STATUSES}


def _status(sec: Section, path: list[str]) -> str:
    """The status stored at ``path``; a check the verification of this case does not run (e.g. the cascade on a curve) is not attempted."""
    return sec.value(path) if sec.has(path) else STATUS_NOT_ATTEMPTED


def _headline(sec: Section, done: list[str]) -> None:
    if not done:
        return
    parts = ("composite", "manifold", "reaching", "cascade")
    claims = {part: {k: _status(sec, ["verification", k, part, "status"]) for k in done} for part in parts}
    composite = {k: sec.value(["verification", k, "composite"]) for k in done}
    proven = [k for k in done if (composite[k].get("counterexample") or {}).get("proven_by_interval_arithmetic")]
    runs = [composite[k].get("run_from_counterexample") for k in done if composite[k].get("run_from_counterexample")]
    symbolic = [
        k for k in done if _status(sec, ["verification", k, "manifold", "proof"]) == "symbolic" and claims["manifold"][k] == STATUS_CERTIFIED
    ]
    sec.put(
        ["summary"],
        {
            "cases": len(done),
            "proven_counterexamples": len(proven),
            "runs_from_counterexample": len(runs),
            "runs_from_counterexample_settled": sum(1 for r in runs if r["settled"]),
            "manifold_proven_symbolically": len(symbolic),
            **{p: _counts(v) for p, v in claims.items()},
        },
    )
    n = sec.value(["summary"])
    sec.h3("What is proven")
    sec.p(
        "Convergence, by the cascade argument (checked by the tool): proven on {} of {} cases. χ̃ obeys dχ̃/dt = −η·sat(χ̃/ε) (−η·sign(χ̃) for (16)) "
        "on its own (proven by differentiating χ̃ along the closed-loop vector field), so it enters the boundary layer (reaches 0 under (16)) in a "
        "bounded time and decays exponentially; the e-subsystem driven by χ̃ is input-to-state stable with a computed gain "
        "(e² decreases whenever |e| > −ln(1 − c|χ̃|)/k), so e → 0 and χ̃ → 0 from every start. The constants of each case "
        "are in the table below.",
        sec.cell(["summary", "cascade", STATUS_CERTIFIED], "int"),
        sec.cell(["summary", "cases"], "int"),
        kind="finding" if n["cascade"][STATUS_CERTIFIED] == n["cases"] else "warning",
    )
    sec.p(
        "Proposition 1 (V̇₁ < 0 on the manifold χ = χ_d): proven on {} of {} cases, {} of them symbolically for every x and "
        "every e ≠ 0 (V̇₁ = −|e|·√(1+f′²)·(1 − e^(−k|e|))·v_g(χ_d), v_g ≥ v_a − v_w > 0), the others by interval "
        "certificates on the box (scope in the table); counterexample on {}.",
        sec.cell(["summary", "manifold", STATUS_CERTIFIED], "int"),
        sec.cell(["summary", "cases"], "int"),
        sec.cell(["summary", "manifold_proven_symbolically"], "int"),
        sec.cell(["summary", "manifold", STATUS_COUNTEREXAMPLE], "int"),
        kind="finding" if n["manifold"][STATUS_COUNTEREXAMPLE] == 0 else "warning",
    )
    sec.p(
        "Reaching condition (dχ̃/dt = −η·switch(χ̃/ε) along the vector field): proven on {}, sampled without violation on {}, "
        "counterexample on {} — of {} cases.",
        sec.cell(["summary", "reaching", STATUS_CERTIFIED], "int"),
        sec.cell(["summary", "reaching", STATUS_NO_VIOLATION], "int"),
        sec.cell(["summary", "reaching", STATUS_COUNTEREXAMPLE], "int"),
        sec.cell(["summary", "cases"], "int"),
        kind="finding" if n["reaching"][STATUS_COUNTEREXAMPLE] == 0 else "warning",
    )
    sec.h3("What of the paper's proof fails")
    if n["composite"][STATUS_COUNTEREXAMPLE]:
        sec.p(
            "The step V̇ < 0 of Theorem 1's proof fails: the composite V = V₁ + μχ̃²/2 has V̇ > 0 at a counterexample on {} of {} "
            "cases ({} proven with interval arithmetic). V is a Lyapunov function for no μ: at χ = χ_t − π/2, "
            "V̇ ≥ e(v_a − v_w) − μηπ > 0 once e > μηπ/(v_a − v_w). The theorem's conclusion is not refuted: the runs flown from "
            "the counterexample states settle on {} of {}. No sublevel set of V is certified.",
            sec.cell(["summary", "composite", STATUS_COUNTEREXAMPLE], "int"),
            sec.cell(["summary", "cases"], "int"),
            sec.cell(["summary", "proven_counterexamples"], "int"),
            sec.cell(["summary", "runs_from_counterexample_settled"], "int"),
            sec.cell(["summary", "runs_from_counterexample"], "int"),
            kind="warning",
        )
    else:
        sec.p(
            "Theorem 1's composite V̇: no counterexample found on any of the {} cases (sampled: empirical, not a proof).",
            sec.cell(["summary", "cases"], "int"),
        )


def _tables(sec: Section, done: list[str]) -> None:
    if not done:
        return
    sec.h3("Verdicts")
    if sec.has(["verification", done[0], "problem", "box", "e"]):
        sec.p(
            "Box: x ∈ {} m along the path, e ∈ {} m, every course; {} scrambled Sobol samples per case, μ = 1, the paper's gains; "
            "worst samples refined with IPOPT.",
            sec.cell(["verification", done[0], "problem", "box", "x"], "text"),
            sec.cell(["verification", done[0], "problem", "box", "e"], "text"),
            sec.cell(["verification", done[0], "sampling", "samples"], "int"),
        )
    table = Table(
        [
            "case",
            "Theorem 1 (composite V̇)",
            "max V̇",
            "samples with V̇ > 0",
            "Proposition 1",
            "proof",
            "reaching (18)",
            "cascade",
            "ISS c (1/rad)",
            "|χ̃| < 1/c from (s)",
            "local μ threshold",
        ],
        column_css=["", "", "num", "num", "", "", "", "", "num", "num", "num"],
    )
    for key in done:
        base = ["verification", key]
        statuses = {part: _status(sec, [*base, part, "status"]) for part in ("composite", "manifold", "reaching", "cascade")}
        table.add(
            [
                sec.cell([*base, "label"], "text"),
                sec.cell([*base, "composite", "status"], "text", "bad" if statuses["composite"] == STATUS_COUNTEREXAMPLE else ""),
                sec.cell_if([*base, "composite", "max_vdot"], "g4"),
                sec.cell_if([*base, "composite", "violation_fraction"], "pct1"),
                sec.cell([*base, "manifold", "status"], "text", "good" if statuses["manifold"] == STATUS_CERTIFIED else ""),
                sec.cell_if([*base, "manifold", "proof"], "text"),
                sec.cell_if([*base, "reaching", "status"], "text", "good" if statuses["reaching"] == STATUS_CERTIFIED else ""),
                sec.cell_if([*base, "cascade", "status"], "text", "good" if statuses["cascade"] == STATUS_CERTIFIED else ""),
                sec.cell_if([*base, "cascade", "iss_constant_per_rad"], "g4"),
                sec.cell_if([*base, "cascade", "time_to_iss_region_s"], "g4"),
                sec.cell_if([*base, "composite", "local_mu_threshold"], "g4"),
            ]
        )
    table.caption = (
        "Proposition 1's proof: symbolic (every x, every e ≠ 0) or interval (on the box; the scope is in results.json). "
        "Cascade: the convergence argument — ISS c: e² decreases whenever |e| > −ln(1 − c|χ̃|)/k; |χ̃| < 1/c from the time shown. "
        "Local μ threshold: the quadratic part of V̇ at the origin is negative definite only for μ above it (sampled along the path). "
        "— : not reported by this check (curves are verified over (x, y, χ) by acvf_design.analysis.verify.planar, guard regions excluded)."
    )
    sec.table(table)
    table = Table(
        [
            "case",
            "x (m)",
            "y (m)",
            "χ (deg)",
            "e (m)",
            "χ̃ (deg)",
            "V̇",
            "e·ė",
            "μ·V̇₂",
            "V̇₁ on S at same (x, e)",
            "proven (interval)",
            "run from it settles at (s)",
        ],
        column_css=["", "num", "num", "num", "num", "num", "num", "num", "num", "num", "", "num"],
    )
    for key in done:
        base = ["verification", key, "composite", "counterexample"]
        if not sec.has(base) or sec.value(base) is None:
            continue
        table.add(
            [
                sec.cell(["verification", key, "label"], "text"),
                sec.cell_if([*base, "x"], "f3"),
                sec.cell_if([*base, "y"], "f3"),
                sec.cell_if([*base, "chi_deg"], "f2"),
                sec.cell_if([*base, "e"], "f3"),
                sec.cell_if([*base, "chi_tilde_deg"], "f2"),
                sec.cell_if([*base, "vdot"], "g4"),
                sec.cell_if([*base, "e_edot"], "g4"),
                sec.cell_if([*base, "mu_v2dot"], "g4"),
                sec.cell_if([*base, "v1dot_manifold_same_x_e"], "g4"),
                sec.cell_if([*base, "proven_by_interval_arithmetic"], "yesno"),
                sec.cell_if(["verification", key, "composite", "run_from_counterexample", "settling_time_s"], "f3", default="not settled"),
            ]
        )
    if table.rows:
        table.caption = (
            "Counterexamples to the step V̇ < 0 of Theorem 1's proof (the worst sample refined with IPOPT, V̇ enclosed in interval "
            "arithmetic), and the settling time of the closed loop flown from each."
        )
        sec.table(table)
    table = Table(
        ["case", "starts", "settled", "settled fraction", "horizon (s)", "median settling (s)", "90 % (s)", "max (s)"],
        column_css=["", "num", "num", "num", "num", "num", "num", "num"],
    )
    for key in done:
        base = ["verification", key, "montecarlo"]
        if not sec.has(base) or not sec.value(base):
            continue
        quantiles = [*base, "settling_time_quantiles_s"]
        table.add(
            [
                sec.cell(["verification", key, "label"], "text"),
                sec.cell([*base, "cases"], "int"),
                sec.cell([*base, "settled"], "int"),
                sec.cell([*base, "settled_fraction"], "pct1"),
                sec.cell([*base, "duration_s"], "g4"),
                sec.cell_if([*quantiles, "p50"], "f3"),
                sec.cell_if([*quantiles, "p90"], "f3"),
                sec.cell_if([*quantiles, "p100"], "f3"),
            ]
        )
    no_mc = [sec.value(["verification", key, "label"]) for key in done if not sec.has(["verification", key, "montecarlo"])]
    if no_mc:
        sec.p(
            "Monte Carlo: not run for " + ", ".join(no_mc) + " (its starts are drawn at y = f(x) − e, so it needs an explicit path).",
            kind="note",
        )
    if table.rows:
        table.caption = "Monte Carlo: closed-loop runs from scrambled Sobol starts in the same box (y = f(x) − e), settled = |e| ≤ 0.2 m by the horizon."
        sec.table(table)


def readable_annotations(fig: Any) -> Any:
    """Put the numbers printed on heat-map cells on a light box, so they read on light and dark cells alike.

    Parameters
    ----------
    fig
        A matplotlib Figure whose axes carry text annotations.

    Returns
    -------
    matplotlib.figure.Figure
        ``fig``, its texts black, 9 pt, on a white rounded box.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> from acvf_design.report.stability import readable_annotations
    >>> fig, ax = plt.subplots()
    >>> _ = ax.text(0.5, 0.5, "0.93")
    >>> readable_annotations(fig).axes[0].texts[0].get_color()
    'black'
    >>> plt.close(fig)
    """
    for ax in fig.axes:
        for text in ax.texts:
            text.set_color("black")
            text.set_fontsize(9)
            text.set_bbox({"boxstyle": "round,pad=0.2", "facecolor": "white", "alpha": 0.8, "linewidth": 0})
    return fig


def _maps(ctx: Context, sec: Section) -> None:
    from acvf_design.sweep.stability_map import stability_maps

    s = ctx.settings
    path = ctx.options.user.path if ctx.options.user is not None else load_scenario("table1").path
    if ctx.options.user is not None and ctx.options.user.spec().is_curve:
        raise ParameterError("the sweep map covers explicit paths y = f(x) (its initial conditions are offsets e from y = f(x))")
    with tempfile.TemporaryDirectory(prefix="acvf-report-sweep-") as tmp:
        maps = stability_maps(
            Path(tmp) / "sweep.sqlite",
            path=path,
            k_values=s.map_k,
            eta_values=s.map_eta,
            wind_speeds=s.map_wind_speeds,
            wind_directions_deg=s.map_wind_directions_deg,
            starts=s.map_starts,
            duration=s.map_duration_s,
            verify_samples=s.map_verify_samples,
            workers=0,
            progress=False,
        )
    data = maps.to_dict()
    runs = data["settings"].get("runs", [])
    for run in runs:
        run.pop("store", None)
    failures = [f for run in runs for f in run.get("failures", [])]
    if runs and not any(run.get("cases_done") for run in runs):
        reason = f"the sweep computed none of its cases ({failures[0].split(': ', 1)[-1] if failures else 'no reason given'})"
        raise RuntimeError(reason)
    sec.put(["maps"], data)
    sec.h3("Stability map")
    sec.p(
        "Each cell flies {} Sobol starts (x, e, χ) for {} s and samples the composite V̇ ({} samples): top row over the gains "
        "(k, η) in the paper's wind, bottom row over the wind (speed, direction) with the paper's gains.",
        sec.cell(["maps", "settings", "starts", "random"], "int"),
        sec.cell(["maps", "settings", "duration_s"], "g4"),
        sec.cell(["maps", "settings", "verify_samples"], "int"),
    )
    sec.figure(
        readable_annotations(maps.plot()),
        "maps",
        f"Stability maps on y = {path}: settled fraction, worst settling time (s), max sampled composite V̇.",
    )


__all__ = ["PAPER_CASES", "build"]
