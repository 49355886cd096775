"""The "At a glance" block at the top of the page: the verdict, computed from the other sections' results.

Every sentence is built here from numbers the other sections stored (their entries of ``results.json``);
the numbers are copied into this section's data first, so each one on the page points at
``glance.*`` in ``results.json`` and from there names the section it came from (``source``). A section
that was not run (quick mode) or failed leaves its sentence out and says so; nothing here is fixed prose
about a result.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from acvf_design.report.config import Context
from acvf_design.report.section import Section

#: How the page names the scenarios it quotes.
_SCENARIO_NAMES = {"table1": "Table I", "polynomial2": "Polynomial case 2", "user": "Your path"}

#: Sections this block reads, in the order its sentences appear.
READS = ("tuned", "reproduction", "optimality", "stability", "montecarlo_laws", "sixdof", "wind_envelope")


def _dig(data: Any, path: Sequence[str | int], default: Any = None) -> Any:
    """``data[path[0]][path[1]]...``, or ``default`` where any step is missing."""
    node = data
    for part in path:
        try:
            node = node[int(part)] if isinstance(node, list) else node[part]
        except (KeyError, IndexError, TypeError, ValueError):
            return default
    return node


def build(ctx: Context, sec: Section) -> None:
    """Fill the block from ``ctx.results`` (run after every section it reads).

    Parameters
    ----------
    ctx
        The report build (its options, study sizes and the runs other sections flew).
    sec
        The section to fill.

    Examples
    --------
    >>> from acvf_design.report.build import SECTIONS
    >>> [key for key, _title, builder in SECTIONS if builder is build]
    ['glance']
    """
    results = ctx.results
    missing = [key for key in READS if _usable(results.get(key)) is None]
    sec.put(["sections_read"], [key for key in READS if key not in missing])
    for part in (_tuned, _reproduction, _optimality, _stability, _failures, _prediction, _airframe, _wind_envelope):
        with sec.part(part.__name__.strip("_")):
            part(sec, results)
    if missing:
        sec.put(["sections_missing"], missing)
        sec.p("Not in this run (quick mode, not applicable, or failed): " + ", ".join(missing) + ".", kind="note")


def _usable(entry: Mapping[str, Any] | None) -> Mapping[str, Any] | None:
    if not isinstance(entry, Mapping) or entry.get("status") == "failed":
        return None
    return entry


def _tuned(sec: Section, results: Mapping[str, Any]) -> None:
    """Which law is cheapest at equal settle-by with every law tuned, and against the best found."""
    summaries = _dig(_usable(results.get("tuned")), ["summary"], {})
    bank = _dig(results, ["tuned", "bank_limit_deg"])
    for scenario, summary in summaries.items():
        base = ["tuned", scenario]
        title = _SCENARIO_NAMES.get(scenario, scenario)
        sec.put(base, {"source": f"tuned.summary.{scenario}", "scenario": title, "bank_limit_deg": bank, **summary})
        template = "{}, every law tuned the same way (settled by {} s, bank within {}°): the cheapest is {} at {} m²/s³"
        cells = [sec.cell([*base, "scenario"], "text"), sec.cell([*base, "settle_by_s"], "g4"), sec.cell([*base, "bank_limit_deg"], "g4")]
        cells += [sec.cell([*base, "cheapest_law"], "text"), sec.cell([*base, "cheapest_effort"], "f1")]
        if summary.get("cheapest_over_best_found") is not None:
            template += ", {} the best-found minimum effort (so at least that far above the true optimum)"
            cells.append(sec.cell([*base, "cheapest_over_best_found"], "x2"))
        if summary.get("runner_up_law") is not None:
            template += "; next {}, {} dearer; the {} of {} laws that meet the constraints lie within {} of the cheapest"
            cells += [sec.cell([*base, "runner_up_law"], "text"), sec.cell([*base, "margin_over_runner_up"], "pct1")]
            cells += [sec.cell([*base, "laws_meeting"], "int"), sec.cell([*base, "laws"], "int"), sec.cell([*base, "spread_over_cheapest"], "pct1")]
        sec.p(template + ".", *cells, kind="finding")


def _reproduction(sec: Section, results: Mapping[str, Any]) -> None:
    """How many of Table I's published numbers reproduce, and which do not."""
    rep = _usable(results.get("reproduction"))
    laws = _dig(rep, ["table1", "laws"])
    if not laws:
        return
    cells, misses = 0, []
    reproduced = 0
    for law, entry in laws.items():
        if entry.get("reconstruction"):
            continue
        for quantity in ("settling_time_s", "control_effort"):
            q = entry.get(quantity) or {}
            if q.get("paper") is None:
                continue
            cells += 1
            if q.get("reproduces"):
                reproduced += 1
            else:
                misses.append({"law": law, "quantity": quantity, "paper": q.get("paper"), "toolkit": q.get("toolkit")})
    base = ["reproduction"]
    sec.put(base, {"source": "reproduction.table1.laws", "published_numbers": cells, "reproduced": reproduced, "not_reproduced": misses})
    text = "Table I with the paper's gains: {} of {} published numbers (laws whose formula is published) reproduce within tolerance"
    if misses:
        text += "; not: " + "; ".join(f"{m['law']} {m['quantity'].replace('_s', '').replace('_', ' ')} (paper {m['paper']:g}, here {_g(m['toolkit'])})" for m in misses)
        text += " — the Reproduction section says why"
    sec.p(text + ".", sec.cell([*base, "reproduced"], "int"), sec.cell([*base, "published_numbers"], "int"))


