"""The Reproduction section: Table I paper vs toolkit, why what differs differs, and Figs. 3-5.

Every number comes from :mod:`acvf_design.studies.reproduce` (Table I, Figs. 3-5) and
:mod:`acvf_design.studies.sensitivity` (the studies that explain the published numbers that do not reproduce);
the sentences that say what reproduces are built from those results, not typed.
"""

from __future__ import annotations

from typing import Any

from acvf_design.report.config import Context
from acvf_design.report.section import Section
from acvf_design.report.tables import Cell, Table
from acvf_design.studies import reproduce, sensitivity
from acvf_design.studies.paper import FIG5_LAWS

_METRICS = (("settling_time_s", "settling"), ("control_effort", "effort"))


def build(ctx: Context, sec: Section) -> None:
    """Fill the section (see the module docstring).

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
    ['reproduction']
    """
    if ctx.options.mode == "user":
        sec.put(["applies_to"], "the paper's scenarios only")
        sec.p(
            "The reproduction of the paper (Table I, Figs. 3–5) applies to the paper's scenarios only; run "
            "`acvf report --out DIR` without --path to include it. The sections below are about your path.",
            kind="note",
        )
        return
    s = ctx.settings
    if s.quick:
        sec.p(
            "Quick mode: short horizons and reduced grids. These numbers are NOT the paper's comparison "
            "(Table I integrates over 15 s); run without --quick for the reproduction.",
            kind="warning",
        )
    horizon = s.horizon_s
    studies: dict[str, Any] = {}
    with sec.part("Table I"):
        ctx.step("reproduction: Table I")
        studies["table1"] = reproduce.table1(duration=horizon)
        _store_table1(sec, studies["table1"])
    with sec.part("Sensitivity studies"):
        ctx.step("reproduction: sensitivity (Nelson gains)")
        studies["nelson"] = sensitivity.nelson_gains(duration=horizon, kappas=s.nelson_kappas, epss=s.nelson_epss)
        ctx.step("reproduction: sensitivity (chattering)")
        studies["chattering"] = sensitivity.chattering(duration=horizon, epss=s.chatter_epss, sign_dts=s.sign_dts)
        ctx.step("reproduction: sensitivity (effort horizon)")
        studies["horizon"] = sensitivity.horizon(duration=max(s.horizons), horizons=s.horizons)
        ctx.step("reproduction: sensitivity (effort definition)")
        studies["effort_definition"] = sensitivity.effort_definition(duration=horizon)
        ctx.step("reproduction: sensitivity (arcsine reconstructions)")
        studies["arcsine"] = sensitivity.arcsine_reconstructions(duration=horizon, etas=s.arcsine_etas, epss=s.arcsine_epss)
        _store_sensitivity(sec, studies)
    if "table1" in studies:
        _show_table1(sec, studies["table1"])
        if "nelson" in studies:
            _explain(sec)
    figs: dict[str, Any] = {}
    with sec.part("Figs. 3-5"):
        ctx.step("reproduction: Fig. 3")
        figs["fig3"] = reproduce.fig3_parabolic(duration=horizon)
        ctx.step("reproduction: Fig. 4")
        figs["fig4"] = reproduce.fig4_polynomial(duration=horizon)
        ctx.step("reproduction: Fig. 5")
        figs["fig5"] = reproduce.fig5_comparison(duration=horizon)
        _store_figs(sec, figs)
    if "nelson" in studies:
        _show_sensitivity(sec, studies)
    if figs:
        _show_figs(sec, figs)


# ---- Table I -----------------------------------------------------------------------------------------


