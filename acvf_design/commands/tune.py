"""``acvf tune``: design a law's gains by optimisation (least effort, settled by a time, bank within a limit)."""

from __future__ import annotations

import math
import sys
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
    PathOption,
    RollDelayOption,
    RollRateOption,
    RollTauOption,
    VehicleFileOption,
    check_plot_file,
    emit,
    format_numbers,
    parse_numbers,
    parse_start,
    parse_wind,
    value_of,
    with_roll,
    write_plot,
)

# typer has no list of tuples: each --start or --wind arrives as one comma-separated word (options.number_words)
StartsOption = Annotated[
    list[str] | None,
    typer.Option(
        "--start",
        metavar="X Y CHI_DEG",
        help=f"Start position (m) and course (deg); or X,Y,CHI_DEG. Repeatable: every start is flown in every wind; default {format_numbers(START)}.",
    ),
]
WindsOption = Annotated[
    list[str] | None,
    typer.Option(
        "--wind",
        metavar="SPEED DIR_DEG",
        help=f"Steady wind (m/s, deg toward); or SPEED,DIR_DEG. Repeatable: the scenario set is starts x winds; default {format_numbers(WIND)}.",
    ),
]


def tune(
    path: PathOption = "10*sin(0.05*x)",
    direction: DirectionOption = None,
    law: LawOption = PROPOSED,
    start: StartsOption = None,
    wind: WindsOption = None,
    airspeed: AirspeedOption = 10.0,
    settle_by: Annotated[
        float, typer.Option("--settle-by", help="Every scenario must settle (|e| <= --band to the end) by this time (s).")
    ] = 6.0,
    bank_limit: BankLimitOption = None,
    roll_tau: RollTauOption = 0.0,
    roll_rate_limit: RollRateOption = None,
    roll_delay: RollDelayOption = 0.0,
    vehicle: VehicleFileOption = None,
    aircraft: AircraftOption = None,
    band: BandOption = 0.2,
    a_max: AmaxOption = None,
    robust: Annotated[
        str, typer.Option("--robust", help="Combine the scenarios by their worst cost or their mean: worst | mean.")
    ] = "worst",
    weight_settling: Annotated[
        float, typer.Option("--weight-settling", help="Add this many m²/s³ per second of settling time to the effort (default 0).")
    ] = 0.0,
    duration: DurationOption = None,
    dt: Annotated[float, typer.Option("--dt", help="RK4 step of the tuning runs (s); the result is checked at --check-dt.")] = 2e-3,
    check_dt: Annotated[float, typer.Option("--check-dt", help="RK4 step of the check runs (s): acvf simulate's default.")] = 1e-3,
    seed: Annotated[int, typer.Option("--seed", help="Seed of the optimiser (the same seed gives the same gains).")] = 0,
    popsize: Annotated[int, typer.Option("--popsize", help="Population per tuned gain (differential evolution).")] = 10,
    maxiter: Annotated[int, typer.Option("--maxiter", help="Generations at most.")] = 40,
    tol: Annotated[float, typer.Option("--tol", help="Relative convergence tolerance of the population's costs.")] = 1e-3,
    bounds: Annotated[
        list[str] | None, typer.Option("--bounds", help="Search bounds NAME=LOW:HIGH of a gain (repeatable); default the law's.")
    ] = None,
    gains: Annotated[
        str | None, typer.Option("--gains", help="Tune only these gains (comma-separated); the rest keep their defaults.")
    ] = None,
    plot: Annotated[Path | None, typer.Option("--plot", help="Write the figure (history and per-scenario metrics) here.")] = None,
    scheduler: Annotated[
        str | None,
        typer.Option(
            "--scheduler",
            help="Evaluate each generation on a dask.distributed scheduler, e.g. tcp://127.0.0.1:8786, in chunks "
            "(the same gains as locally for the same --seed). Pays only for generations far above a second of "
            "local kernel time, on workers on other machines (default: here, one batch per generation).",
        ),
    ] = None,
    connect_timeout: Annotated[float, typer.Option("--connect-timeout", help="Seconds to wait for the Dask scheduler.")] = 30.0,
    as_json: JsonOption = False,
) -> None:
    """Tune a law's gains: least effort ∫a_u² over a scenario set, settled by --settle-by, bank within --bank-limit.

    When no candidate meets the constraints the best one found is still printed (``feasible: false``, its
    gains and its ``violation``) and the exit status is 2, as for any infeasible request. With --dt other
    than --check-dt the settling constraint keeps a margin of max(1 % of --settle-by, 0.01 s): --settle-by
    must be above it.

    Differential evolution hands over a whole generation (population x scenarios) at once, flown as one batch
    on the compiled kernel on every core. With --scheduler the generation is split into chunks evaluated on
    Dask workers and gathered in order: worth it only when a generation takes many seconds here (large
    --popsize, many --start x --wind, long horizons).
    """
    from acvf_design.analysis.tune import scenario_set
    from acvf_design.analysis.tune import tune as run
    from acvf_design.errors import InfeasibleError, ParameterError
    from acvf_design.laws import get_law
    from acvf_design.paths import parse_path
    from acvf_design.sim.model import Model

    plot = check_plot_file(plot)  # before the optimisation: an unwritable figure is refused now, not after it
    if scheduler is not None:
        from acvf_design.analysis.tune.distributed import check_connect_timeout

        connect_timeout = check_connect_timeout(connect_timeout)
    law_obj = get_law(value_of(law))
    starts = [parse_start(s) for s in (start or [START])]
    winds = []
    for text in wind or [WIND]:
        speed, direction_deg = parse_wind(text)
        winds.append((speed, math.radians(direction_deg)))
    if bank_limit is not None and not (0 < bank_limit < 90):
        raise ParameterError(f"--bank-limit must be between 0 and 90 degrees, got {bank_limit:g}")
    span = {}
    for item in bounds or []:
        name, sep, rest = item.partition("=")
        if not sep:
            raise ParameterError(f"--bounds needs NAME=LOW:HIGH, got {item!r}")
        low, high = parse_numbers(rest.replace(":", ","), 2, f"--bounds {name.strip()}=LOW:HIGH")
        span[name.strip()] = (low, high)
    only = [g.strip() for g in gains.split(",") if g.strip()] if gains else None
    spec = parse_path(path, direction=value_of(direction))
    model = Model(airspeed, winds[0][0], winds[0][1], a_max, math.radians(bank_limit) if bank_limit is not None else None, roll_tau)
    model = with_roll(model, roll_rate_limit, roll_delay, vehicle, aircraft)
    result = run(
        spec,
        law_obj,
        scenario_set(starts, winds),
        model,
        settle_by,
        duration=duration,
        robust=robust,
        weight_settling=weight_settling,
        seed=seed,
        popsize=popsize,
        maxiter=maxiter,
        tol=tol,
        dt=dt,
        check_dt=check_dt,
        bounds=span,
        only=only,
        show_progress=sys.stderr.isatty(),
        scheduler=scheduler,
        connect_timeout=connect_timeout,
        band=band,
    )
    if plot is not None:
        import matplotlib

        matplotlib.use("Agg")  # the command line only writes the figure to a file
        write_plot(result.plot(), plot)
    emit(result.to_dict(), as_json, _text(result))
    reason = result.infeasible_reason()
    if reason is not None:
        # the best candidate is printed above (feasible: false, its gains and violation); the exit status is the
        # one of every infeasible request (acvf ocp's too): 2, with one line on stderr
        raise InfeasibleError(reason)