def _optimality(sec: Section, results: Mapping[str, Any]) -> None:
    """The proposed law (paper's gains) against the best-found minimum effort at its own settling time."""
    opt = _usable(results.get("optimality"))
    rows = _dig(opt, ["table1", "laws"], [])
    row = next((r for r in rows if r.get("law") == "proposed" and r.get("effort_over_best_found") is not None), None)
    if row is None:
        return
    base = ["optimality"]
    sec.put(base, {"source": "optimality.table1.laws", **{k: row.get(k) for k in ("settling_time_s", "control_effort", "bound_at_settling", "effort_over_best_found")}})
    sec.p(
        "With the paper's gains on Table I the proposed law settles in {} s at {} m²/s³: {}× the best-found minimum effort for settling "
        "by then ({} m²/s³, a local optimum of the OCP), so at least {}× the true optimum.",
        sec.cell([*base, "settling_time_s"], "f2"),
        sec.cell([*base, "control_effort"], "f1"),
        sec.cell([*base, "effort_over_best_found"], "f2"),
        sec.cell([*base, "bound_at_settling"], "f1"),
        sec.cell([*base, "effort_over_best_found"], "f2"),
    )


def _stability(sec: Section, results: Mapping[str, Any]) -> None:
    """What the stability checks proved and what they refuted."""
    summary = _dig(_usable(results.get("stability")), ["summary"])
    if not summary or not summary.get("cases"):
        return
    base = ["stability"]
    facts = {
        "source": "stability.summary",
        "cases": summary["cases"],
        "cascade_proven": _dig(summary, ["cascade", "certified"], 0),
        "manifold_proven": _dig(summary, ["manifold", "certified"], 0),
        "reaching_proven": _dig(summary, ["reaching", "certified"], 0),
        "composite_counterexamples": _dig(summary, ["composite", "counterexample"], 0),
        "runs_from_counterexample": summary.get("runs_from_counterexample", 0),
        "runs_from_counterexample_settled": summary.get("runs_from_counterexample_settled", 0),
    }
    sec.put(base, facts)
    text = (
        "Stability, on {} paper cases: convergence proven by the cascade argument on {}, Proposition 1 proven on {}, the reaching "
        "condition proven on {}"
    )
    cells = [sec.cell([*base, k], "int") for k in ("cases", "cascade_proven", "manifold_proven", "reaching_proven")]
    if facts["composite_counterexamples"]:
        text += (
            "; Theorem 1's proof step V̇ < 0 fails on {} (a counterexample to V̇ < 0, not to convergence: {} of {} runs from those "
            "states settle)"
        )
        cells += [sec.cell([*base, k], "int") for k in ("composite_counterexamples", "runs_from_counterexample_settled", "runs_from_counterexample")]
    sec.p(text + ".", *cells, kind="finding")


