"""The Stability section: Lyapunov verification verdicts, counterexamples, region estimates, Monte Carlo, a sweep map.

Everything comes from :func:`acvf_design.analysis.verify.verify` (Theorem 1's composite V̇ sampled and refined to
a counterexample checked in interval arithmetic, Proposition 1 certified by interval branch-and-bound,
the reaching condition checked as a symbolic identity, Monte Carlo from random starts) and
:func:`acvf_design.sweep.stability_map.stability_maps` (a small map over gains and winds). The headline sentences are
built from the statuses in the results.
"""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Any

from acvf_design.analysis.verify import STATUS_CERTIFIED, STATUS_COUNTEREXAMPLE, verify
from acvf_design.errors import ParameterError
from acvf_design.report.context import Context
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
    """Fill ``sec`` (see the module docstring)."""
    s = ctx.settings
    cases = _cases(ctx)
    done = []
    for key, label, path, model, law in cases:
        with sec.part(f"verification of {label}"):
            ctx.step(f"stability: verify {key}")
            result = verify(
                path,
                law,
                {"mu": 1.0},
                model,
                samples=s.verify_samples,
                montecarlo_cases=s.mc_cases,
                montecarlo_duration=s.mc_duration_s,
            )
            data = result.to_dict()
            data["label"] = label
            sec.put(["verification", key], data)
            done.append(key)
    region = None
    if done:
        first = done[0]
        threshold = (sec.value(["verification", first, "composite"]) or {}).get("local_mu_threshold")
        if threshold:
            with sec.part("region estimate above the local μ threshold"):
                ctx.step("stability: region estimate")
                key, label, path, model, law = next(c for c in cases if c[0] == first)
                mu = float(f"{2 * threshold:.2g}")
                result = verify(path, law, {"mu": mu}, model, samples=s.verify_samples, montecarlo_cases=0)
                region = result.to_dict()
                sec.put(["region_above_threshold"], {"case": first, "mu": mu, "threshold": threshold, **region})
    _headline(sec, done)
    _tables(sec, done)
    if region is not None:
        _region(sec)
    for key in done[:1]:
        sec.details(f"Verdict text of {sec.value(['verification', key, 'label'])} (from results.json)")
        sec.code(sec.value(["verification", key, "verdict"]), title="verify verdict")
        sec.end()
    with sec.part("stability map"):
        ctx.step("stability: sweep map")
        _maps(ctx, sec)


def _counts(statuses: dict[str, str]) -> dict[str, int]:
    """How many statuses are certified, counterexamples, and empirical ("no violation in N samples ...")."""
    certified = sum(1 for v in statuses.values() if v == STATUS_CERTIFIED)
    counter = sum(1 for v in statuses.values() if v == STATUS_COUNTEREXAMPLE)
    return {"certified": certified, "counterexample": counter, "no_violation_sampled": len(statuses) - certified - counter}


