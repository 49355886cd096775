"""The "On a 6-DoF airframe" section: Table I scaled to J3Cub speed on JSBSim in light turbulence, and the Sec. VI scenario.

- Table I: :func:`acvf_design.studies.sixdof.sixdof_table1`: the scenario scaled from 10 m/s to 25 m/s by
  s = (V/10)² (gains for dynamic similarity), every law with its defaults, JSBSim's J3Cub with the toolkit's
  inner loop in light Dryden turbulence beside the bank-limited kinematic model and the identified model (the
  kinematic model with the roll dynamics identified on the J3Cub), over the study's horizon; the figures draw
  the study's three figure laws and the roll identification's fit (quick mode: a shorter horizon and only
  those laws).
- Sec. VI: :func:`acvf_design.studies.sixdof.sixdof_sec6`, the reduced-order multirotor at ω_n = 2 rad/s.

The carry-over finding, the rank correlations and whether the prediction meets its target are computed from the
table's numbers, never written by hand.
"""

from __future__ import annotations

from acvf_design.report.config import Context
from acvf_design.report.section import Section
from acvf_design.report.tables import Table
from acvf_design.studies.sixdof import DURATION_S, FIGURE_LAWS

#: Horizon (s) of the quick report, which flies only the figure's laws.
QUICK_DURATION_S = 35.0


def build(ctx: Context, sec: Section) -> None:
    """Fly and render both 6-DoF studies.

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
    ['sixdof']
    """
    duration, laws = (QUICK_DURATION_S, FIGURE_LAWS) if ctx.options.quick else (DURATION_S, None)
    sec.p(
        "The kinematic model turns at whatever rate the law asks for. Here each law's generated C code (compiled at run time, "
        "called through ctypes at 50 Hz) flies JSBSim's J3Cub (6-DoF, 100 Hz) through the toolkit's inner loop "
        "(bank → aileron with the bank command slew-limited to 90°/s, sideslip → rudder, altitude → pitch → elevator, "
        "airspeed → throttle), with the law's course-rate command turned into the bank of a coordinated turn, limited to 30°. "
        "The kinematic run flies the same bank-limited conversion from the same start, with the bank following the command at "
        "once; the predicted run flies the same model with the roll dynamics identified on the airframe (a lag with a rate "
        "limit, and a delay where it lowers the fit error by 10 % or more: acvf identify). Settling is to ±2 m and ±5 m: the paper's "
        "0.2 m band is finer than an airframe in turbulence holds.",
        kind="note",
    )
    with sec.part("Table I on J3Cub"):
        ctx.step("sixdof: Table I on J3Cub")
        _table1(ctx, sec, duration, laws)
    with sec.part("Sec. VI multirotor"):
        ctx.step("sixdof: Sec. VI")
        _sec6(sec)


def _table1(ctx: Context, sec: Section, duration: float, laws: tuple[str, ...] | None) -> None:
    from acvf_design.studies.sixdof import sixdof_table1

    study = sixdof_table1(laws=laws, duration=duration)
    data = study.data
    sec.put(["table1"], {k: data[k] for k in ("scenario", "setup", "identification", "rows", "carry_over", "prediction")})
    sec.put(["table1", "laws_flown"], ", ".join(r["law"] for r in data["rows"]))
    sec.h3("Table I scaled to J3Cub speed, light turbulence")
    sec.p(
        "Path y = {} (y = 10 sin(0.05x) scaled by s = {}), horizon {} s, laws: {}. {}",
        sec.cell(["table1", "scenario", "scaled_path"], "text"),
        sec.cell(["table1", "scenario", "scale"], "g4"),
        sec.cell(["table1", "setup", "duration"], "g4"),
        sec.cell(["table1", "laws_flown"], "text"),
        sec.cell(["table1", "scenario", "notes", 1], "text"),
    )
    _identification(sec, study.figures["sixdof_identify"])
    runs = (("kinematic", "kin."), ("predicted", "pred."), ("sixdof", "6-DoF"))
    table = Table(
        ["law"]
        + [f"±{band} m {label} (s)" for band in (2, 5) for _, label in runs]
        + [f"RMS last third {label} (m)" for _, label in runs]
        + ["6-DoF run"],
        column_css=[""] + ["num"] * 9 + [""],
    )
    for i, _ in enumerate(data["rows"]):
        b = ["table1", "rows", i]
        table.add(
            [sec.value([*b, "law"])]
            + [sec.cell([*b, f"{name}_settling_time_{band}m_s"], "f1") for band in (2, 5) for name, _ in runs]
            + [sec.cell([*b, f"{name}_rms_final_third_m"], "f2") for name, _ in runs]
            + [sec.cell([*b, "sixdof_behaviour"], "text")]
        )
    table.caption = (
        "kin. = kinematic model (instantaneous bank), pred. = the identified model, 6-DoF = JSBSim's J3Cub. — = did not settle "
        "into that band by the end of the run. 'last third' = the last third of the run, settled or not."
    )
    sec.table(table)
    _agreement(sec)
    airframe = Table(
        [
            "law",
            "RMS after ±2 m kin. (m)",
            "RMS after ±2 m 6-DoF (m)",
            "max last third kin. (m)",
            "max last third 6-DoF (m)",
            "at bank limit kin.",
            "at bank limit 6-DoF",
            "peak bank 6-DoF (°)",
            "altitude ± (m)",
            "airspeed ± (m/s)",
            "peak sideslip (°)",
        ],
        column_css=[""] + ["num"] * 10,
    )
    for i, _ in enumerate(data["rows"]):
        b = ["table1", "rows", i]
        airframe.add(
            [
                sec.value([*b, "law"]),
                sec.cell([*b, "kinematic_rms_after_settling_m"], "f2"),
                sec.cell([*b, "sixdof_rms_after_settling_m"], "f2"),
                sec.cell([*b, "kinematic_max_final_third_m"], "f2"),
                sec.cell([*b, "sixdof_max_final_third_m"], "f2"),
                sec.cell([*b, "kinematic_bank_saturation_fraction"], "pct0"),
                sec.cell([*b, "sixdof_bank_saturation_fraction"], "pct0"),
                sec.cell([*b, "sixdof_peak_bank_deg"], "f1"),
                sec.cell([*b, "sixdof_altitude_excursion_m"], "f1"),
                sec.cell([*b, "sixdof_airspeed_excursion_mps"], "f2"),
                sec.cell([*b, "sixdof_peak_sideslip_deg"], "f1"),
            ]
        )
    airframe.caption = "The airframe beside the kinematic model: error after settling, time at the bank limit, the bank flown and the excursions."
    sec.table(airframe)
    sec.p("How far the kinematic conclusions carry over: {}", sec.cell(["table1", "carry_over", "statement"], "text"), kind="finding")
    sec.figure(
        study.figures["sixdof_table1"],
        "table1",
        "proposed, nelson and lqr: track over the path, error vs time, bank command vs flown (kinematic blue, predicted green, 6-DoF red).",
    )


