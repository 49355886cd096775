"""``acvf ocp``: the best-found minimum effort for settling by a given time, beside every law's effort."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from acvf_design.commands.options import (
    PROPOSED,
    START,
    WIND,
    AircraftOption,
    AirspeedOption,
    AmaxOption,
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
)

#: The paper's settling band (m), :data:`acvf_design.sim.metrics.SETTLING_BAND` (not imported: the CLI starts without the simulator).
SETTLING_BAND = 0.2

if TYPE_CHECKING:
    from acvf_design.analysis.ocp import LawRun, OcpResult
    from acvf_design.sim.model import Model
    from acvf_design.sim.simulate import SimResult


SettleByOption = Annotated[
    float | None,
    typer.Option(
        "--settle-by",
        help="Settle within --band by this time (s) and stay; default the --law's own settling time (with a roll lag the law "
        "never brings into the band, its settling time without the lag).",
    ),
]
BandOption = Annotated[float, typer.Option("--band", help="Half-width of the settling band (m): |e| <= M from --settle-by on.")]
IntervalsOption = Annotated[int, typer.Option("--intervals", help="Shooting intervals N (the 2N check doubles it).")]
PerturbOption = Annotated[int, typer.Option("--perturbations", help="Perturbed warm starts per law trajectory.")]
RefineOption = Annotated[bool, typer.Option("--refine/--no-refine", help="Check the discretisation by solving again at 2N.")]
LawsOption = Annotated[
    str | None, typer.Option("--laws", help="Comma-separated laws to warm-start from and compare (default: every registered law).")
]
PlotOption = Annotated[Path | None, typer.Option("--plot", help="Write the optimum over the --law's run (PNG or SVG) here.")]
JobsOption = Annotated[int, typer.Option("--jobs", help="Processes flying the laws and solving the starts (1: in turn; 0: one per core).")]
AllStartsOption = Annotated[bool, typer.Option("--all-starts", help="Solve every planned start (no stop once the best is agreed on).")]


def ocp(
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
    settle_by: SettleByOption = None,
    band: BandOption = SETTLING_BAND,
    intervals: IntervalsOption = 750,
    perturbations: PerturbOption = 1,
    refine: RefineOption = True,
    laws: LawsOption = None,
    plot: PlotOption = None,
    jobs: JobsOption = 0,
    all_starts: AllStartsOption = False,
    as_json: JsonOption = False,
) -> None:
    """Minimum ∫a_u² dt over course-rate histories that settle within --band (0.2 m) by --settle-by (CasADi + IPOPT).

    Warm-started from every law's closed-loop run, each law flown after a held course (straight flight
    for a quarter of --settle-by) and perturbed copies; the result is the best
    local optimum found, not a certified minimum. The --law (with its --param values) is reported beside
    it; an infeasible request is an error with IPOPT's status, never a number. With --roll-tau the bank
    is a state (wings level at the start) and the commanded bank the control, and the laws fly the same lag.
    """
    import sys

    from tqdm import tqdm

    from acvf_design.analysis.ocp import DEFAULT_STOPPING, OcpProblem, law_runs, solve_ocp
    from acvf_design.analysis.ocp.problem import check_intervals, check_request
    from acvf_design.errors import ParameterError
    from acvf_design.laws import get_law
    from acvf_design.paths import parse_path
    from acvf_design.sim.model import Model

    law, direction = value_of(law), value_of(direction)
    # What the request costs and where it writes, refused before anything is parsed, flown or built.
    check_intervals(intervals, option="--intervals")
    if jobs < 0:
        raise ParameterError(f"--jobs must be a whole number >= 0 (0: one per core), got {jobs}")
    plot = check_plot_file(plot)  # a folder, an unknown format or a folder that cannot be written
    law_obj = get_law(law)
    params = gather_params(tuple(p.name for p in law_obj.params), param)
    speed, wind_direction = parse_wind(wind)
    model = Model.from_degrees(airspeed, speed, wind_direction, a_max, bank_limit_deg=bank_limit, roll_tau=roll_tau)
    model = with_roll(model, roll_rate_limit, roll_delay, vehicle, aircraft)
    start_state = parse_start(start)
    spec = parse_path(path, direction=direction)
    duration = spec.default_duration_s if duration is None else duration
    # Refuse a malformed request before any law is flown (a missing --settle-by is checked later).
    check_request(settle_by if settle_by is not None else 0.5 * duration, duration, intervals, band, start=start_state)
    if perturbations < 0:
        raise ParameterError(f"--perturbations must be >= 0, got {perturbations}")
    # a model the problem refuses (a roll lag with a_max) is refused before any law is flown
    OcpProblem(spec, settle_by if settle_by is not None else 0.5 * duration, start_state, model, duration, intervals, band)
    runs = law_runs(spec, start_state, model, duration, _law_names(law, laws), {law: params}, dt, jobs=jobs, band=band)
    chosen = next(r for r in runs if r.law == law)
    if chosen.sim is None:
        raise ParameterError(f"law {law!r} failed on this scenario: {chosen.error}")
    deadline, why = _settle_by(chosen, settle_by, duration, band, spec, start_state, model, params, dt)
    problem = OcpProblem(spec, deadline, start_state, model, duration, intervals, band)
    show = sys.stderr.isatty() and not as_json
    with tqdm(desc="ocp starts", unit="start", disable=not show, leave=False) as bar:
        stopping = None if all_starts else DEFAULT_STOPPING
        result = solve_ocp(
            problem, runs=runs, perturbations=perturbations, refine=refine, progress=lambda _: bar.update(1), jobs=jobs, stopping=stopping
        )
    if plot is not None:
        _write_plot(plot, result, chosen.sim, law)
    payload = result.to_dict()
    payload["law"] = next(g for g in result.laws if g.law == law).to_dict()
    if why:
        payload["settle_by_source"] = why
    emit(payload, as_json, _text(result, start, wind, why))


def _law_names(law: str, laws: str | None) -> list[str]:
    """The laws to fly: ``--laws`` (default every registered one), with ``--law`` first when it is not among them."""
    from acvf_design.laws import get_law, law_names

    names = [n.strip() for n in laws.split(",") if n.strip()] if laws is not None else law_names()
    names = [get_law(name).name for name in names]  # any case (L1 is l1); an unknown name is a one-line error, not a skipped start
    return names if law in names else [law, *names]


def _settle_by(
    chosen: LawRun,
    settle_by: float | None,
    duration: float,
    band: float,
    spec: Any,
    start: tuple[float, float, float],
    model: Model,
    params: dict[str, float],
    dt: float,
) -> tuple[float, str | None]:
    """``--settle-by``, or the chosen law's own settling time, and where it came from when that is not plain.

    With a roll lag under which the law never enters the band, the deadline is its settling time on the
    same model without the lag (said in the result), so that ``acvf ocp --roll-tau S`` poses a problem.
    """

    from acvf_design.analysis.ocp.warm_starts import simulate_law
    from acvf_design.errors import ParameterError

    if settle_by is not None:
        return settle_by, None
    m = chosen.sim.metrics  # type: ignore[union-attr]
    if m.settled and m.settling_time_s is not None:
        return float(m.settling_time_s), None
    never = f"law {chosen.law!r} does not settle within {band:g} m in {duration:g} s"
    if not model.lagged:
        raise ParameterError(f"{never}; give --settle-by")
    static = model.without_lag()
    free = simulate_law(spec, chosen.law, start, static, params, duration, dt, band)
    fm = free.sim.metrics if free.sim is not None else None
    if fm is None or not fm.settled or fm.settling_time_s is None:
        raise ParameterError(f"{never}, with or without the roll lag; give --settle-by")
    return float(fm.settling_time_s), (
        f"{never} with the roll lag (final |e| {abs(m.final_error_m):.3g} m): --settle-by defaults to its settling time "
        f"without the lag, {fm.settling_time_s:.4g} s"
    )


def _write_plot(plot: Path, result: OcpResult, sim: SimResult, law: str) -> None:
    """The optimum over the law's run, written to ``plot`` (its suffix picks the format)."""
    import io

    from acvf_design.errors import ParameterError
    from acvf_design.fileio import atomic_write_bytes
    from acvf_design.sim.plotting import plot_runs

    fig = plot_runs([result.trajectory, sim], labels=[result.trajectory.label, law])
    buffer = io.BytesIO()
    fig.savefig(buffer, format=plot.suffix.lstrip(".") or "png", dpi=120)
    try:
        atomic_write_bytes(plot, buffer.getvalue())
    except OSError as exc:  # the folder changed since it was checked
        raise ParameterError(f"cannot write --plot {plot}: {exc.strerror or exc}") from None