def _headline(sec: Section, done: list[str]) -> None:
    if not done:
        return
    sec.h3("What holds and what does not")
    claims = {part: {k: sec.value(["verification", k, part, "status"]) for k in done} for part in ("composite", "manifold", "reaching")}
    proven = [
        k for k in done if (sec.value(["verification", k, "composite"]).get("counterexample") or {}).get("proven_by_interval_arithmetic")
    ]
    sec.put(["summary"], {"cases": len(done), "proven_counterexamples": len(proven), **{p: _counts(v) for p, v in claims.items()}})
    n = sec.value(["summary"])
    if n["composite"]["counterexample"]:
        sec.p(
            "Theorem 1 fails off the manifold: the composite V (V₁ + μχ̃²/2) has V̇ > 0 at a counterexample on {} of {} cases "
            "({} of them proven with interval arithmetic). The proof's step 'eė < 0 from Proposition 1' uses ė on the manifold "
            "χ = χ_d; off it eė can be positive.",
            sec.cell(["summary", "composite", "counterexample"], "int"),
            sec.cell(["summary", "cases"], "int"),
            sec.cell(["summary", "proven_counterexamples"], "int"),
            kind="warning",
        )
    else:
        sec.p(
            "Theorem 1's composite V̇: no counterexample found on any of the {} cases (sampled: empirical, not a proof).",
            sec.cell(["summary", "cases"], "int"),
        )
    for part, text in (
        ("manifold", "Proposition 1 on the manifold χ = χ_d"),
        ("reaching", "Reaching condition, dχ̃/dt = −η·switch(χ̃/ε) (certified = an exact symbolic identity of the generated closed loop)"),
    ):
        sec.p(
            text + ": certified on {}, no violation in the samples (empirical) on {}, counterexample on {} — of {} cases.",
            sec.cell(["summary", part, "certified"], "int"),
            sec.cell(["summary", part, "no_violation_sampled"], "int"),
            sec.cell(["summary", part, "counterexample"], "int"),
            sec.cell(["summary", "cases"], "int"),
            kind="finding" if n[part]["counterexample"] == 0 else "warning",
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
            "certificate",
            "reaching (18)",
            "region c",
            "local μ threshold",
        ],
        column_css=["", "", "num", "num", "", "", "", "num", "num"],
    )
    for key in done:
        base = ["verification", key]
        statuses = {part: sec.value([*base, part, "status"]) for part in ("composite", "manifold", "reaching")}
        table.add(
            [
                sec.cell([*base, "label"], "text"),
                sec.cell([*base, "composite", "status"], "text", "bad" if statuses["composite"] == STATUS_COUNTEREXAMPLE else ""),
                sec.cell_if([*base, "composite", "max_vdot"], "g4"),
                sec.cell_if([*base, "composite", "violation_fraction"], "pct1"),
                sec.cell([*base, "manifold", "status"], "text", "good" if statuses["manifold"] == STATUS_CERTIFIED else ""),
                sec.cell_if([*base, "manifold", "certificate", "status"], "text", default="not attempted"),
                sec.cell([*base, "reaching", "status"], "text", "good" if statuses["reaching"] == STATUS_CERTIFIED else ""),
                sec.cell_if([*base, "composite", "region", "c"], "g3"),
                sec.cell_if([*base, "composite", "local_mu_threshold"], "g4"),
            ]
        )
    table.caption = (
        "Region c: the largest level of V inside the box below every violation found (with μ = 1 below the local threshold, "
        "violations reach the origin and c is ~0). Local μ threshold: V is a Lyapunov function near the origin only for μ above it. "
        "— : not reported by this check (curves are verified over (x, y, χ) by acvf_design.analysis.verify.curves, guard regions excluded)."
    )
    sec.table(table)
    table = Table(
        ["case", "x (m)", "y (m)", "χ (deg)", "e (m)", "χ̃ (deg)", "V̇", "e·ė", "μ·V̇₂", "V̇₁ on S at same (x, e)", "proven (interval)"],
        column_css=["", "num", "num", "num", "num", "num", "num", "num", "num", "num", ""],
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
            ]
        )
    if table.rows:
        table.caption = "Counterexamples to Theorem 1 (the worst sample refined with IPOPT, V̇ enclosed in interval arithmetic)."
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


def _region(sec: Section) -> None:
    base = ["region_above_threshold"]
    sec.p(
        "Region estimate above the local threshold: with μ = {} (twice the threshold {}) on {}, the composite check gives "
        "'{}', and the largest violation-free level is c = {} ({}).",
        sec.cell([*base, "mu"], "g3"),
        sec.cell([*base, "threshold"], "g4"),
        sec.cell([*base, "case"], "text"),
        sec.cell([*base, "status"], "text"),
        sec.cell([*base, "composite", "region", "c"], "g4"),
        sec.cell([*base, "composite", "region", "limited_by"], "text"),
    )


def readable_annotations(fig: Any) -> Any:
    """Put the numbers printed on heat-map cells on a light box, so they read on light and dark cells alike."""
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