def _text(result: object) -> str:
    from acvf_design.analysis.tune import TuneResult

    assert isinstance(result, TuneResult)
    p = result.problem
    lines = [
        f"{result.law} on {result.path}: tuned for least effort, settled (|e| <= {p['band_m']:g} m) by {p['settle_by_s']:g} s"
        + (f", roll lag {p['roll_tau_s']:g} s" if p["roll_tau_s"] else "")
        + (f", bank within {p['bank_limit_deg']:g} deg" if p["bank_limit_deg"] is not None else "")
        + f" ({p['robust']} of {len(p['scenarios'])} scenario(s); {result.evaluations} candidates, {result.elapsed_s:.1f} s)",
        "  gains (tuned / law's own): " + ", ".join(f"{k} = {v:.4g} / {result.paper_gains[k]:.4g}" for k, v in result.gains.items()),
    ]
    for label, checks in (("tuned", result.tuned), ("own", result.paper)):
        for c in checks or []:
            m = c.metrics
            if m is None:
                lines.append(f"  {label:5s} {c.case.to_dict()}: {c.error}")
                continue
            settle = f"{m.settling_time_s:.2f} s" if m.settled and m.settling_time_s is not None else "not settled"
            bank = f"{math.degrees(c.peak_bank):.2f} deg" if c.peak_bank is not None else "-"
            x, y, chi = c.case.start
            lines.append(
                f"  {label:5s} start ({x:g}, {y:g}, {math.degrees(chi):g} deg), wind {c.case.wind_speed:g} m/s toward "
                f"{math.degrees(c.case.wind_direction):g} deg: settling {settle}, effort {m.control_effort:.2f} m²/s³, peak bank {bank}"
                + ("" if c.ok else "  (misses a constraint)")
            )
    lines.append("  " + ("every check run meets the constraints" if result.verified else "NOT every check run meets the constraints"))
    return "\n".join(lines)


def register(app: typer.Typer) -> None:
    """Add ``acvf tune`` to ``app``.

    Parameters
    ----------
    app
        The typer app; :data:`acvf_design.commands.cli.COMMANDS` lists the modules whose commands it has.

    Examples
    --------
    >>> app = typer.Typer()
    >>> register(app)
    >>> [command.callback.__name__ for command in app.registered_commands]
    ['tune']
    """
    app.command()(tune)


__all__ = ["register"]