def _text(result: OcpResult, start: tuple[float, ...], wind: tuple[float, ...], why: str | None = None) -> str:
    """The human-readable report: the best-found effort, IPOPT, times, the 2N check, every law beside it, warnings."""
    from acvf_design.analysis.ocp import BOUND_KIND

    problem = result.problem
    settle_by = problem.settle_by
    lines = [
        f"minimum effort to settle within {problem.band:g} m by {settle_by:.4g} s on path '{problem.spec.text}'"
        f" (start {format_numbers(start)}, wind {format_numbers(wind)}, {problem.horizon:g} s, N = {problem.intervals})",
    ]
    roll = result.to_dict().get("roll")
    if roll is not None:
        lines.append(
            f"  roll lag:      tau = {roll['time_constant_s']:g} s"
            + (f", rate limit {roll['rate_limit_deg_s']:g} deg/s" if roll["rate_limit_deg_s"] is not None else "")
            + (f", delay {roll['delay_s']:g} s" if roll["delay_s"] else "")
            + f", wings level at the start; {roll['formulation'].split(':', 1)[0]} transcription"
        )
    if why:
        lines.append(f"  settle-by:     {why}")
    lines += [
        f"  best found:    {result.effort_best_found:.2f} m²/s³  ({BOUND_KIND})",
        f"  IPOPT:         {result.solver_status}, {result.iterations} iterations, best start: {result.best_start}",
        f"  time:          build {result.build_time_s:.3f} s, solve {result.solve_time_s:.2f} s over {len(result.starts)} starts",
    ]
    ref = result.refinement
    if ref is not None:
        if ref["bound"] is not None:
            lines.append(f"  2N check:      N = {ref['intervals']}: {ref['bound']:.2f} ({100 * ref['rel_diff']:.3g} % apart)")
        else:
            lines.append(f"  2N check:      N = {ref['intervals']}: no solution ({ref['status']})")
    lines.append(f"  {'law':<16}{'settling (s)':>14}{'effort':>12}{'effort/best':>14}")
    for g in result.laws:
        settle = f"{g.settling_time_s:.3f}" if g.settling_time_s is not None else "not settled"
        flag = "" if g.settles_by_deadline else f"  (settles after {settle_by:.4g} s)" if g.settled else ""
        lines.append(f"  {g.law:<16}{settle:>14}{g.control_effort:>12.2f}{g.ratio_to_best_found:>14.3f}{flag}")
    for name, why in result.skipped_laws.items():
        lines.append(f"  {name:<16} skipped: {why}")
    for warning in (result.curve or {}).get("warnings", []):
        lines.append(f"  warning: {warning}")
    return "\n".join(lines)


def register(app: typer.Typer) -> None:
    """Add ``acvf ocp`` to ``app``.

    Parameters
    ----------
    app
        The typer app; :data:`acvf_design.commands.cli.COMMANDS` lists the modules whose commands it has.

    Examples
    --------
    >>> app = typer.Typer()
    >>> register(app)
    >>> [command.callback.__name__ for command in app.registered_commands]
    ['ocp']
    """
    app.command()(ocp)


__all__ = ["register"]
