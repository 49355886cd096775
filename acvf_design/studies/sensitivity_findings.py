"""The findings of the sensitivity studies, computed from their rows: every sentence states what the numbers show.

Each function takes a study's rows (and the published values) and returns ``(finding, facts)``: a
sentence built from the numbers, and the same numbers as JSON-ready fields, so a reader (or a test) can
check the sentence against them.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

#: Two settling times agree when they differ by less than this (s): the paper prints two decimals.
SETTLE_MATCH_S = 0.01
#: Halving the step changes a resolved run's effort by less than this fraction.
STEP_CONVERGED = 1e-3


def _range(values: Sequence[float]) -> list[float] | None:
    return [min(values), max(values)] if values else None


def _fmt_range(r: Sequence[float], unit: str, fmt: str = ".4g") -> str:
    return f"{r[0]:{fmt}} {unit}" if r[0] == r[1] else f"{r[0]:{fmt}}–{r[1]:{fmt}} {unit}"


def nelson_finding(rows: Sequence[Mapping[str, Any]], published: Mapping[str, float]) -> tuple[str, dict[str, Any]]:
    """What the (κ, ε) grid of Nelson's law shows beside the published row."""
    resolved = [r for r in rows if r["step_converged"] and r["control_effort"] is not None]
    unresolved = [r for r in rows if not r["step_converged"] and r["control_effort"] is not None]
    efforts = _range([r["control_effort"] for r in resolved])
    settles = _range([r["settling_time_s"] for r in resolved if r["settling_time_s"] is not None])
    paper_effort, paper_settle = published.get("control_effort"), published.get("settling_time_s")
    reached = [
        r
        for r in rows
        if paper_effort is not None and r["control_effort"] is not None and abs(r["control_effort"] / paper_effort - 1) <= 0.01
    ]
    facts: dict[str, Any] = {
        "resolved_runs": len(resolved),
        "unresolved_runs": len(unresolved),
        "resolved_effort_range": efforts,
        "resolved_settling_time_range_s": settles,
        "published_effort_within_1_percent": [
            {"kappa": r["kappa"], "eps": r["eps"], "resolved": bool(r["step_converged"])} for r in reached
        ],
        "unresolved_max_effort": max((r["control_effort"] for r in unresolved), default=None),
    }
    parts = []
    if not resolved:
        parts.append(
            "No run of the grid is resolved (RK4 stable inside the boundary layer and the effort changing < 0.1 % on halving the step)."
        )
    else:
        text = f"The {len(resolved)} resolved runs give efforts of {_fmt_range(efforts, 'm²/s³')}"
        if paper_effort is not None:
            side = "below" if efforts[1] < paper_effort else ("above" if efforts[0] > paper_effort else "around")
            text += f", {side} the published {paper_effort:g}"
        if settles is not None:
            text += f", and settling times of {_fmt_range(settles, 's', '.3f')}"
            if paper_settle is not None:
                agree = all(abs(s - paper_settle) < SETTLE_MATCH_S for s in settles)
                text += f" ({'all within 0.01 s of' if agree else 'against'} the published {paper_settle:g} s)"
        parts.append(text + ".")
    if unresolved:
        parts.append(
            f"The {len(unresolved)} unresolved runs (boundary layer thinner than RK4 resolves at this step) reach efforts up to "
            f"{facts['unresolved_max_effort']:.4g} m²/s³: step-dependent numbers."
        )
    if paper_effort is not None:
        if reached:
            kinds = {"resolved" if r["step_converged"] else "unresolved" for r in reached}
            parts.append(f"{len(reached)} runs come within 1 % of the published effort, all {' or '.join(sorted(kinds))}.")
        else:
            parts.append("No run comes within 1 % of the published effort.")
    return " ".join(parts), facts


