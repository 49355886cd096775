"""``acvf simulate``: one closed-loop run of a law on a path in steady wind, with its metrics."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import typer

from acvf_design.commands.options import (
    PROPOSED,
    START,
    WIND,
    AircraftOption,
    AirspeedOption,
    AmaxOption,
    BandOption,
    BankLimitOption,
    DirectionOption,
    DurationOption,
    JsonOption,
    LawOption,
    ParamOption,
    PathOption,
    RollDelayOption,
    RollRateOption,
    RollTauOption,
    StartOption,
    StepOption,
    VehicleFileOption,
    WindOption,
    check_plot_file,
    emit,
    format_numbers,
    gather_params,
    parse_start,
    parse_wind,
    value_of,
    with_roll,
    write_plot,
)


def simulate(
    path: PathOption = "10*sin(0.05*x)",
    direction: DirectionOption = None,
    start: StartOption = START,
    airspeed: AirspeedOption = 10.0,
    wind: WindOption = WIND,
    law: LawOption = PROPOSED,
    param: ParamOption = None,
    duration: DurationOption = None,
    dt: StepOption = 1e-3,
    a_max: AmaxOption = None,
    bank_limit: BankLimitOption = None,
    roll_tau: RollTauOption = 0.0,
    roll_rate_limit: RollRateOption = None,
    roll_delay: RollDelayOption = 0.0,
    vehicle: VehicleFileOption = None,
    aircraft: AircraftOption = None,
    band: BandOption = 0.2,
    plot: Annotated[Path | None, typer.Option("--plot", help="Write the four-panel figure (PNG or SVG) here.")] = None,
    max_steps: Annotated[
        int | None,
        typer.Option("--max-steps", help="Refuse runs of more RK4 steps than this (default $ACVF_MAX_STEPS, else 1000000: ~0.5 GB of histories)."),
    ] = None,
    as_json: JsonOption = False,
) -> None:
    """Fly a law on a path from a start in steady wind (RK4) and print settling time, effort and peak a_u."""
    from acvf_design.laws import get_law
    from acvf_design.paths import flag_summary, parse_path
    from acvf_design.sim.model import Model
    from acvf_design.sim.results import band_note
    from acvf_design.sim.simulate import simulate as run

    plot = check_plot_file(plot)
    law_obj = get_law(value_of(law))
    params = gather_params(tuple(p.name for p in law_obj.params), param)
    speed, wind_direction = parse_wind(wind)
    model = Model.from_degrees(airspeed, speed, wind_direction, a_max, bank_limit_deg=bank_limit, roll_tau=roll_tau)
    model = with_roll(model, roll_rate_limit, roll_delay, vehicle, aircraft)
    spec = parse_path(path, direction=value_of(direction))  # the text becomes a spec here, once
    # duration None: the library's default horizon for this kind of path (15 s for y = f(x), 30 s for curves).
    result = run(spec, law_obj, parse_start(start), model, params, duration=duration, dt=dt, max_steps=max_steps, band=band)
    if plot is not None:
        import matplotlib

        matplotlib.use("Agg")  # the command line only writes the figure to a file
        write_plot(result.plot(), plot)
    m = result.metrics
    flags = flag_summary(result.history)
    note = band_note(result.history, band)
    payload = {
        **result.to_dict(),
        "peak_accel": m.peak_accel,
        "path_description": spec.describe(),
        "curve_flags": flags,
        "band_note": note,
    }
    settle = f"{m.settling_time_s:.3f} s" if m.settled else f"did not settle within {m.duration_s:g} s"
    roll = ""
    if model.lagged:
        rate = "" if model.roll_rate_limit is None else f", rate limit {math.degrees(model.roll_rate_limit):.4g} deg/s"
        delay = f", delay {model.roll_delay:.3g} s" if model.roll_delay else ""
        roll = f", roll lag {model.roll_tau:.3g} s{rate}{delay}"
    if model.heading_form:
        roll += " (heading form: the wind is at or above the airspeed)"
    text = "\n".join(
        [
            f"{law_obj.name} on {spec.label()}, start {format_numbers(start)}, v_a = {airspeed:g} m/s, wind {format_numbers(wind)}{roll}",
            *([f"  {spec.describe()}"] if spec.is_curve else []),
            f"  settling time (|e| <= {band:g} m): {settle}",
            *([f"  {note}"] if note else []),
            f"  control effort  ∫a_u² dt:     {m.control_effort:.2f} m²/s³",
            f"  peak |a_u|:                   {m.peak_accel:.2f} m/s²",
            f"  overshoot:                    {m.overshoot_m:.4f} m",
            f"  final error:                  {m.final_error_m:.3g} m",
            *([f"  curve flags:                  {flags}"] if flags else []),
        ]
    )
    emit(payload, as_json, text)


def register(app: typer.Typer) -> None:
    """Add ``acvf simulate`` to ``app``.

    Parameters
    ----------
    app
        The typer app; :data:`acvf_design.commands.cli.COMMANDS` lists the modules whose commands it has.

    Examples
    --------
    >>> app = typer.Typer()
    >>> register(app)
    >>> [command.callback.__name__ for command in app.registered_commands]
    ['simulate']
    """
    app.command()(simulate)


__all__ = ["register"]
