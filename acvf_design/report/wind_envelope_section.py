"""The wind-envelope section: every law in winds from calm air up to 1.5 × the airspeed, flown in the heading form.

The runs are :func:`acvf_design.studies.wind_envelope.wind_envelope` (the study's ratios, directions, bank limit,
drift limit and growth test) on the report's path: the Table I sinusoid at its airspeed, or the user's explicit path
from the user's start. This section sizes them (:data:`FULL`, :data:`QUICK`: laws, horizon, step) and renders them.
Every sentence is built from the runs' drift, growth and along-track progress and from each wind's holdability
(:func:`~acvf_design.studies.wind_envelope.path_holdable`), never written in advance.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

from acvf_design.report.config import QUICK_LAWS, Context
from acvf_design.report.section import Section
from acvf_design.report.tables import Table
from acvf_design.sim.scenarios import load_scenario
from acvf_design.studies.wind_envelope import BANK_LIMIT_DEG, DIRECTIONS_DEG, RATIOS, SAMPLE_DT, wind_envelope


@dataclass(frozen=True)
class Sizes:
    """How much of the envelope a report flies.

    Attributes
    ----------
    laws
        The laws (``None``: every registered law).
    duration_s
        Horizon of each run (s).
    dt
        RK4 step (s).
    directions_deg
        Wind directions (degrees, toward).

    Examples
    --------
    >>> QUICK.laws, FULL.duration_s
    (('proposed', 'gvf'), 60.0)
    """

    laws: tuple[str, ...] | None
    duration_s: float
    dt: float
    directions_deg: tuple[float, ...] = DIRECTIONS_DEG


#: The full report: every law, the study's 60 s horizon at a 20 ms step (its verdicts are the study's at 10 ms).
FULL = Sizes(None, 60.0, 0.02)
#: The quick report: two laws, a 30 s horizon.
QUICK = Sizes(QUICK_LAWS, 30.0, 0.02)


def build(ctx: Context, sec: Section) -> None:
    """Fly and render the envelope (see the module docstring).

    Parameters
    ----------
    ctx
        The report build (its options and quick mode).
    sec
        The section to fill.

    Examples
    --------
    >>> from acvf_design.report.build import SECTIONS
    >>> [key for key, _title, builder in SECTIONS if builder is build]
    ['wind_envelope']
    """
    sizes = QUICK if ctx.settings.quick else FULL
    if ctx.options.user is not None:
        u = ctx.options.user
        path, airspeed, start = u.spec(), u.model.airspeed, (u.start[0], u.start[1])
    else:
        sc = load_scenario("table1")
        path, airspeed, start = sc.path, sc.model.airspeed, (sc.start[0], sc.start[1])
    with sec.part("Wind envelope"):
        ctx.step("wind envelope")
        env = wind_envelope(
            path,
            None if sizes.laws is None else list(sizes.laws),
            airspeed,
            RATIOS,
            sizes.directions_deg,
            BANK_LIMIT_DEG,
            start,
            sizes.duration_s,
            sizes.dt,
            SAMPLE_DT,
        )
        sec.put(["sizes"], {**asdict(sizes), "quick": ctx.settings.quick})
        sec.put(["envelope"], env.to_dict())
        _setup(sec)
        _drift_table(sec)
        sec.figure(
            env.plot(),
            "drift",
            "Left: each law's worst drift over the wind directions (max |e| over the last half of the run; log scale, a drift below "
            "1 mm drawn at 1 mm; dashed: the drift limit). Right: each law's least mean ground speed along +x over the last half "
            "(below zero: blown back along the path). Dotted: w = v_a, where the heading form takes over.",
        )
        _verdicts(sec)
        _findings(sec)
        _top_ratio(sec)
        _holdability(sec)
        _failures(sec)


def _setup(sec: Section) -> None:
    e = ["envelope"]
    sec.p(
        "Every law on y = {} at v_a = {} m/s with a {}° bank limit, from ({}, {}) m on the course the wind allows nearest the path's "
        "tangent there, in winds of w/v_a from 0 to {} toward each of the directions below (degrees from the path's mean direction "
        "+x); {} s per run, RK4 at {} s, |e| sampled every {} s. From w = v_a up the vehicle is flown in the heading form: its state "
        "is the air-relative heading ψ and each law's command is flown as a coordinated turn at a limited bank, the course and "
        "ground speed following from ψ and the wind.",
        sec.cell([*e, "path"], "text"),
        sec.cell([*e, "airspeed"], "g4"),
        sec.cell([*e, "bank_limit_deg"], "g3"),
        sec.cell([*e, "start", "x"], "g4"),
        sec.cell([*e, "start", "y"], "g4"),
        sec.cell([*e, "ratios", len(sec.value([*e, "ratios"])) - 1], "g3"),
        sec.cell([*e, "duration_s"], "g4"),
        sec.cell([*e, "dt"], "g3"),
        sec.cell([*e, "sample_dt"], "g3"),
    )
    sec.p(
        "Drift: max |e| over the last half of a run. Bounded: the run flew to the end, its drift is at most {} m and it is not "
        "growing (e keeps one sign over the last quarter while its max |e| there exceeds {} × the third quarter's plus the {} m "
        "settling band).",
        sec.cell([*e, "drift_limit_m"], "g3"),
        sec.cell([*e, "growth_limit"], "g3"),
        sec.cell([*e, "band_m"], "g3"),
    )


def _drift_table(sec: Section) -> None:
    data = sec.value(["envelope"])
    ratios = data["ratios"]
    table = Table(["law", *[f"{r:g}" for r in ratios]], column_css=["", *["num"] * len(ratios)], groups=[("", 1), ("w / v_a", len(ratios))])
    for law in data["laws"]:
        cells: list[Any] = [law]
        for i, worst in enumerate(data["worst"][law]):
            path = ["envelope", "worst", law, i, "drift_m"]
            if worst["drift_m"] is None:
                cells.append("failed")
            else:
                cells.append(sec.cell(path, "f1", "" if worst["bounded"] else "bad"))
        table.add(cells)
    table.caption = (
        "Worst drift over the wind directions (m), per law and wind speed. Marked: not bounded in at least one direction "
        "(drift above the limit, growing, or a run that failed)."
    )
    sec.h3("Drift, worst over the wind directions")
    sec.table(table)


def _verdicts(sec: Section) -> None:
    data = sec.value(["envelope"])
    top = data["ratios"][-1]
    table = Table(
        ["law", "bounded in every direction up to w/v_a", "bounded where the path can be held", f"worst drift at {top:g} (m)", "toward (°)"],
        column_css=["", "num", "num", "num", "num"],
    )
    for law in data["laws"]:
        v = ["envelope", "verdicts", law]
        verdict = sec.value(v)
        sec.put([*v, "bounded_in_holdable_text"], f"{verdict['bounded_in_holdable']} of {verdict['holdable_winds']}")
        table.add(
            [
                law,
                sec.cell([*v, "bounded_up_to"], "g3") if verdict["bounded_up_to"] is not None else "none",
                sec.cell([*v, "bounded_in_holdable_text"], "text"),
                sec.cell([*v, "worst_at_top", "drift_m"], "f1"),
                sec.cell([*v, "worst_at_top", "direction_deg"], "g4"),
            ]
        )
    table.caption = (
        "Bounded in every direction up to: the largest w/v_a of the grid up to which every run of the law is bounded. Where the path "
        "can be held: of the winds in which a vehicle of this model could fly the path exactly (forward or backward: a course "
        "along it the wind allows and a bank within the limit for its curvature, at every point), those the law keeps bounded."
    )
    sec.h3("Which laws keep a bounded drift")
    sec.table(table)


def _findings(sec: Section) -> None:
    data = sec.value(["envelope"])
    verdicts = data["verdicts"]
    laws = data["laws"]
    ratios = data["ratios"]
    groups: dict[float | None, list[str]] = {}
    for law in laws:
        groups.setdefault(verdicts[law]["bounded_up_to"], []).append(law)
    ordered = sorted(groups.items(), key=lambda item: -1.0 if item[0] is None else item[0], reverse=True)
    sec.put(["findings", "groups"], [{"ratio": ratio, "laws": ", ".join(members)} for ratio, members in ordered])
    parts, cells = [], []
    for i, (ratio, _members) in enumerate(ordered):
        if ratio is None:
            parts.append("not even in calm air for {}")
            cells.append(sec.cell(["findings", "groups", i, "laws"], "text"))
        else:
            parts.append("up to w/v_a = {} for {}")
            cells += [sec.cell(["findings", "groups", i, "ratio"], "g3"), sec.cell(["findings", "groups", i, "laws"], "text")]
    sec.p("Bounded drift in every wind direction: " + "; ".join(parts) + ".", *cells, kind="finding")

    holdable = data["holdable"]
    unholdable = [h for h in holdable if h["holdable"] is None]
    if unholdable:
        first = min(h["ratio"] for h in unholdable)
        sec.put(["findings", "unholdable"], {"winds": len(unholdable), "of": len(holdable), "from_ratio": first})
        at_first = next(i for i, h in enumerate(holdable) if h["holdable"] is None and h["ratio"] == first)
        sec.p(
            "No vehicle of this model can hold the path exactly in {} of the {} winds, from w/v_a = {} on (the first: toward {}°, "
            "{}); there no law can bring the error to zero, and a bounded drift is the most any law can keep.",
            sec.cell(["findings", "unholdable", "winds"], "int"),
            sec.cell(["findings", "unholdable", "of"], "int"),
            sec.cell(["findings", "unholdable", "from_ratio"], "g3"),
            sec.cell(["envelope", "holdable", at_first, "direction_deg"], "g4"),
            sec.cell(["envelope", "holdable", at_first, "reason"], "text"),
            kind="finding",
        )
    best = max(verdicts[law]["bounded_in_holdable"] for law in laws)
    leaders = [law for law in laws if verdicts[law]["bounded_in_holdable"] == best]
    sec.put(["findings", "holdable"], {"best": best, "laws": ", ".join(leaders), "winds": verdicts[leaders[0]]["holdable_winds"]})
    sec.p(
        "Where the path can be held, {} " + ("keeps" if len(leaders) == 1 else "keep") + " a bounded drift in the most winds: {} of {}.",
        sec.cell(["findings", "holdable", "laws"], "text"),
        sec.cell(["findings", "holdable", "best"], "int"),
        sec.cell(["findings", "holdable", "winds"], "int"),
        kind="finding",
    )

    top = ratios[-1]
    worst = [(verdicts[law]["worst_at_top"]["drift_m"], law) for law in laws if verdicts[law]["worst_at_top"]["drift_m"] is not None]
    if worst:
        low, high = min(worst), max(worst)
        runs = [r for r in data["runs"] if r["ratio"] == top]
        bounded = sorted({f"{r['law']} toward {r['direction_deg']:g}°" for r in runs if r["bounded"]})
        sec.put(
            ["findings", "top"],
            {
                "ratio": top,
                "least": low[0],
                "least_law": low[1],
                "most": high[0],
                "most_law": high[1],
                "blown_back": sum(r["blown_back"] for r in runs),
                "runs": len(runs),
                "bounded": "; ".join(bounded) if bounded else "none",
            },
        )
        t = ["findings", "top"]
        verb = "is" if sec.value([*t, "blown_back"]) == 1 else "are"
        sec.p(
            "At w/v_a = {} the worst drift over the directions ranges from {} m ({}) to {} m ({}); {} of the {} runs " + verb + " blown "
            "back along the path. Bounded runs there: {}.",
            sec.cell([*t, "ratio"], "g3"),
            sec.cell([*t, "least"], "f1"),
            sec.cell([*t, "least_law"], "text"),
            sec.cell([*t, "most"], "f1"),
            sec.cell([*t, "most_law"], "text"),
            sec.cell([*t, "blown_back"], "int"),
            sec.cell([*t, "runs"], "int"),
            sec.cell([*t, "bounded"], "text"),
            kind="finding",
        )


def _top_ratio(sec: Section) -> None:
    data = sec.value(["envelope"])
    top = data["ratios"][-1]
    directions = data["directions_deg"]
    table = Table(
        ["law", *[c for d in directions for c in (f"drift {d:g}° (m)", f"v along {d:g}° (m/s)", f"tail {d:g}°")]],
        column_css=["", *["num", "num", ""] * len(directions)],
    )
    for law in data["laws"]:
        cells: list[Any] = [law]
        for d in directions:
            i = next(j for j, r in enumerate(data["runs"]) if r["law"] == law and r["ratio"] == top and r["direction_deg"] == d)
            base = ["envelope", "runs", i]
            css = "" if data["runs"][i]["bounded"] else "bad"
            cells += [sec.cell_if([*base, "drift_m"], "f1", css), sec.cell_if([*base, "progress_mps"], "f1"), sec.cell([*base, "tail"], "text")]
        table.add(cells)
    table.caption = (
        f"At w/v_a = {top:g}, per wind direction: the drift, the mean ground speed along +x over the last half (v along; negative: "
        "blown back) and the tail (settled: within the settling band to the end; drifting off: growing; oscillating: e changes "
        "sign over the last half; offset: it keeps one sign)."
    )
    sec.details(f"Every direction at w/v_a = {top:g}")
    sec.table(table)
    sec.end()


def _holdability(sec: Section) -> None:
    data = sec.value(["envelope"])
    ratios, directions = data["ratios"], data["directions_deg"]
    table = Table(["toward", *[f"{r:g}" for r in ratios]], column_css=["", *[""] * len(ratios)], groups=[("", 1), ("w / v_a", len(ratios))])
    for d in directions:
        cells: list[Any] = [f"{d:g}°"]
        for r in ratios:
            i = next(j for j, h in enumerate(data["holdable"]) if h["ratio"] == r and h["direction_deg"] == d)
            way = data["holdable"][i]["holdable"]
            cells.append(sec.cell(["envelope", "holdable", i, "holdable"], "text") if way is not None else "no")
        table.add(cells)
    table.caption = (
        "Whether a vehicle of this model could fly the path exactly in each wind: forward (along +x), backward, or no "
        "(results.json gives the reason: a cross wind above the airspeed, a wind against the path at least as fast as the airspeed, "
        "or a bank above the limit for the path's curvature at that ground speed)."
    )
    sec.details("Where the path can be held at all")
    sec.table(table)
    sec.end()


def _failures(sec: Section) -> None:
    data = sec.value(["envelope"])
    for law, why in data["errors"].items():
        sec.put(["findings", "errors", law], {"law": law, "why": why})
        base = ["findings", "errors", law]
        sec.p("{} could not be flown on this path: {}", sec.cell([*base, "law"], "text"), sec.cell([*base, "why"], "text"), kind="warning")
    failed = [i for i, r in enumerate(data["runs"]) if r["failure"] is not None]
    sec.put(["findings", "failed_runs"], len(failed))
    sec.put(["findings", "runs"], len(data["runs"]))
    if not failed:
        sec.p(
            "Every one of the {} runs flew to the end: no law is undefined anywhere in this envelope.",
            sec.cell(["findings", "runs"], "int"),
            kind="note",
        )
        return
    table = Table(["law", "w / v_a", "toward (°)", "why"], column_css=["", "num", "num", ""])
    for i in failed:
        base = ["envelope", "runs", i]
        table.add(
            [sec.cell([*base, "law"], "text"), sec.cell([*base, "ratio"], "g3"), sec.cell([*base, "direction_deg"], "g4"), sec.cell([*base, "failure"], "text")]
        )
    table.caption = "Runs that stopped, each with its one-line reason."
    sec.p("{} of the {} runs stopped:", sec.cell(["findings", "failed_runs"], "int"), sec.cell(["findings", "runs"], "int"), kind="warning")
    sec.table(table)


__all__ = ["FULL", "QUICK", "Sizes", "build"]