def _identification(sec: Section, figure: object) -> None:
    """The roll model identified on the airframe, with its fit."""
    base = ["table1", "identification"]
    sec.p(
        "The identified roll model (bank steps and doublets to the {}° limit flown on the airframe in the run's wind, fitted by "
        "least squares): time constant {} s, rate limit {}°/s, delay {} s, fit RMS {}° (first order alone: {}°).",
        sec.cell([*base, "bank_limit_deg"], "g4"),
        sec.cell([*base, "roll", "time_constant_s"], "f3"),
        sec.cell([*base, "roll", "rate_limit_deg_s"], "f1"),
        sec.cell([*base, "roll", "delay_s"], "f3"),
        sec.cell([*base, "roll", "fit_rms_deg"], "f2"),
        sec.cell([*base, "first_order", "fit_rms_deg"], "f2"),
    )
    sec.figure(figure, "identify", "Roll identification: bank command, the airframe's bank and the identified model's, and their difference.")


def _agreement(sec: Section) -> None:
    """ρ of each model against the airframe, the fraction within 15 %, and whether the target is met (computed)."""
    table = Table(
        ["band", "model", "Spearman ρ, every law", "ρ, laws settled in both", "settle on the airframe", "within 15 %", "fraction within"],
        column_css=["", ""] + ["num"] * 5,
    )
    for band in ("2m", "5m"):
        for model, label in (("kinematic", "kinematic"), ("predicted", "identified")):
            b = ["table1", "prediction", "bands", band, model]
            sec.put([*b, "n_settled_airframe"], len(sec.value([*b, "settled_airframe"])))
            sec.put([*b, "n_within"], len(sec.value([*b, "within"])))
            table.add(
                [
                    f"±{band[0]} m",
                    label,
                    sec.cell([*b, "spearman"], "f2"),
                    sec.cell([*b, "spearman_settled_both"], "f2"),
                    sec.cell([*b, "n_settled_airframe"], "int"),
                    sec.cell([*b, "n_within"], "int"),
                    sec.cell([*b, "fraction_within"], "pct0"),
                ]
            )
    table.caption = (
        "Settling time of each model against the airframe's, over every law flown: Spearman ρ (a run that never settles ranked "
        "last, tied) and the laws that settle on the airframe whose model settling time is within 15 % of it."
    )
    sec.table(table)
    sec.p("Does the model predict the airframe? {}", sec.cell(["table1", "prediction", "statement"], "text"), kind="finding")


def _sec6(sec: Section) -> None:
    from acvf_design.studies.sixdof import sixdof_sec6

    study = sixdof_sec6()
    sec.put(["sec6"], study.data)
    sec.h3("Sec. VI: the flight experiment with a multirotor model")
    sec.p(
        "y = {} at 0.3 m/s from (−1, −1) m, course 0°, constant altitude; the {} law (k = {}, η = {}, ε = {}, chosen for the 1 m "
        "scale of the experiment) generates the reference, and a reduced-order closed-loop multirotor (position bandwidth "
        "ω_n = {} rad/s, ζ = {}, yaw lag {} s) tracks it. Tracking error RMS {} m (max {} m); path error of the tracked "
        "trajectory over the second half {} m RMS; yaw error {}° RMS.",
        sec.cell(["sec6", "path"], "text"),
        sec.cell(["sec6", "law"], "text"),
        sec.cell(["sec6", "params", "k"], "g3"),
        sec.cell(["sec6", "params", "eta"], "g3"),
        sec.cell(["sec6", "params", "eps"], "g3"),
        sec.cell(["sec6", "vehicle", "bandwidth"], "g3"),
        sec.cell(["sec6", "vehicle", "damping"], "g3"),
        sec.cell(["sec6", "vehicle", "yaw_tau"], "g3"),
        sec.cell(["sec6", "tracking_rms_m"], "f3"),
        sec.cell(["sec6", "tracking_max_m"], "f3"),
        sec.cell(["sec6", "path_rms_after_m"], "f3"),
        sec.cell(["sec6", "yaw_rms_deg"], "f1"),
    )
    sec.figure(
        study.figures["sixdof_sec6"],
        "sec6",
        "The Fig. 6 comparison: reference trajectory from the law vs tracked; x, y, z and yaw vs time.",
    )


__all__ = ["build"]