def _store_table1(sec: Section, study: Any) -> None:
    laws: dict[str, Any] = {}
    for row in study.rows:
        if row["paper"] is None or row["law"] not in FIG5_LAWS:
            continue
        entry = laws.setdefault(row["law"], {"reconstruction": row["reconstruction"], "settled": row["settled"], "error": row["error"]})
        entry[row["metric"]] = {k: row[k] for k in ("paper", "toolkit", "difference", "relative_difference", "reproduces")}
    data = study.data
    sec.put(
        ["table1"],
        {
            "scenario": data["scenario"],
            "duration_s": data["duration"],
            "dt_s": data["dt"],
            "tolerances": data["tolerances"],
            "note": data["note"],
            "laws": laws,
        },
    )
    sec.put(["table1", "laws_in_order"], [law for law in FIG5_LAWS if law in laws])


def _show_table1(sec: Section, study: Any) -> None:
    t = sec.value(["table1"])
    sec.h3("Table I: paper vs toolkit")
    sec.p(
        "Sinusoid y = 10 sin(0.05x) from (−100, −20) m at 90°, v_a = 10 m/s, wind 5 m/s toward 30°, k = 0.12, η = 1, ε = 1; "
        "RK4 with dt = {} s, effort ∫a_u² dt over {} s. A number reproduces when the settling time is within {} s and the "
        "effort within {} of the paper's.",
        sec.cell(["table1", "dt_s"], "g3"),
        sec.cell(["table1", "duration_s"], "g4"),
        sec.cell(["table1", "tolerances", "settling_time_s"], "g3"),
        sec.cell(["table1", "tolerances", "control_effort_relative"], "pct0"),
    )
    table = Table(
        ["law", "paper", "toolkit", "difference", "reproduces", "paper", "toolkit", "difference", "reproduces"],
        column_css=["nowrap", "num", "num", "num", "", "num", "num", "num", ""],
        groups=[("", 1), ("settling time (s)", 4), ("control effort ∫a_u² dt (m²/s³)", 4)],
    )
    for law in t["laws_in_order"]:
        entry = t["laws"][law]
        base = ["table1", "laws", law]
        name = f"{law}* (reconstruction)" if entry["reconstruction"] else law
        cells: list[Cell | str] = [name]
        for metric, _ in _METRICS:
            ok = entry[metric]["reproduces"]
            cells += [
                sec.cell([*base, metric, "paper"], "g6"),
                sec.cell([*base, metric, "toolkit"], "f4" if metric == "settling_time_s" else "f2"),
                sec.cell(
                    [*base, metric, "difference" if metric == "settling_time_s" else "relative_difference"],
                    "f4" if metric == "settling_time_s" else "dpct2",
                ),
                sec.cell([*base, metric, "reproduces"], "yesno", "good" if ok else "bad"),
            ]
        table.add(cells)
    table.caption = "* RECONSTRUCTION: the formula of [19] (Shivam & Ratnoo) is not available; the row is our reconstruction beside the paper's published numbers."
    sec.table(table)
    for stem, fig in study.figures.items():
        sec.figure(fig, stem, "Table I: the paper's published numbers beside the toolkit's (* = reconstruction).")


# ---- sensitivity evidence ----------------------------------------------------------------------------


def _within(value: float | None, target: float, tol: float = 0.01) -> bool:
    return value is not None and abs(value / target - 1.0) <= tol


