"""``acvf verify``: sample the Lyapunov derivatives of a sliding-mode law, refine counterexamples, certify what holds."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from acvf_design.commands.options import (
    PROPOSED,
    WIND,
    AircraftOption,
    AirspeedOption,
    AmaxOption,
    BankLimitOption,
    Choice,
    DirectionOption,
    JsonOption,
    LawName,
    ParamOption,
    RollDelayOption,
    RollRateOption,
    RollTauOption,
    VehicleFileOption,
    WindOption,
    emit,
    finite,
    gather_params,
    parse_wind,
    value_of,
    with_roll,
)


class Design(Choice):
    """How the box is sampled: a scrambled, seeded Sobol sequence or a grid."""

    sobol = "sobol"
    grid = "grid"


def verify(
    path: Annotated[
        str,
        typer.Option(
            "--path",
            help='Explicit path y = f(x), e.g. "10*sin(0.05*x)" (the box is sampled in x and e = f(x) - y); or a curve '
            '"implicit: PHI" / "parametric: X, Y; t in [A, B]" (the box is sampled in x and y).',
        ),
    ] = "10*sin(0.05*x)",
    direction: DirectionOption = None,
    law: Annotated[
        LawName,
        typer.Option(
            "--law",
            case_sensitive=False,
            help="proposed (sat, eq. 19) or proposed-sign (eq. 16): the laws whose Lyapunov analysis is the paper's; others are refused.",
        ),
    ] = PROPOSED,
    mu: Annotated[float, typer.Option("--mu", help="Weight μ > 0 of the course error in V = e²/2 + μχ̃²/2 (eq. 21).")] = 1.0,
    param: ParamOption = None,
    airspeed: AirspeedOption = 10.0,
    wind: WindOption = WIND,
    samples: Annotated[int, typer.Option("--samples", help="Number of samples of the box (Sobol), or about that many (grid).")] = 65536,
    max_samples: Annotated[
        int, typer.Option("--max-samples", help="Refuse more samples than this (about a minute of sampling per 1e8); raise it to run more.")
    ] = 2**28,
    design: Annotated[
        Design, typer.Option("--design", case_sensitive=False, help="Sampling design: Sobol (scrambled, seeded) or a grid.")
    ] = Design.sobol,
    seed: Annotated[int, typer.Option("--seed", help="Seed of the Sobol scrambling (the Monte Carlo starts use seed + 1).")] = 0,
    box: Annotated[
        tuple[float, float, float, float] | None,
        typer.Option(
            "--box",
            metavar="XMIN XMAX EMIN EMAX",
            help="Sampled box: x along the path (m) and error e = f(x) - y (m); default -150 150 -40 40. On a curve XMIN XMAX "
            "YMIN YMAX in x and y, default the curve's bounding box grown by max(20 m, 25 %). Or the comma form "
            "XMIN,XMAX,EMIN,EMAX[,CHIMIN_DEG,CHIMAX_DEG], the last two for --box-course.",
        ),
    ] = None,
    box_course: Annotated[
        tuple[float, float] | None,
        typer.Option("--box-course", metavar="CHIMIN_DEG CHIMAX_DEG", help="The box's course range (deg); default every course."),
    ] = None,
    worst: Annotated[int, typer.Option("--worst", help="Number of worst samples kept (up to 16 of them refined with IPOPT).")] = 5,
    refine: Annotated[bool, typer.Option("--refine/--no-refine", help="Refine the worst samples with CasADi + IPOPT.")] = True,
    certify: Annotated[
        bool,
        typer.Option(
            "--certify/--no-certify",
            help="Interval branch-and-bound proof of Proposition 1 on |e| >= --e-min where the symbolic proof does not reduce.",
        ),
    ] = True,
    e_min: Annotated[
        float, typer.Option("--e-min", help="Smallest |e| (m) of the interval certificate's region (V̇₁ = 0 at e = 0).")
    ] = 0.01,
    mc_cases: Annotated[
        int, typer.Option("--mc-cases", help="Monte Carlo: closed-loop runs from random starts in the box (0: none).")
    ] = 64,
    mc_duration: Annotated[float, typer.Option("--mc-duration", help="Monte Carlo horizon T (s): a case counts as settled by T.")] = 20.0,
    mc_dt: Annotated[float, typer.Option("--mc-dt", help="Monte Carlo RK4 step (s).")] = 1e-3,
    out: Annotated[Path | None, typer.Option("--out", help="Also write the full verification result (JSON) to this file.")] = None,
    bank_limit: BankLimitOption = None,
    roll_tau: RollTauOption = 0.0,
    roll_rate_limit: RollRateOption = None,
    roll_delay: RollDelayOption = 0.0,
    vehicle: VehicleFileOption = None,
    aircraft: AircraftOption = None,
    a_max: AmaxOption = None,
    fail_on_counterexample: Annotated[
        bool,
        typer.Option(
            "--fail-on-counterexample",
            help="Exit with status 1 when any check found a counterexample (for CI pipelines); the result is still printed and written.",
        ),
    ] = False,
    as_json: JsonOption = False,
) -> None:
    """Check Proposition 1, the reaching condition (18) and Theorem 1 of a law on a path, and report what holds.

    Samples V̇ of the composite V = e²/2 + μχ̃²/2 (Theorem 1's proof step), V̇₁ on the manifold χ = χ_d
    (Proposition 1) and V̇₂ (18) over a box in (x, e, χ); refines the worst samples with IPOPT to a
    counterexample checked in interval arithmetic and flies the closed loop from it; proves Proposition 1
    symbolically (else certifies it with interval branch-and-bound on the box); proves the reaching
    condition by differentiating χ̃ along the closed-loop vector field; checks the cascade argument
    (convergence from every start); and flies Monte Carlo starts. The model's a_max and bank limit are
    flown as the simulator flies them. With --roll-tau the proofs and (x, e, χ) samples are about the model
    without the lag (τ = 0), the Monte Carlo starts fly the lag, and a "lag" section says per claim whether
    it holds for the lagged model, was not shown, or fails (with a counterexample), from samples of
    (x, e, χ, φ) and runs of the lagged closed loop from them (--mc-cases, --mc-duration, --mc-dt).
    Each check has a status — certified (with its proof, symbolic or interval, and scope), counterexample,
    no_violation_sampled (empirical), undecided or not_attempted — and its counts; the top-level status is
    Theorem 1's composite claim. With --fail-on-counterexample a counterexample in any check exits 1.
    """
    import json

    from acvf_design.analysis.verify import VerifyOptions, require_verified_law
    from acvf_design.analysis.verify import verify as run
    from acvf_design.errors import ParameterError
    from acvf_design.fileio import atomic_write_text
    from acvf_design.laws import get_law
    from acvf_design.paths import parse_path
    from acvf_design.sim.model import Model
    from acvf_design.workload import check_output_file

    law, direction, design = value_of(law), value_of(direction), value_of(design)
    if out is not None and out.is_dir():
        raise ParameterError(f"--out {out} is a folder: give the name of the JSON file to write")
    check_output_file(out, "--out")  # before any sampling: /proc/x.json or a file's "subfolder" is refused now
    law_obj = get_law(law)
    require_verified_law(law_obj)
    params = gather_params(tuple(p.name for p in law_obj.params), param)
    if not mu > 0:
        raise ParameterError(f"mu must be positive, got {mu:g}")
    params["mu"] = mu
    if mc_cases < 0:
        raise ParameterError(f"--mc-cases must be 0 or more, got {mc_cases}")
    wind_speed, wind_direction = parse_wind(wind)
    model = Model.from_degrees(airspeed, wind_speed, wind_direction, bank_limit_deg=bank_limit, roll_tau=roll_tau, a_max=a_max)
    model = with_roll(model, roll_rate_limit, roll_delay, vehicle, aircraft)
    spec = parse_path(path, direction=direction)  # the one parse of the text: the checks take the spec
    sampled = _sampled_box(spec, box, box_course)
    if spec.is_curve:
        # the curve checks sample (x, y) and (x, y, chi); the refinement, the certificate and the Monte Carlo runs are the explicit chart's
        options = VerifyOptions(samples=samples, seed=seed, max_samples=max_samples)
        result = run(spec, law_obj, params, model, sampled, options=options, progress=not as_json)
        payload = result.to_dict()
        payload["montecarlo"] = None
        payload["note"] = (
            "on curves the IPOPT refinement, the interval certificate and the Monte Carlo runs are not done "
            "(they work in the explicit path's (x, e) chart); see general_curves_table() for closed-loop runs on curves"
        )
    else:
        options = VerifyOptions(
            samples=samples,
            seed=seed,
            max_samples=max_samples,
            design=design,
            worst=worst,
            refine=refine,
            certify=certify,
            e_min=e_min,
            montecarlo_cases=mc_cases,
            montecarlo_duration=mc_duration,
            montecarlo_dt=mc_dt,
        )
        result = run(spec, law_obj, params, model, sampled, options=options, progress=not as_json)
        payload = result.to_dict()
    if out is not None:
        atomic_write_text(out, json.dumps(payload, indent=2, allow_nan=False) + "\n")
    emit(payload, as_json, result.summary())
    _exit_on_counterexample(payload, fail_on_counterexample)


def _sampled_box(spec: Any, box: tuple[float, ...] | None, course: tuple[float, ...] | None) -> Any:
    """The box ``--box`` and ``--box-course`` give: a :class:`Box` on y = f(x), a :class:`CurveBox` on a curve.

    Without either, :class:`Box`'s default on y = f(x) and ``None`` (the traced curve's box) on a curve.
    """
    import dataclasses
    import math

    from acvf_design.analysis.verify import Box, CurveBox

    sides = {}
    if course is not None:
        sides["chi"] = tuple(math.radians(v) for v in finite(course, "--box-course", course))
    if box is not None:
        a0, a1, b0, b1 = finite(box, "--box", box)
        sides.update({"x": (a0, a1), ("y" if spec.is_curve else "e"): (b0, b1)})
    if not spec.is_curve:
        return Box(**sides)
    if box is None:
        return dataclasses.replace(CurveBox.around(spec), **sides) if sides else None
    return CurveBox(**sides)


def _exit_on_counterexample(payload: dict, enabled: bool) -> None:
    """Exit with status 1 when ``enabled`` and any check of ``payload`` found a counterexample."""
    from acvf_design.analysis.verify import STATUS_COUNTEREXAMPLE

    if enabled and STATUS_COUNTEREXAMPLE in payload.get("statuses", {}).values():
        raise typer.Exit(1)


def register(app: typer.Typer) -> None:
    """Add ``acvf verify`` to ``app``.

    Parameters
    ----------
    app
        The typer app; :data:`acvf_design.commands.cli.COMMANDS` lists the modules whose commands it has.

    Examples
    --------
    >>> app = typer.Typer()
    >>> register(app)
    >>> [command.callback.__name__ for command in app.registered_commands]
    ['verify']
    """
    app.command()(verify)


__all__ = ["register"]
