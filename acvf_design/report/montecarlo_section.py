"""The per-law Monte Carlo section: every law from the same random starts in the same winds, and why starts fail.

The runs are :func:`acvf_design.studies.montecarlo_laws.monte_carlo_model` (the study's start box, seed, step and
models); this section sizes them (laws, winds, starts, horizon) and renders them. The sentences below are built from
the failure classes and from the start's error and along-track ground speed, never written in advance.
"""

from __future__ import annotations

from typing import Any

from acvf_design.laws import get_law
from acvf_design.report.config import QUICK_LAWS, Context
from acvf_design.report.section import Section
from acvf_design.report.tables import Table
from acvf_design.sim.scenarios import load_scenario
from acvf_design.studies.montecarlo_laws import LAWS, MODELS, monte_carlo_model, winds


def build(ctx: Context, sec: Section) -> None:
    """Fly and render the Monte Carlo of every law, once per model of the study.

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
    ['montecarlo_laws']
    """
    s = ctx.settings
    if ctx.options.user is not None:
        u = ctx.options.user
        path, airspeed = u.spec(), u.model.airspeed
    else:
        path, airspeed = load_scenario("table1").path, load_scenario("table1").model.airspeed
    laws = QUICK_LAWS if s.quick else LAWS
    wind_cases = winds(s.map_wind_speeds, s.map_wind_directions_deg, calm=0.0 in s.map_wind_speeds or not s.quick)
    for key, label, bank in MODELS:
        with sec.part(f"Monte Carlo, {label}"):
            ctx.step(f"monte carlo: {key}")
            mc = monte_carlo_model(path, airspeed, laws, wind_cases, bank, s.map_starts, s.map_duration_s)
            data = mc.to_dict()
            data["label"] = label
            sec.put(["models", key], data)
            _table(sec, key, label)
            sec.figure(
                mc.plot(),
                key,
                f"{label}: each law's fraction of starts settled against time, per wind (a curve ending below 1: starts that did "
                f"not settle within {mc.duration:g} s). The same {mc.n} starts for every law and wind.",
            )
            _why(sec, key)


def _table(sec: Section, key: str, label: str) -> None:
    data = sec.value(["models", key])
    sec.h3(f"Fraction of starts settled, {label}")
    sec.p(
        "{} scrambled Sobol starts (seed {}) over x ∈ {} m, e ∈ {} m and every course, {} s horizon, RK4 at {} s; each law with its "
        "own gains; the same starts in every wind.",
        sec.cell(["models", key, "starts"], "int"),
        sec.cell(["models", key, "seed"], "int"),
        sec.cell(["models", key, "box", "x"], "text"),
        sec.cell(["models", key, "box", "e"], "text"),
        sec.cell(["models", key, "duration_s"], "g4"),
        sec.cell(["models", key, "dt"], "g3"),
    )
    winds = [w["label"] for w in data["winds"]]
    table = Table(["law", *winds], column_css=["", *["num"] * len(winds)])
    for law in data["laws"]:
        cells: list[Any] = [law]
        for w in winds:
            i = next(j for j, r in enumerate(data["runs"]) if r["law"] == law and r["wind"]["label"] == w)
            cells.append(sec.cell(["models", key, "runs", i, "settled_fraction"], "pct0", "bad" if data["runs"][i]["unsettled"] else ""))
        table.add(cells)
    table.caption = "Settled = |e| ≤ 0.2 m from some time to the end of the horizon."
    sec.table(table)


def _why(sec: Section, key: str) -> None:
    data = sec.value(["models", key])
    failing = [i for i, r in enumerate(data["runs"]) if r["unsettled"]]
    if not failing:
        return
    table = Table(
        [
            "law",
            "wind",
            "not settled",
            "classes",
            f"latest within {data['extended_horizon_s']:g} s (s)",
            "|e₀| settled (m)",
            "|e₀| not (m)",
            "along-track v_g (m/s)",
        ],
        column_css=["", "", "num", "", "num", "num", "num", "num"],
    )
    for i in failing:
        r = data["runs"][i]
        base = ["models", key, "runs", i]
        sec.put([*base, "classes_text"], ", ".join(f"{n} {c}" for c, n in r["classes"].items()))
        table.add(
            [
                sec.cell([*base, "law"], "text"),
                sec.cell([*base, "wind", "label"], "text"),
                sec.cell([*base, "unsettled"], "int"),
                sec.cell([*base, "classes_text"], "text"),
                sec.cell([*base, "latest_extended_settling_s"], "f1"),
                sec.cell([*base, "median_start_error_m", "settled"], "f1"),
                sec.cell([*base, "median_start_error_m", "unsettled"], "f1"),
                sec.cell([*base, "median_along_track_ground_speed_mps", "all"], "f2"),
            ]
        )
    table.caption = (
        "Why starts fail: each unsettled start flown again to the extended horizon and classified — slow (settles there), converging "
        "(|e| still decays), limit cycle, steady offset, diverging (only one start per law and wind is classified from its history; "
        "the rest are 'unclassified'). |e₀|: median start error of the starts that settled and of those that did not. Along-track "
        "v_g: median ground speed along the path's tangent at the starts in that wind."
    )
    sec.details(f"Why starts do not settle ({len(failing)} law/wind pairs)")
    sec.table(table)
    sec.end()
    _proposed_finding(sec, key)


def _proposed_finding(sec: Section, key: str) -> None:
    """A computed sentence for the proposed law in each wind where some of its starts do not settle."""
    data = sec.value(["models", key])
    k = get_law("proposed").params[0].default
    for i, r in enumerate(data["runs"]):
        if r["law"] != "proposed" or not r["unsettled"]:
            continue
        base = ["models", key, "runs", i]
        v = r["median_along_track_ground_speed_mps"]["all"]
        slow = r["classes"].get("slow", 0)
        sec.put([*base, "slow"], slow)
        sec.put([*base, "tail_time_constant_s"], 1.0 / (k * v) if v else None)
        sec.put([*base, "k"], k)
        cells = [
            sec.cell([*base, "wind", "label"], "text"),
            sec.cell([*base, "settled"], "int"),
            sec.cell([*base, "starts"], "int"),
            sec.cell([*base, "unsettled"], "int"),
            sec.cell([*base, "slow"], "int"),
        ]
        text = "Proposed law, {}: {} of {} starts settle within the horizon; of the {} that do not, {} settle by the extended horizon"
        if slow:
            text += " (latest {} s)"
            cells.append(sec.cell([*base, "latest_extended_settling_s"], "f1"))
        text += ": slow, not unstable." if slow == r["unsettled"] else "; the others: {}."
        if slow != r["unsettled"]:
            cells.append(sec.cell([*base, "classes_text"], "text"))
        if v:
            text += " The along-track ground speed is {} m/s in this wind; near the path the error decays like exp(−k v_g t), a time constant 1/(k v_g) = {} s at k = {}."
            cells += [
                sec.cell([*base, "median_along_track_ground_speed_mps", "all"], "f2"),
                sec.cell([*base, "tail_time_constant_s"], "f1"),
                sec.cell([*base, "k"], "g3"),
            ]
        far = r["median_start_error_m"]
        if far["unsettled"] is not None and far["settled"] is not None:
            text += (
                " The starts that miss begin "
                + ("farther from" if far["unsettled"] > far["settled"] else "no farther from")
                + " the path (median |e₀| {} m against {} m)."
            )
            cells += [
                sec.cell([*base, "median_start_error_m", "unsettled"], "f1"),
                sec.cell([*base, "median_start_error_m", "settled"], "f1"),
            ]
        sec.p(text, *cells, kind="finding")


__all__ = ["build"]