def _store_sensitivity(sec: Section, studies: dict[str, Any]) -> None:
    nelson = studies["nelson"].data
    paper_nelson = nelson["published"].get("control_effort")
    rows = nelson["rows"]
    sec.put(
        ["sensitivity", "nelson"],
        {
            "published": nelson["published"],
            "dt_s": nelson["dt"],
            "grid_cases": len(rows),
            "resolved_cases": sum(1 for r in rows if r["step_converged"]),
            "converged_effort_range": nelson["converged_effort_range"],
            "matches_published_effort": [
                {k: r[k] for k in ("kappa", "eps", "control_effort", "control_effort_half_step", "rk4_stiffness", "step_converged")}
                for r in rows
                if paper_nelson is not None and _within(r["control_effort"], paper_nelson)
            ],
            "finding": nelson["finding"],
            "rows": rows,
        },
    )
    chat = studies["chattering"].data
    sign_rows = [r for r in chat["rows"] if r["switching"] == "sign"]
    sec.put(
        ["sensitivity", "chattering"],
        {
            "published_effort_matches": chat["published_effort_matches"],
            "sign_law": sign_rows,
            "finding": chat["finding"],
            "rows": chat["rows"],
        },
    )
    hor = studies["horizon"].data
    reach = {r["law"]: r.get("horizon_reaching_paper_effort_s") for r in hor["rows"] if r["horizon_s"] is None}
    sec.put(["sensitivity", "horizon"], {"longest_s": hor["duration"], "horizon_reaching_paper_effort_s": reach, "rows": hor["rows"]})
    eff = studies["effort_definition"].data
    sec.put(
        ["sensitivity", "effort_definition"],
        {"reproduced_within_1_percent": eff["reproduced_within_1_percent"], "rows": eff["rows"]},
    )
    arc = studies["arcsine"].data
    sec.put(
        ["sensitivity", "arcsine"],
        {
            "note": arc["note"],
            "published": arc["published"],
            "settling_time_range_s": arc["settling_time_range_s"],
            "effort_range": arc["effort_range"],
            "rows": arc["rows"],
        },
    )


