"""``acvf simulate``: one closed-loop run of a law on a path in steady wind, with its metrics."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from acvf_design.commands.options import (
    PROPOSED,
    START,
    WIND,
    AirspeedOption,
    AmaxOption,
    BankLimitOption,
    DirectionOption,
    DurationOption,
    JsonOption,
    LawOption,
    ParamOption,
    PathOption,
    RollTauOption,
    StartOption,
    StepOption,
    WindOption,
    check_plot_file,
    emit,
    format_numbers,
    gather_params,
    parse_start,
    parse_wind,
    value_of,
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
    from acvf_design.sim.simulate import simulate as run

    plot = check_plot_file(plot)
    law_obj = get_law(value_of(law))
    params = gather_params(tuple(p.name for p in law_obj.params), param)
    speed, wind_direction = parse_wind(wind)
    model = Model.from_degrees(airspeed, speed, wind_direction, a_max, bank_limit_deg=bank_limit, roll_tau=roll_tau)
    spec = parse_path(path, direction=value_of(direction))  # the text becomes a spec here, once
    # duration None: the library's default horizon for this kind of path (15 s for y = f(x), 30 s for curves).
    result = run(spec, law_obj, parse_start(start), model, params, duration=duration, dt=dt, max_steps=max_steps)
    if plot is not None:
        import matplotlib

        matplotlib.use("Agg")  # the command line only writes the figure to a file
        write_plot(result.plot(), plot)
    m = result.metrics
    flags = flag_summary(result.history)
    payload = {**result.to_dict(), "peak_accel": m.peak_accel, "path_description": spec.describe(), "curve_flags": flags}
    settle = f"{m.settling_time_s:.3f} s" if m.settled else f"did not settle within {m.duration_s:g} s"
    text = "\n".join(
        [
            f"{law_obj.name} on {spec.label()}, start {format_numbers(start)}, v_a = {airspeed:g} m/s, wind {format_numbers(wind)}",
            *([f"  {spec.describe()}"] if spec.is_curve else []),
            f"  settling time (|e| <= 0.2 m): {settle}",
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
