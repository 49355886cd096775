"""Sensitivity studies that explain the published numbers this toolkit does not reproduce.

Table I's proposed row reproduces; Nelson's settling time reproduces but its effort (published 1560.8)
does not, and neither does the arcsine row of [19], whose formula is not available (our row is a
RECONSTRUCTION). Each study here varies one thing the paper leaves open and shows whether it can account
for the gap:

- :func:`nelson_gains` -- Nelson's κ and ε (not given in the paper) over a grid, at the step and at half
  the step, each run marked resolved or not: a boundary layer so thin that fixed-step RK4 chatters
  (κ·dt/ε beyond RK4's stability limit ≈ 2.785) gives a number that depends on the integration step.
- :func:`chattering` -- ε → 0 for the sliding-mode laws and the discontinuous sign law: once the
  boundary layer is thinner than RK4 resolves, the effort jumps and depends on the step; the sign law (16)
  chatters at every step size, far above the ideal sliding-mode effort.
- :func:`horizon` -- the integration horizon of the effort: how the effort grows with T, and at which
  T (if any within the run) each law's effort would equal the published value.
- :func:`effort_definition` -- a_u = v_g·χ̇ (docs/conventions.md; reproduces the proposed row) against the
  paper's §IV text a_u = v_g·χ̃ and against v_a·χ̇.
- :func:`arcsine_reconstructions` -- other plausible arcsine arguments and the (η, ε) of the chosen one:
  the spread of what a reconstruction of [19] can give, beside the published 4.63 s / 1121.1.

Each study's finding is a sentence computed from its rows (:func:`nelson_finding`, :func:`chattering_finding`,
:func:`horizon_finding`): each returns ``(finding, facts)``, the sentence built from the numbers and the same
numbers as JSON-ready fields, so a reader (or a test) can check the sentence against them.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any, ClassVar

import numpy as np
import sympy as sp

from acvf_design.laws import get_law
from acvf_design.laws.derive import derive
from acvf_design.laws.sliding_mode import ArcsineLaw, SlidingModeLaw
from acvf_design.sim.scenarios import Scenario, load_scenario
from acvf_design.sim.simulate import RECORD_DT, SimResult, simulate, simulate_batch
from acvf_design.studies.paper import FIG5_LAWS
from acvf_design.studies.registry import StudyResult, register

#: Stability limit of classical RK4 on the negative real axis (h·λ): inside the boundary layer the
#: sliding-mode laws give dχ̃/dt = −(gain/ε) χ̃, so gain·dt/ε beyond this chatters.
RK4_REAL_STABILITY = 2.785293563405282

NELSON_KAPPAS = (0.5, math.pi / 2, 3.0, 5.0, 10.0)
NELSON_EPSS = (1.0, 0.3, 0.1, 0.03, 0.01, 0.003, 0.001)
CHATTER_EPSS = (1.0, 0.1, 0.01, 0.001, 0.0003, 0.0001)
SIGN_DTS = (2e-3, 1e-3, 5e-4)
HORIZONS = (5.0, 10.0, 15.0, 20.0, 30.0, 60.0)


def _table1(duration: float | None, dt: float | None) -> tuple[Scenario, float, float]:
    scen = load_scenario("table1")
    return scen, float(duration if duration is not None else scen.duration), float(dt if dt is not None else scen.dt)


#: Spacing (s) of the effort history of :func:`horizon` (plotted, and interpolated for the T reaching the published effort).
HORIZON_RECORD_DT = 0.05

#: Grids at least this large run batched (the compiled kernel where available, else NumPy over cases).
BATCH_THRESHOLD = 4


def _sweep(scen: Scenario, law: str, grid: Sequence[dict[str, float]], duration: float, dt: float) -> list[dict[str, Any]]:
    """Metrics of ``law`` on ``scen`` for every parameter dict of ``grid`` (one batched run, or scalar runs)."""
    derivation = derive(scen.path, law)
    if len(grid) < BATCH_THRESHOLD:
        out = []
        for case in grid:
            metrics = simulate(derivation, start=scen.start, model=scen.model, params={**scen.law_params(law), **case}, duration=duration, dt=dt, record_dt=duration).metrics
            out.append({**case, **metrics.to_dict(), "failure": None})
        return out
    names = sorted({key for case in grid for key in case})
    params = {name: np.array([case[name] for case in grid], dtype=float) for name in names}
    starts = np.tile(np.asarray(scen.start, dtype=float), (len(grid), 1))
    params = {**scen.law_params(law), **params}
    batch = simulate_batch(derivation, starts=starts, model=scen.model, params=params, duration=duration, dt=dt)
    out = []
    for case, metrics, failure in zip(grid, batch.metrics, batch.failures, strict=True):
        out.append({**case, **(metrics.to_dict() if metrics is not None else {}), "failure": failure})
    return out


@register("sensitivity_nelson")
def nelson_gains(
    duration: float | None = None, dt: float | None = None, kappas: Sequence[float] = NELSON_KAPPAS, epss: Sequence[float] = NELSON_EPSS
) -> StudyResult:
    """Nelson's κ and ε on the Table I scenario, at the step and half the step, beside the published row.

    Parameters
    ----------
    duration
        Horizon of the runs (s); default the Table I scenario's.
    dt
        RK4 step (s); default the Table I scenario's.
    kappas
        The κ of the grid.
    epss
        The ε of the grid.

    Returns
    -------
    StudyResult
        ``sensitivity_nelson``: the rows, the data (published values, the finding) and the figure.

    Examples
    --------
    >>> study = nelson_gains(duration=0.5, kappas=(1.0,), epss=(1.0,))
    >>> study.name, len(study.rows)
    ('sensitivity_nelson', 1)
    """
    scen, horizon, step = _table1(duration, dt)
    grid = [{"kappa": float(kappa), "eps": float(eps)} for kappa in kappas for eps in epss]
    full = _sweep(scen, "nelson", grid, horizon, step)
    half = _sweep(scen, "nelson", grid, horizon, step / 2)
    paper = scen.published.get("nelson", {})
    rows = []
    for case, a, b in zip(grid, full, half, strict=True):
        effort, effort_half = a.get("control_effort"), b.get("control_effort")
        change = None if effort is None or effort_half is None else abs(effort_half - effort) / max(abs(effort), 1e-300)
        stiffness = case["kappa"] * step / case["eps"]
        rows.append(
            {
                **case,
                "settling_time_s": a.get("settling_time_s"),
                "control_effort": effort,
                "peak_accel": a.get("peak_accel"),
                "settling_time_s_half_step": b.get("settling_time_s"),
                "control_effort_half_step": effort_half,
                "effort_change_on_halving": change,
                "rk4_stiffness": stiffness,
                "rk4_boundary_layer_stable": stiffness < RK4_REAL_STABILITY,
                # Resolved: RK4 is stable inside the boundary layer AND halving the step changes the effort < 0.1 %.
                "step_converged": change is not None and change < 1e-3 and stiffness < RK4_REAL_STABILITY,
            }
        )
    converged = [row["control_effort"] for row in rows if row["step_converged"] and row["control_effort"] is not None]
    data = {
        "study": "sensitivity_nelson",
        "scenario": scen.name,
        "duration": horizon,
        "dt": step,
        "published": paper,
        "converged_effort_range": [min(converged), max(converged)] if converged else None,
        "rows": rows,
    }
    data["finding"], data["finding_facts"] = nelson_finding(rows, paper)
    import matplotlib.pyplot as plt

    fig, (ax_e, ax_t) = plt.subplots(1, 2, figsize=(11, 4))
    for kappa in kappas:
        sel = [row for row in rows if row["kappa"] == float(kappa)]
        eps_values = [row["eps"] for row in sel]
        line = ax_e.loglog(eps_values, [row["control_effort"] or np.nan for row in sel], "o-", label=f"κ = {kappa:.3g}")[0]
        ax_e.loglog(eps_values, [row["control_effort_half_step"] or np.nan for row in sel], "x--", color=line.get_color())
        ax_t.semilogx(eps_values, [row["settling_time_s"] or np.nan for row in sel], "o-", color=line.get_color())
    if "control_effort" in paper:
        ax_e.axhline(paper["control_effort"], color="k", ls=":", label=f"paper {paper['control_effort']:g}")
    if "settling_time_s" in paper:
        ax_t.axhline(paper["settling_time_s"], color="k", ls=":", label=f"paper {paper['settling_time_s']:g}")
    ax_e.set(xlabel="ε (rad)", ylabel="effort ∫a_u² dt (m²/s³)", title=f"Nelson: effort (o dt = {step:g} s, x dt/2)")
    ax_t.set(xlabel="ε (rad)", ylabel="settling time (s)", title="Nelson: settling time")
    for ax in (ax_e, ax_t):
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    return StudyResult("sensitivity_nelson", data, rows, {"sensitivity_nelson": fig})


@register("sensitivity_chattering")
def chattering(
    duration: float | None = None,
    dt: float | None = None,
    laws: Sequence[str] = FIG5_LAWS,
    epss: Sequence[float] = CHATTER_EPSS,
    sign_dts: Sequence[float] = SIGN_DTS,
) -> StudyResult:
    """ε → 0 for the sat laws (at the step and half of it) and the sign law (16) at several steps.

    Parameters
    ----------
    duration
        Horizon of the runs (s); default the Table I scenario's.
    dt
        RK4 step (s); default the Table I scenario's.
    laws
        The sliding-mode laws whose ε goes to 0.
    epss
        The ε flown.
    sign_dts
        The steps the sign law is flown at (s).

    Returns
    -------
    StudyResult
        ``sensitivity_chattering``: the rows, the data (published values, the finding) and the figure.

    Examples
    --------
    >>> study = chattering(duration=0.5, laws=("proposed",), epss=(1.0,), sign_dts=(1e-3,))
    >>> study.name, len(study.rows)
    ('sensitivity_chattering', 2)
    """
    scen, horizon, step = _table1(duration, dt)
    rows: list[dict[str, Any]] = []
    for law in laws:
        grid = [{"eps": float(eps)} for eps in epss]
        full = _sweep(scen, law, grid, horizon, step)
        half = _sweep(scen, law, grid, horizon, step / 2)
        gain = _gain(scen, law)
        for case, a, b in zip(grid, full, half, strict=True):
            rows.append(
                {
                    "law": law,
                    "switching": "sat",
                    "eps": case["eps"],
                    "dt": step,
                    "gain": gain,
                    "rk4_stiffness": gain * step / case["eps"],
                    "settling_time_s": a.get("settling_time_s"),
                    "control_effort": a.get("control_effort"),
                    "control_effort_half_step": b.get("control_effort"),
                    "peak_accel": a.get("peak_accel"),
                }
            )
    for sign_dt in sign_dts:
        n = horizon / sign_dt
        if abs(n - round(n)) > 1e-6 * n:
            continue
        m = simulate(scen.path, "proposed-sign", scen.start, scen.model, scen.law_params("proposed-sign"), duration=horizon, dt=sign_dt, record_dt=horizon).metrics
        rows.append(
            {
                "law": "proposed-sign",
                "switching": "sign",
                "eps": 0.0,
                "dt": sign_dt,
                "settling_time_s": m.settling_time_s,
                "control_effort": m.control_effort,
                "control_effort_half_step": None,
                "peak_accel": m.peak_accel,
            }
        )
    # Runs whose effort lands within 1 % of a published effort: listed with the half-step effort, which
    # shows whether such a match is a property of the law or of the integration step.
    matches = [
        {
            "law": row["law"],
            "eps": row["eps"],
            "dt": row["dt"],
            "control_effort": row["control_effort"],
            "control_effort_half_step": row["control_effort_half_step"],
            "published_law": name,
            "published_effort": values["control_effort"],
        }
        for row in rows
        for name, values in scen.published.items()
        if "control_effort" in values
        and row["control_effort"] is not None
        and abs(row["control_effort"] / values["control_effort"] - 1.0) <= 0.01
    ]
    data = {
        "study": "sensitivity_chattering",
        "scenario": scen.name,
        "duration": horizon,
        "dt": step,
        "published": scen.published,
        "published_effort_matches": matches,
        "rows": rows,
    }
    data["finding"], data["finding_facts"] = chattering_finding(rows, RK4_REAL_STABILITY)
    import matplotlib.pyplot as plt

    fig, (ax_sat, ax_sign) = plt.subplots(1, 2, figsize=(11, 4))
    for law in laws:
        sel = [row for row in rows if row["law"] == law and row["switching"] == "sat"]
        line = ax_sat.loglog([r["eps"] for r in sel], [r["control_effort"] or np.nan for r in sel], "o-", label=f"{law} dt={step:g}")[0]
        ax_sat.loglog([r["eps"] for r in sel], [r["control_effort_half_step"] or np.nan for r in sel], "x--", color=line.get_color())
    for law, values in scen.published.items():
        if "control_effort" in values:
            ax_sat.axhline(values["control_effort"], ls=":", color="0.4", lw=0.8)
            ax_sat.text(max(epss), values["control_effort"], f" paper {law}", fontsize=7, va="bottom", ha="right")
    sign_rows = [row for row in rows if row["switching"] == "sign"]
    ax_sign.loglog([r["dt"] for r in sign_rows], [r["control_effort"] for r in sign_rows], "o-", label="proposed-sign (eq. 16)")
    ax_sat.set(xlabel="ε (rad)", ylabel="effort (m²/s³)", title="sat laws: ε → 0 (o dt, x dt/2)")
    ax_sign.set(xlabel="RK4 step (s)", ylabel="effort (m²/s³)", title="sign law (16): chattering at every step size")
    for ax in (ax_sat, ax_sign):
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    return StudyResult("sensitivity_chattering", data, rows, {"sensitivity_chattering": fig})


def _gain(scen: Scenario, law: str) -> float:
    """The sliding-mode gain (η, κ, ...) ``law`` flies on ``scen``: the scenario's value, else the law's default."""
    law_obj = get_law(law)
    name = getattr(law_obj, "gain_name", None)
    defaults = {p.name: p.default for p in law_obj.params}
    return float({**defaults, **scen.law_params(law)}.get(name, math.nan)) if name else math.nan


def _effort_at(result: SimResult, t: float) -> float:
    return float(np.interp(t, result.history["t"], result.history["effort"]))


def _reach(scen: Scenario, law: str, longest: float, step: float, paper: float, result: SimResult) -> float:
    """When the effort reaches ``paper``: the recorded interval holding it is flown again step by step, then interpolated."""
    t, effort = result.history["t"], result.history["effort"]
    k = int(np.searchsorted(effort, paper))
    lo, hi = int(round(t[max(k - 1, 0)] / step)), int(round(t[min(k, t.size - 1)] / step))
    if hi - lo > 1:
        kw = {"duration": longest, "dt": step, "record_dt": longest, "record_times": [k * step for k in range(lo, hi + 1)]}
        fine = simulate(scen.path, law, scen.start, scen.model, scen.law_params(law), **kw)
        t, effort = fine.history["t"], fine.history["effort"]
    return float(np.interp(paper, effort, t))


@register("sensitivity_horizon")
def horizon(
    duration: float | None = None, dt: float | None = None, laws: Sequence[str] = FIG5_LAWS, horizons: Sequence[float] = HORIZONS
) -> StudyResult:
    """Effort integrated to each horizon T (from one run to the longest), and the T matching the published effort.

    Parameters
    ----------
    duration
        The longest horizon flown (s); default the largest of ``horizons``.
    dt
        RK4 step (s); default the Table I scenario's.
    laws
        The laws flown.
    horizons
        The horizons the effort is read at (s).

    Returns
    -------
    StudyResult
        ``sensitivity_horizon``: the rows, the data (published values, the finding) and the figure.

    Examples
    --------
    >>> study = horizon(duration=1.0, laws=("proposed",), horizons=(0.5, 1.0))
    >>> [row["horizon_s"] for row in study.rows]
    [0.5, 1.0, None]
    """
    scen, _, step = _table1(None, dt)
    longest = float(duration if duration is not None else max(horizons))
    rows: list[dict[str, Any]] = []
    runs: dict[str, SimResult] = {}
    for law in laws:
        # Recorded every HORIZON_RECORD_DT and at each horizon (the effort there is the run's own, not interpolated).
        marks = [int(round(t / step)) for t in horizons if t <= longest + 1e-9]
        result = simulate(
            scen.path, law, scen.start, scen.model, scen.law_params(law), duration=longest, dt=step, label=law,
            record_dt=HORIZON_RECORD_DT, record_times=[k * step for k in marks],
        )
        runs[law] = result
        paper = scen.published.get(law, {}).get("control_effort")
        effort = result.history["effort"]
        reach = None
        if paper is not None and effort[-1] >= paper:
            reach = _reach(scen, law, longest, step, paper, result)
        for t in horizons:
            if t <= longest + 1e-9:
                rows.append({"law": law, "horizon_s": float(t), "control_effort": _effort_at(result, t), "paper_effort_at_15_s": paper})
        rows.append(
            {"law": law, "horizon_s": None, "control_effort": None, "paper_effort_at_15_s": paper, "horizon_reaching_paper_effort_s": reach}
        )
    data = {
        "study": "sensitivity_horizon",
        "scenario": scen.name,
        "duration": longest,
        "dt": step,
        "published": scen.published,
        "rows": rows,
    }
    data["finding"], data["finding_facts"] = horizon_finding(rows)
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    for law, result in runs.items():
        line = ax.plot(result.history["t"], result.history["effort"], label=law)[0]
        paper = scen.published.get(law, {}).get("control_effort")
        if paper is not None:
            ax.plot([15.0], [paper], "s", color=line.get_color(), ms=6)
    ax.axvline(15.0, color="0.5", ls=":", lw=0.8)
    ax.set(xlabel="horizon T (s)", ylabel="∫₀ᵀ a_u² dt (m²/s³)", title="effort against the integration horizon (squares: Table I at 15 s)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return StudyResult("sensitivity_horizon", data, rows, {"sensitivity_horizon": fig})


#: Effort definitions compared by :func:`effort_definition`: name -> (description, integrand from the history).
EFFORT_DEFINITIONS: dict[str, tuple[str, Callable[[dict[str, np.ndarray], float], np.ndarray]]] = {
    "v_g*chi_dot": ("a_u = v_g χ̇ (docs/conventions.md; the toolkit's definition)", lambda h, va: h["v_g"] * h["chi_dot"]),
    "v_g*chi_tilde": ("a_u = v_g χ̃ (the paper's §IV text)", lambda h, va: h["v_g"] * h["chi_tilde"]),
    "v_a*chi_dot": ("a_u = v_a χ̇ (airspeed instead of ground speed)", lambda h, va: va * h["chi_dot"]),
}


@register("sensitivity_effort_definition")
def effort_definition(duration: float | None = None, dt: float | None = None, laws: Sequence[str] = FIG5_LAWS) -> StudyResult:
    """The Table I effort under each definition of a_u (trapezoidal ∫a_u² dt over the recorded samples).

    Parameters
    ----------
    duration
        Horizon of the runs (s); default the Table I scenario's.
    dt
        RK4 step (s); default the Table I scenario's.
    laws
        The laws flown.

    Returns
    -------
    StudyResult
        ``sensitivity_effort_definition``: the rows, the data (published values, the finding) and the figure.

    Examples
    --------
    >>> study = effort_definition(duration=0.5, laws=("proposed",))
    >>> study.name, len(study.rows) == len(EFFORT_DEFINITIONS) + 1
    ('sensitivity_effort_definition', True)
    """
    scen, horizon_s, step = _table1(duration, dt)
    rows: list[dict[str, Any]] = []
    for law in laws:
        # every step recorded (the trapezoid sums over every sample): one kernel run, the scalar run's history to ~1e-12
        result = simulate(scen.path, law, scen.start, scen.model, scen.law_params(law), duration=horizon_s, dt=step)
        paper = scen.published.get(law, {}).get("control_effort")
        for key, (description, integrand) in EFFORT_DEFINITIONS.items():
            a_u = integrand(result.history, scen.model.airspeed)
            effort = float(np.trapezoid(a_u * a_u, result.history["t"]))
            rows.append(
                {
                    "law": law,
                    "definition": key,
                    "description": description,
                    "control_effort": effort,
                    "paper": paper,
                    "ratio_paper_to_toolkit": None if paper is None or effort == 0 else paper / effort,
                }
            )
        rows.append(
            {
                "law": law,
                "definition": "v_g*chi_dot (integrated state)",
                "description": "the same definition integrated by RK4 as a state (the simulator's number)",
                "control_effort": result.metrics.control_effort,
                "paper": paper,
                "ratio_paper_to_toolkit": None if paper is None else paper / result.metrics.control_effort,
            }
        )
    data = {
        "study": "sensitivity_effort_definition",
        "scenario": scen.name,
        "duration": horizon_s,
        "dt": step,
        "published": scen.published,
        "reproduced_within_1_percent": {
            key: [
                row["law"]
                for row in rows
                if row["definition"] == key and row["paper"] is not None and abs(row["control_effort"] / row["paper"] - 1) <= 0.01
            ]
            for key in EFFORT_DEFINITIONS
        },
        "rows": rows,
    }
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4))
    keys = list(EFFORT_DEFINITIONS)
    pos = np.arange(len(laws))
    width = 0.8 / (len(keys) + 1)
    for i, key in enumerate(keys):
        values = [next(r["control_effort"] for r in rows if r["law"] == law and r["definition"] == key) for law in laws]
        ax.bar(pos + i * width, values, width, label=key)
    ax.bar(
        pos + len(keys) * width,
        [scen.published.get(law, {}).get("control_effort", np.nan) for law in laws],
        width,
        label="paper",
        color="k",
    )
    ax.set_xticks(pos + width * len(keys) / 2, [f"{law}{'*' if law == 'arcsine' else ''}" for law in laws])
    ax.set_yscale("log")
    ax.set(ylabel="∫a_u² dt (m²/s³)", title="Table I effort under each a_u definition (* reconstruction)")
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return StudyResult("sensitivity_effort_definition", data, rows, {"sensitivity_effort_definition": fig})


class _ArcsineVariant(SlidingModeLaw):
    """An arcsine field asin(u(k e)) with the sliding-mode command (19): a study object, not a registered law."""

    params = ArcsineLaw.params
    reconstruction = True
    gain_name = "eta"
    switching = "sat"
    citation = ArcsineLaw.citation
    VARIANTS: ClassVar[dict[str, str]] = {
        "rational": "asin(k e / (1 + k|e|))  [the registered reconstruction]",
        "tanh": "asin(tanh(k e))",
        "algebraic": "asin(k e / sqrt(1 + (k e)^2)) = atan(k e)  [identical to Nelson's field with chi_inf = pi/2]",
    }

    def __init__(self, variant: str) -> None:
        if variant not in self.VARIANTS:
            raise ValueError(variant)
        self.variant = variant
        self.name = f"arcsine-{variant}"
        self.title = f"RECONSTRUCTION variant: chi_t + {self.VARIANTS[variant]}"

    def profile(self, e: sp.Symbol) -> tuple[sp.Expr, sp.Expr]:
        k = self.param_symbol("k")
        ke = k * sp.Abs(e)
        if self.variant == "rational":
            return sp.asin(k * e / (1 + ke)), k / ((1 + ke) * sp.sqrt(1 + 2 * ke))
        if self.variant == "tanh":
            return sp.asin(sp.tanh(k * e)), k / sp.cosh(k * e)
        return sp.asin(k * e / sp.sqrt(1 + (k * e) ** 2)), k / (1 + (k * e) ** 2)


ARCSINE_ETAS = (0.5, 1.0, 2.0)
ARCSINE_EPSS = (1.0, 0.3, 0.1)


@register("sensitivity_arcsine")
def arcsine_reconstructions(
    duration: float | None = None, dt: float | None = None, etas: Sequence[float] = ARCSINE_ETAS, epss: Sequence[float] = ARCSINE_EPSS
) -> StudyResult:
    """What a reconstruction of [19] can give: three arcsine arguments, and (η, ε) for the registered one.

    Parameters
    ----------
    duration
        Horizon of the runs (s); default the Table I scenario's.
    dt
        RK4 step (s); default the Table I scenario's.
    etas
        The η of the registered arcsine law's grid.
    epss
        The ε of that grid.

    Returns
    -------
    StudyResult
        ``sensitivity_arcsine``: the rows, the data (published values, the finding) and the figure.

    Examples
    --------
    >>> study = arcsine_reconstructions(duration=0.5, etas=(1.0,), epss=(1.0,))
    >>> study.name, len(study.rows)
    ('sensitivity_arcsine', 4)
    """
    scen, horizon_s, step = _table1(duration, dt)
    paper = scen.published.get("arcsine", {})
    rows: list[dict[str, Any]] = []
    runs = []
    for variant, description in _ArcsineVariant.VARIANTS.items():
        law = _ArcsineVariant(variant)
        result = simulate(derive(scen.path, law), start=scen.start, model=scen.model, duration=horizon_s, dt=step, label=law.name, record_dt=RECORD_DT)
        runs.append(result)
        rows.append({"variant": variant, "field": description, "eta": 1.0, "eps": 1.0, **result.metrics.to_dict()})
    grid = [{"eta": float(eta), "eps": float(eps)} for eta in etas for eps in epss]
    for case in _sweep(scen, "arcsine", grid, horizon_s, step):
        rows.append({"variant": "rational", "field": _ArcsineVariant.VARIANTS["rational"], **case})
    settles = [row["settling_time_s"] for row in rows if row.get("settling_time_s") is not None]
    efforts = [row["control_effort"] for row in rows if row.get("control_effort") is not None]
    data = {
        "study": "sensitivity_arcsine",
        "scenario": scen.name,
        "duration": horizon_s,
        "dt": step,
        "published": paper,
        "note": "RECONSTRUCTION: the formula of [19] is not available; these are candidate fields, not [19].",
        "settling_time_range_s": [min(settles), max(settles)] if settles else None,
        "effort_range": [min(efforts), max(efforts)] if efforts else None,
        "rows": rows,
    }
    from acvf_design.sim.plotting import plot_runs

    title = f"arcsine RECONSTRUCTION candidates (paper [19]: {paper.get('settling_time_s')} s, {paper.get('control_effort')} m²/s³)"
    fig = plot_runs(runs, title=title)
    return StudyResult("sensitivity_arcsine", data, rows, {"sensitivity_arcsine": fig})


#: The sensitivity studies by registered name (each is also in :data:`acvf_design.studies.registry.STUDIES`).
SENSITIVITY_STUDIES: dict[str, Callable[..., StudyResult]] = {
    "sensitivity_nelson": nelson_gains,
    "sensitivity_chattering": chattering,
    "sensitivity_horizon": horizon,
    "sensitivity_effort_definition": effort_definition,
    "sensitivity_arcsine": arcsine_reconstructions,
}


# --- the findings, computed from the rows --------------------------------------------------------------


#: Two settling times agree when they differ by less than this (s): the paper prints two decimals.
SETTLE_MATCH_S = 0.01
#: Halving the step changes a resolved run's effort by less than this fraction.
STEP_CONVERGED = 1e-3


def _range(values: Sequence[float]) -> list[float] | None:
    return [min(values), max(values)] if values else None


def _fmt_range(r: Sequence[float], unit: str, fmt: str = ".4g") -> str:
    return f"{r[0]:{fmt}} {unit}" if r[0] == r[1] else f"{r[0]:{fmt}}–{r[1]:{fmt}} {unit}"


def nelson_finding(rows: Sequence[Mapping[str, Any]], published: Mapping[str, float]) -> tuple[str, dict[str, Any]]:
    """What the (κ, ε) grid of Nelson's law shows beside the published row.

    Parameters
    ----------
    rows
        :func:`nelson_gains`' rows: ``kappa``, ``eps``, ``control_effort``, ``settling_time_s`` and ``step_converged``.
    published
        The published row's ``control_effort`` and ``settling_time_s``.

    Returns
    -------
    tuple of (str, dict)
        The finding in words and the numbers it states.

    Examples
    --------
    >>> rows = [{"kappa": 1.0, "eps": 1.0, "control_effort": 400.0, "settling_time_s": 4.1, "step_converged": True}]
    >>> finding, facts = nelson_finding(rows, {"control_effort": 1560.8, "settling_time_s": 4.11})
    >>> finding.split(",")[0], facts["resolved_runs"]
    ('The 1 resolved runs give efforts of 400 m²/s³', 1)
    """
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
    """What ε → 0 (sat laws, at the step and half of it) and the sign law at several steps show.

    Parameters
    ----------
    rows
        :func:`chattering`'s rows: ``law``, ``switching`` (``"sat"`` or ``"sign"``), ``eps``, ``dt``,
        ``rk4_stiffness``, ``control_effort`` and ``control_effort_half_step``.
    stability_limit
        RK4's stability limit on the negative real axis (:data:`RK4_REAL_STABILITY`).

    Returns
    -------
    tuple of (str, dict)
        The finding in words and the numbers it states.

    Examples
    --------
    >>> rows = [{"law": "proposed", "switching": "sat", "eps": 1.0, "dt": 1e-3, "rk4_stiffness": 0.1,
    ...          "control_effort": 340.0, "control_effort_half_step": 340.0}]
    >>> chattering_finding(rows, RK4_REAL_STABILITY)[1]["sat_runs_rk4_stable"]
    1
    """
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
    """How each law's effort grows with the horizon, and which horizon (if any in the run) matches its published effort.

    Parameters
    ----------
    rows
        :func:`horizon`'s rows: per law one row per ``horizon_s`` with its ``control_effort``, and a summary
        row (``horizon_s`` ``None``) with ``horizon_reaching_paper_effort_s`` and ``paper_effort_at_15_s``.

    Returns
    -------
    tuple of (str, dict)
        The finding in words and the numbers it states.

    Examples
    --------
    >>> rows = [{"law": "proposed", "horizon_s": 5.0, "control_effort": 300.0},
    ...         {"law": "proposed", "horizon_s": 10.0, "control_effort": 340.0},
    ...         {"law": "proposed", "horizon_s": None, "horizon_reaching_paper_effort_s": None, "paper_effort_at_15_s": None}]
    >>> horizon_finding(rows)[0]
    'proposed: effort grows at every longer horizon (300 at 5 s to 340 at 10 s); no published effort.'
    """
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


__all__ = [
    "EFFORT_DEFINITIONS",
    "RK4_REAL_STABILITY",
    "SENSITIVITY_STUDIES",
    "arcsine_reconstructions",
    "chattering",
    "chattering_finding",
    "effort_definition",
    "horizon",
    "horizon_finding",
    "nelson_finding",
    "nelson_gains",
]