def _failures(sec: Section, results: Mapping[str, Any]) -> None:
    """Where the proposed law fails to settle in the per-law Monte Carlo (strong wind), and why: one sentence per model."""
    models = _dig(_usable(results.get("montecarlo_laws")), ["models"], {})
    for model, data in models.items():
        runs = [r for r in data.get("runs", []) if r.get("law") == "proposed" and r.get("unsettled")]
        if not runs:
            continue
        base = ["falls_short", model]
        latest = [r.get("latest_extended_settling_s") for r in runs]
        facts = {
            "source": f"montecarlo_laws.models.{model}",
            "model": data.get("label", model),
            "winds": [
                {"wind": _dig(r, ["wind", "label"]), "settled": r.get("settled"), "starts": r.get("starts"), "tail_time_constant_s": r.get("tail_time_constant_s")}
                for r in runs
            ],
            "all_slow": all(_dig(r, ["classes", "slow"], 0) == r["unsettled"] for r in runs) and None not in latest,
            "latest_extended_settling_s": max((t for t in latest if t is not None), default=None),
            "extended_horizon_s": data.get("extended_horizon_s"),
        }
        sec.put(base, facts)
        parts, cells = [], [sec.cell([*base, "model"], "text")]
        for i in range(len(runs)):
            parts.append("{} of {} in {}")
            cells += [sec.cell([*base, "winds", i, k], f) for k, f in (("settled", "int"), ("starts", "int"), ("wind", "text"))]
        text = "Where the proposed law falls short, {}: of the random starts, " + "; ".join(parts) + " settle within the horizon"
        if facts["all_slow"]:
            text += "; every other one settles by {} s: slow, not unstable (near the path the error decays with time constant 1/(k·v_g) = {} s in the slowest wind)"
            slowest = max(range(len(runs)), key=lambda i: facts["winds"][i]["tail_time_constant_s"] or 0.0)
            cells += [sec.cell([*base, "latest_extended_settling_s"], "f1"), sec.cell([*base, "winds", slowest, "tail_time_constant_s"], "f1")]
        else:
            text += "; some do not settle by {} s either (the Monte Carlo section classifies them)"
            cells.append(sec.cell([*base, "extended_horizon_s"], "g4"))
        sec.p(text + ".", *cells, kind="warning")


def _airframe(sec: Section, results: Mapping[str, Any]) -> None:
    """How far the kinematic conclusions carry over to the 6-DoF airframe."""
    carry = _dig(_usable(results.get("sixdof")), ["table1", "carry_over"])
    if not carry or not carry.get("statement"):
        return
    sec.put(["airframe"], {"source": "sixdof.table1.carry_over", "statement": carry["statement"]})
    sec.p("On a 6-DoF airframe (JSBSim): {}", sec.cell(["airframe", "statement"], "text"))


def _prediction(sec: Section, results: Mapping[str, Any]) -> None:
    """Whether the identified vehicle model predicts the airframe (settling to ±2 m), beside the kinematic model."""
    prediction = _dig(_usable(results.get("sixdof")), ["table1", "prediction"])
    bands = _dig(prediction, ["bands", "2m"])
    if not bands or bands.get("predicted") is None or bands.get("kinematic") is None:
        return
    base = ["prediction"]
    facts = {"source": "sixdof.table1.prediction", "target_met": bool(prediction.get("target_met"))}
    for model in ("predicted", "kinematic"):
        m = bands[model]
        facts[model] = {"spearman": m.get("spearman"), "within": len(m.get("within") or []), "settled_airframe": len(m.get("settled_airframe") or [])}
    sec.put(base, facts)
    verdict = "meets" if facts["target_met"] else "does not meet"
    sec.p(
        "Does the design model predict the airframe? The vehicle model identified on JSBSim's J3Cub (acvf identify) "
        + verdict
        + " the target (ρ ≥ 0.8, ≥ 80 % of the settling laws within 15 %): ranking by settling time to ±2 m, Spearman ρ {} "
        "(kinematic model {}); {} of {} laws that settle on the airframe within 15 % of its time (kinematic {}).",
        sec.cell([*base, "predicted", "spearman"], "f2"),
        sec.cell([*base, "kinematic", "spearman"], "f2"),
        sec.cell([*base, "predicted", "within"], "int"),
        sec.cell([*base, "predicted", "settled_airframe"], "int"),
        sec.cell([*base, "kinematic", "within"], "int"),
        kind="finding" if facts["target_met"] else "warning",
    )


def _wind_envelope(sec: Section, results: Mapping[str, Any]) -> None:
    """Up to which wind each law keeps a bounded drift in every direction, from the wind-envelope section."""
    findings = _dig(_usable(results.get("wind_envelope")), ["findings"])
    if not findings or not findings.get("groups"):
        return
    base = ["wind_envelope"]
    sec.put(base, {"source": "wind_envelope.findings", "groups": findings["groups"], "unholdable": findings.get("unholdable")})
    parts = ["up to w/v_a = {} for {}" for _ in findings["groups"]]
    cells = []
    for i in range(len(findings["groups"])):
        cells += [sec.cell([*base, "groups", i, "ratio"], "g3"), sec.cell([*base, "groups", i, "laws"], "text")]
    text = "Winds up to 1.5 × the airspeed: bounded drift in every wind direction " + "; ".join(parts)
    if findings.get("unholdable"):
        text += "; from w = v_a up no vehicle of this model can hold the path in {} of the {} winds"
        cells += [sec.cell([*base, "unholdable", "winds"], "int"), sec.cell([*base, "unholdable", "of"], "int")]
    sec.p(text + ".", *cells)


def _g(value: Any) -> str:
    return "—" if value is None else f"{value:.4g}"


__all__ = ["READS", "build"]