def _explain(sec: Section) -> None:
    """What reproduces and why not, from the Table I rows and the sensitivity results."""
    t = sec.value(["table1", "laws"])
    sec.h3("What reproduces, and why the rest does not")
    for law in sec.value(["table1", "laws_in_order"]):
        base = ["table1", "laws", law]
        verdict = {m: "reproduces" if t[law][m]["reproduces"] else "does NOT reproduce" for m, _ in _METRICS}
        label = f"{law}* (reconstruction)" if t[law]["reconstruction"] else law
        both = all(t[law][m]["reproduces"] for m, _ in _METRICS)
        sec.p(
            f"{label}: settling time {{}} s against the paper's {{}} s — {verdict['settling_time_s']}; "
            f"effort {{}} m²/s³ against {{}} — {verdict['control_effort']}.",
            sec.cell([*base, "settling_time_s", "toolkit"], "f4"),
            sec.cell([*base, "settling_time_s", "paper"], "g6"),
            sec.cell([*base, "control_effort", "toolkit"], "f2"),
            sec.cell([*base, "control_effort", "paper"], "g6"),
            kind="finding" if both else "warning",
        )
    n = sec.value(["sensitivity", "nelson"])
    if "nelson" in t and not t["nelson"]["control_effort"]["reproduces"]:
        if n["converged_effort_range"] is not None:
            lo, hi = n["converged_effort_range"]
            paper = n["published"].get("control_effort")
            sec.put(["sensitivity", "nelson", "published_within_resolved_range"], paper is not None and lo <= paper <= hi)
            sec.p(
                "Why Nelson's effort differs: the paper does not give Nelson's κ and ε. Over {} (κ, ε) pairs at dt = {} s and dt/2, "
                "the {} resolved runs (RK4 stable inside the boundary layer, κ·dt/ε < 2.785, and halving the step changes the "
                "effort by less than 0.1 %) give efforts between {} and {} m²/s³, against the published {}"
                + (
                    ": the published value lies inside the resolved range."
                    if n["published_within_resolved_range"]
                    else ", outside the resolved range: no resolved (κ, ε) gives it. Efforts beyond the range come only from unresolved runs, where the "
                    "boundary layer is thinner than RK4 resolves at this step (chattering: the number then depends on the step)."
                ),
                sec.cell(["sensitivity", "nelson", "grid_cases"], "int"),
                sec.cell(["sensitivity", "nelson", "dt_s"], "g3"),
                sec.cell(["sensitivity", "nelson", "resolved_cases"], "int"),
                sec.cell(["sensitivity", "nelson", "converged_effort_range", 0], "f1"),
                sec.cell(["sensitivity", "nelson", "converged_effort_range", 1], "f1"),
                sec.cell(["sensitivity", "nelson", "published", "control_effort"], "g6"),
            )
        matches = n["matches_published_effort"]
        resolved = [m for m in matches if m["step_converged"]]
        sec.put(["sensitivity", "nelson", "matches_count"], len(matches))
        sec.put(["sensitivity", "nelson", "matches_resolved_count"], len(resolved))
        if matches:
            sec.p(
                "Runs of the (κ, ε) grid whose effort is within 1 % of the published value: {}; of those, resolved (step-independent): {}.",
                sec.cell(["sensitivity", "nelson", "matches_count"], "int"),
                sec.cell(["sensitivity", "nelson", "matches_resolved_count"], "int"),
            )
        else:
            sec.p(
                "No run of the {}-case (κ, ε) grid comes within 1 % of the published effort.",
                sec.cell(["sensitivity", "nelson", "grid_cases"], "int"),
            )
    chat = sec.value(["sensitivity", "chattering", "published_effort_matches"])
    moved = [
        m
        for m in chat
        if m["control_effort_half_step"] is not None and abs(m["control_effort_half_step"] / m["control_effort"] - 1.0) > 0.01
    ]
    if moved:
        sec.put(["sensitivity", "chattering", "step_dependent_matches"], len(moved))
        sec.p(
            "In the chattering study (ε → 0), {} run(s) land within 1 % of a published effort only at this step: at dt/2 the "
            "same run's effort moves by more than 1 % (table below). A published number matched that way is a property of the "
            "integration step, not of the law.",
            sec.cell(["sensitivity", "chattering", "step_dependent_matches"], "int"),
            kind="note",
        )
    reach = sec.value(["sensitivity", "horizon", "horizon_reaching_paper_effort_s"])
    for law in sec.value(["table1", "laws_in_order"]):
        if law not in reach:
            continue
        if reach[law] is None:
            sec.p(
                f"Horizon: {law}'s effort does not reach its published value within {{}} s of integration.",
                sec.cell(["sensitivity", "horizon", "longest_s"], "g4"),
            )
        else:
            sec.p(
                f"Horizon: {law}'s effort would equal its published value if integrated over {{}} s instead of 15 s.",
                sec.cell(["sensitivity", "horizon", "horizon_reaching_paper_effort_s", law], "f2"),
            )
    repro = sec.value(["sensitivity", "effort_definition", "reproduced_within_1_percent"])
    for definition, laws in repro.items():
        sec.p(
            f"Effort definition a_u = {definition}: reproduces the published effort (within 1 %) of: "
            + (", ".join(laws) if laws else "none of the three laws")
            + "."
        )
    if "arcsine" in t:
        a = sec.value(["sensitivity", "arcsine"])
        if a["settling_time_range_s"] and a["effort_range"]:
            sec.p(
                "The arcsine row is a RECONSTRUCTION (the formula of [19] is not available to this project). Its candidate fields "
                "and (η, ε) give settling times from {} to {} s and efforts from {} to {} m²/s³, against the published {} s and {}: "
                "a reconstruction cannot claim to reproduce [19], and ours is kept beside the published row, not substituted for it.",
                sec.cell(["sensitivity", "arcsine", "settling_time_range_s", 0], "f3"),
                sec.cell(["sensitivity", "arcsine", "settling_time_range_s", 1], "f3"),
                sec.cell(["sensitivity", "arcsine", "effort_range", 0], "f1"),
                sec.cell(["sensitivity", "arcsine", "effort_range", 1], "f1"),
                sec.cell(["sensitivity", "arcsine", "published", "settling_time_s"], "g6"),
                sec.cell(["sensitivity", "arcsine", "published", "control_effort"], "g6"),
                kind="note",
            )


