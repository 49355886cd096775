"""The "On a 6-DoF airframe" section: Table I scaled to J3Cub speed on JSBSim in light turbulence, and the Sec. VI scenario.

- Table I: :func:`acvf_design.studies.sixdof.sixdof_table1`: the scenario scaled from 10 m/s to 25 m/s by
  s = (V/10)² (gains for dynamic similarity), every law with its defaults, JSBSim's J3Cub with the toolkit's
  inner loop in light Dryden turbulence beside the bank-limited kinematic model, over the study's horizon; the
  figure draws the study's three figure laws (quick mode: a shorter horizon and only those laws).
- Sec. VI: :func:`acvf_design.studies.sixdof.sixdof_sec6`, the reduced-order multirotor at ω_n = 2 rad/s.

The carry-over finding is computed from the table's numbers, never written by hand.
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
        "(bank → aileron, sideslip → rudder, altitude → pitch → elevator, airspeed → throttle), with the law's course-rate "
        "command turned into the bank of a coordinated turn, limited to 30°. The kinematic run flies the same bank-limited "
        "conversion from the same start. Settling is to ±2 m and ±5 m: the paper's 0.2 m band is finer than an airframe in "
        "turbulence holds.",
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
    sec.put(["table1"], {k: data[k] for k in ("scenario", "setup", "rows", "carry_over")})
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
    table = Table(
        [
            "law",
            "±2 m kin. (s)",
            "±2 m 6-DoF (s)",
            "±5 m kin. (s)",
            "±5 m 6-DoF (s)",
            "RMS after kin. (m)",
            "RMS after 6-DoF (m)",
            "max last third kin. (m)",
            "max last third 6-DoF (m)",
            "at bank limit kin.",
            "at bank limit 6-DoF",
            "peak bank 6-DoF (°)",
            "altitude ± (m)",
            "airspeed ± (m/s)",
            "peak sideslip (°)",
        ],
        column_css=[""] + ["num"] * 14,
    )
    for i, _ in enumerate(data["rows"]):
        b = ["table1", "rows", i]
        table.add(
            [
                sec.value([*b, "law"]),
                sec.cell([*b, "kinematic_settling_time_2m_s"], "f1"),
                sec.cell([*b, "sixdof_settling_time_2m_s"], "f1"),
                sec.cell([*b, "kinematic_settling_time_5m_s"], "f1"),
                sec.cell([*b, "sixdof_settling_time_5m_s"], "f1"),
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
    table.caption = "— = did not settle into that band by the end of the run. 'after' = after settling to ±2 m; 'last third' = the last third of the run, settled or not."
    sec.table(table)
    sec.p("How far the kinematic conclusions carry over: {}", sec.cell(["table1", "carry_over", "statement"], "text"), kind="finding")
    sec.figure(
        study.figures["sixdof_table1"],
        "table1",
        "proposed, nelson and lqr: track over the path, error vs time, bank command vs flown (kinematic blue, 6-DoF red).",
    )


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