def chattering_finding(rows: Sequence[Mapping[str, Any]], stability_limit: float) -> tuple[str, dict[str, Any]]:
    """What ε → 0 (sat laws, at the step and half of it) and the sign law at several steps show."""
    sat = [r for r in rows if r["switching"] == "sat" and r["control_effort"] is not None and r["control_effort_half_step"] is not None]
    for r in sat:
        r_change = abs(r["control_effort_half_step"] - r["control_effort"]) / max(abs(r["control_effort"]), 1e-300)
        r["_change"] = r_change
    stable = [r for r in sat if r["rk4_stiffness"] < stability_limit]
    stiff = [r for r in sat if r["rk4_stiffness"] >= stability_limit]
    facts: dict[str, Any] = {
        "sat_runs_rk4_stable": len(stable),
        "sat_runs_rk4_unstable": len(stiff),
        "max_effort_change_on_halving_stable": max((r["_change"] for r in stable), default=None),
        "max_effort_change_on_halving_unstable": max((r["_change"] for r in stiff), default=None),
    }
    sign = [r for r in rows if r["switching"] == "sign" and r["control_effort"] is not None]
    sign_range = _range([r["control_effort"] for r in sign])
    facts["sign_effort_range"] = sign_range
    facts["sign_steps"] = [r["dt"] for r in sign]
    smallest_stable = {}
    for r in stable:
        best = smallest_stable.get(r["law"])
        if best is None or r["eps"] < best["eps"]:
            smallest_stable[r["law"]] = r
    facts["resolved_effort_at_smallest_eps"] = {
        law: {"eps": r["eps"], "control_effort": r["control_effort"]} for law, r in smallest_stable.items()
    }
    parts = []
    if stable:
        parts.append(
            f"Where gain·dt/ε < {stability_limit:.4g} ({len(stable)} sat runs) halving the step changes the effort by at most "
            f"{100 * facts['max_effort_change_on_halving_stable']:.3g} %"
        )
    if stiff:
        parts.append(
            f"beyond it ({len(stiff)} runs) by up to {100 * facts['max_effort_change_on_halving_unstable']:.3g} % (the course error chatters at the step)"
        )
    text = "; ".join(parts) + "." if parts else "No sat run has both steps."
    if sign_range is not None:
        spread = (sign_range[1] - sign_range[0]) / max(abs(sign_range[0]), 1e-300)
        facts["sign_effort_relative_spread"] = spread
        text += f" The sign law (16) gives {_fmt_range(sign_range, 'm²/s³')} over steps {', '.join(f'{d:g}' for d in facts['sign_steps'])} s (spread {100 * spread:.3g} %)"
        ref = smallest_stable.get("proposed")
        if ref is not None:
            ratio = sign_range[0] / ref["control_effort"]
            facts["sign_over_resolved_sat_effort"] = ratio
            text += f", {ratio:.3g}× the resolved sat effort at ε = {ref['eps']:g} ({ref['control_effort']:.4g} m²/s³)"
        text += "."
    for r in sat:
        r.pop("_change", None)
    return text, facts


def horizon_finding(rows: Sequence[Mapping[str, Any]]) -> tuple[str, dict[str, Any]]:
    """How each law's effort grows with the horizon, and which horizon (if any in the run) matches its published effort."""
    laws = sorted({r["law"] for r in rows})
    facts: dict[str, Any] = {}
    parts = []
    for law in laws:
        points = sorted((r["horizon_s"], r["control_effort"]) for r in rows if r["law"] == law and r["horizon_s"] is not None)
        summary = next((r for r in rows if r["law"] == law and r["horizon_s"] is None), {})
        reach, paper = summary.get("horizon_reaching_paper_effort_s"), summary.get("paper_effort_at_15_s")
        growing = all(b[1] > a[1] for a, b in zip(points, points[1:], strict=False))
        facts[law] = {"effort_increases_with_horizon": growing, "horizon_reaching_published_effort_s": reach}
        text = f"{law}: effort {'grows at every longer horizon' if growing else 'does not grow at every longer horizon'}"
        if points:
            text += f" ({points[0][1]:.4g} at {points[0][0]:g} s to {points[-1][1]:.4g} at {points[-1][0]:g} s)"
        if paper is None:
            text += "; no published effort"
        elif reach is not None:
            text += f"; the published {paper:g} is reached at T = {reach:.3g} s"
        else:
            text += f"; the published {paper:g} is not reached within the run"
        parts.append(text)
    return ". ".join(parts) + ".", facts


__all__ = ["chattering_finding", "horizon_finding", "nelson_finding"]