def _show_sensitivity(sec: Section, studies: dict[str, Any]) -> None:
    sec.h3("Sensitivity evidence")
    sec.p(
        "Each study varies one thing the paper leaves open (acvf_design.studies.sensitivity); their data are in results.json "
        "under reproduction/sensitivity."
    )
    n = sec.value(["sensitivity", "nelson"])
    if n["matches_published_effort"]:
        table = Table(
            ["κ (rad/s)", "ε (rad)", "effort (m²/s³)", "effort at dt/2 (m²/s³)", "κ·dt/ε", "resolved"],
            column_css=["num", "num", "num", "num", "num", ""],
        )
        for i, _ in enumerate(n["matches_published_effort"]):
            base = ["sensitivity", "nelson", "matches_published_effort", i]
            table.add(
                [
                    sec.cell([*base, "kappa"], "g4"),
                    sec.cell([*base, "eps"], "g3"),
                    sec.cell([*base, "control_effort"], "f1"),
                    sec.cell([*base, "control_effort_half_step"], "f1"),
                    sec.cell([*base, "rk4_stiffness"], "g3"),
                    sec.cell([*base, "step_converged"], "yesno"),
                ]
            )
        table.caption = "Nelson (κ, ε) runs whose effort is within 1 % of the published value, with the effort at half the step."
        sec.table(table)
    matches = sec.value(["sensitivity", "chattering", "published_effort_matches"])
    if matches:
        table = Table(
            ["law", "ε (rad)", "dt (s)", "effort (m²/s³)", "effort at dt/2 (m²/s³)", "within 1 % of the published effort of"],
            column_css=["", "num", "num", "num", "num", ""],
        )
        for i, _ in enumerate(matches):
            base = ["sensitivity", "chattering", "published_effort_matches", i]
            table.add(
                [
                    sec.cell([*base, "law"], "text"),
                    sec.cell([*base, "eps"], "g3"),
                    sec.cell([*base, "dt"], "g3"),
                    sec.cell([*base, "control_effort"], "f1"),
                    sec.cell([*base, "control_effort_half_step"], "f1"),
                    sec.cell([*base, "published_law"], "text"),
                ]
            )
        table.caption = "Chattering study (ε → 0, and the sign law (16)): runs within 1 % of a published effort."
        sec.table(table)
    sign = sec.value(["sensitivity", "chattering", "sign_law"])
    if sign:
        table = Table(["law", "dt (s)", "settling (s)", "effort (m²/s³)", "peak |a_u| (m/s²)"], column_css=["", "num", "num", "num", "num"])
        for i, _ in enumerate(sign):
            base = ["sensitivity", "chattering", "sign_law", i]
            table.add(
                [
                    sec.cell([*base, "law"], "text"),
                    sec.cell([*base, "dt"], "g3"),
                    sec.cell([*base, "settling_time_s"], "f4"),
                    sec.cell([*base, "control_effort"], "f1"),
                    sec.cell([*base, "peak_accel"], "f2"),
                ]
            )
        table.caption = "The sign law (16) at several RK4 steps: it switches by ±η within every step, whatever the step."
        sec.table(table)
    rows = sec.value(["sensitivity", "effort_definition", "rows"])
    t1_laws = sec.value(["table1", "laws"]) if sec.has(["table1", "laws"]) else {}
    table = Table(["law", "a_u definition", "effort (m²/s³)", "paper (m²/s³)", "paper / toolkit"], column_css=["", "", "num", "num", "num"])
    for i, row in enumerate(rows):
        base = ["sensitivity", "effort_definition", "rows", i]
        table.add(
            [
                row["law"] + ("*" if t1_laws.get(row["law"], {}).get("reconstruction") else ""),
                row["definition"],
                sec.cell([*base, "control_effort"], "f2"),
                sec.cell([*base, "paper"], "g6"),
                sec.cell([*base, "ratio_paper_to_toolkit"], "g4"),
            ]
        )
    table.caption = "Table I effort under each definition of a_u (trapezoidal over the samples, and the simulator's integrated state)."
    sec.details("Effort under each a_u definition (table)")
    sec.table(table)
    sec.end()
    rows = sec.value(["sensitivity", "arcsine", "rows"])
    table = Table(
        ["candidate field", "η", "ε", "settled", "settling (s)", "effort (m²/s³)", "peak |a_u| (m/s²)"],
        column_css=["", "num", "num", "", "num", "num", "num"],
    )
    for i, row in enumerate(rows):
        base = ["sensitivity", "arcsine", "rows", i]
        table.add(
            [
                row["field"],
                sec.cell([*base, "eta"], "g3"),
                sec.cell([*base, "eps"], "g3"),
                sec.cell([*base, "settled"], "yesno"),
                sec.cell([*base, "settling_time_s"], "f3"),
                sec.cell([*base, "control_effort"], "f1"),
                sec.cell([*base, "peak_accel"], "f2"),
            ]
        )
    table.caption = "Arcsine RECONSTRUCTION candidates (not [19]): three arguments of asin, and (η, ε) for the registered one."
    sec.details("Arcsine reconstruction candidates (table)")
    sec.table(table)
    sec.end()
    captions = {
        "nelson": "Nelson's κ and ε (not given in the paper): effort at dt (o) and dt/2 (x), and settling time; dotted: the paper.",
        "chattering": "ε → 0 for the sat laws (o dt, x dt/2) and the sign law (16) at several steps; dotted: the published efforts.",
        "horizon": "Effort against the integration horizon; squares: Table I's published values at 15 s.",
        "effort_definition": "Table I effort under each definition of a_u (log scale; * reconstruction).",
        "arcsine": "Arcsine RECONSTRUCTION candidates flown on Table I (four panels as Fig. 5).",
    }
    for key, caption in captions.items():
        study = studies.get(key)
        if study is None:
            continue
        for stem, fig in study.figures.items():
            sec.figure(fig, stem, caption)


