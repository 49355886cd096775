"""``acvf simulate``: one closed-loop run of a law on a path in steady wind, with its metrics."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from acvf_design.commands.common import (
    AirspeedOption,
    AlphaOption,
    AmaxOption,
    BankLimitOption,
    DirectionOption,
    DurationOption,
    EpsOption,
    EtaOption,
    JsonOption,
    KOption,
    LawOption,
    ParamOption,
    PathOption,
    RollTauOption,
    StartOption,
    StepOption,
    WindOption,
    emit,
    gather_params,
    parse_start,
    parse_wind,
)

ORDER = 20

#: Figure formats ``--plot`` writes (by suffix; none means PNG).
PLOT_FORMATS = ("png", "svg", "pdf", "jpg", "jpeg", "webp", "tif", "tiff", "eps", "ps")


def check_plot_file(path: Path | None, option: str = "--plot") -> Path | None:
    """``path`` checked as a figure file to write, before any work is done.

    Parameters
    ----------
    path
        The figure's file name (its suffix names the format; none means PNG), or ``None``.
    option
        The option's name, for the error message.

    Returns
    -------
    pathlib.Path or None
        ``path`` as a :class:`~pathlib.Path`.

    Raises
    ------
    ParameterError
        For a folder, an unknown format, a parent that is a file, or a folder that cannot be written
        (:func:`acvf_design.workload.check_output_file`).
    """
    if path is None:
        return None
    from acvf_design.errors import ParameterError
    from acvf_design.workload import check_output_file

    path = Path(path)
    if path.is_dir() or str(path).endswith(("/", "\\")):
        raise ParameterError(f"{option} {path} is a folder; give a file name such as {path / 'run.png'}")
    suffix = path.suffix.lstrip(".").lower()
    if suffix and suffix not in PLOT_FORMATS:
        raise ParameterError(f"{option} {path}: unknown figure format '.{suffix}'; use one of {', '.join('.' + f for f in PLOT_FORMATS)}")
    check_output_file(path, option)
    return path


def write_plot(figure: object, path: Path, option: str = "--plot") -> None:
    """Write ``figure`` to ``path`` atomically; a file-system refusal is a one-line error."""
    from acvf_design.errors import ParameterError
    from acvf_design.sim.plotting import save_figure

    try:
        save_figure(figure, path)
    except OSError as exc:
        raise ParameterError(f"cannot write {option} {path}: {exc.strerror or exc}") from None


def simulate(
    path: PathOption = "10*sin(0.05*x)",
    direction: DirectionOption = None,
    start: StartOption = "-100,-20,90",
    airspeed: AirspeedOption = 10.0,
    wind: WindOption = "5,30",
    law: LawOption = "proposed",
    k: KOption = None,
    eta: EtaOption = None,
    eps: EpsOption = None,
    alpha: AlphaOption = None,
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
    law_obj = get_law(law)
    params = gather_params(tuple(p.name for p in law_obj.params), {"k": k, "eta": eta, "eps": eps, "alpha": alpha}, param)
    speed, wind_direction = parse_wind(wind)
    model = Model.from_degrees(airspeed, speed, wind_direction, a_max, bank_limit_deg=bank_limit, roll_tau=roll_tau)
    spec = parse_path(path, direction=direction)  # the text becomes a spec here, once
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
            f"{law_obj.name} on {spec.label()}, start {start}, v_a = {airspeed:g} m/s, wind {wind}",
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
    """Add ``simulate`` to ``app``."""
    app.command()(simulate)