# ---- Figs. 3-5 ---------------------------------------------------------------------------------------


def _store_figs(sec: Section, figs: dict[str, Any]) -> None:
    for key in ("fig3", "fig4"):
        study = figs[key]
        sec.put(
            ["figures", key],
            [{"scenario": c["scenario"]["name"], "start": c["scenario"]["start"], **c["metrics"]} for c in study.data["cases"]],
        )
    sec.put(["figures", "fig5"], figs["fig5"].rows)


def _show_figs(sec: Section, figs: dict[str, Any]) -> None:
    sec.h3("Figs. 3–5 reproduced")
    table = Table(
        ["figure", "case", "start (x, y, χ°)", "settled", "settling (s)", "effort (m²/s³)", "peak |a_u| (m/s²)"],
        column_css=["", "", "", "", "num", "num", "num"],
    )
    for key, label in (("fig3", "Fig. 3 (parabola)"), ("fig4", "Fig. 4 (cubic)")):
        for i, case in enumerate(sec.value(["figures", key])):
            base = ["figures", key, i]
            st = case["start"]
            table.add(
                [
                    label,
                    case["scenario"],
                    f"({st['x']:g}, {st['y']:g}, {st['chi_deg']:g})",
                    sec.cell([*base, "settled"], "yesno"),
                    sec.cell([*base, "settling_time_s"], "f4"),
                    sec.cell([*base, "control_effort"], "f2"),
                    sec.cell([*base, "peak_accel"], "f2"),
                ]
            )
    table.caption = "The paper prints no numbers for Figs. 3 and 4; these are the toolkit's, for the figures below."
    sec.table(table)
    captions = {
        "fig3_parabolic": "Fig. 3: parabola y = 0.008x², the paper's two starts: (a) trajectory, (b) course, (c) error with zoom, (d) a_u.",
        "fig4_polynomial": "Fig. 4: cubic y = 0.0005x³ − 0.05x² + 0.5x, the paper's two starts.",
        "fig5_comparison": "Fig. 5: Table I sinusoid, the paper's three laws (* arcsine = RECONSTRUCTION).",
    }
    for study in figs.values():
        for stem, fig in study.figures.items():
            sec.figure(fig, stem, captions.get(stem, stem))


__all__ = ["build"]
