"""The files ``acvf derive --out`` writes: generated Python and C, the derivation, and what ships beside the code.

The folder builds on its own: ``guidance.c``/``guidance.h`` (or ``<prefix>_guidance.*``), ``example_main.c``,
``test_runner.c`` with ``test_vectors.csv`` (the flight program at 30 digits), a ``Makefile`` and a
``README.md`` giving the one command that builds and runs both.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from acvf_design import symbols as S
from acvf_design.codegen.c99.source import CurveInit, c_sources
from acvf_design.codegen.flight import STATUS_BITS, STATUS_TEXT, FlightOptions, flight_program, frame_description
from acvf_design.codegen.python import numpy_source
from acvf_design.codegen.straight_line import float_literal
from acvf_design.codegen.templating import render
from acvf_design.codegen.vectors import vectors_csv
from acvf_design.geometry.parametric import closest_parameter
from acvf_design.laws import REQUIRED_OUTPUTS
from acvf_design.laws.derive import Derivation
from acvf_design.version import __version__

#: States in ``test_vectors.csv``.
N_VECTORS = 300
#: Tolerance of the test runner, relative to 1 + |value|: double agrees with the 30-digit reference to a few
#: rounding steps; float to what float rounding of the inputs and of every step allows (docs/codegen.md).
#: A value whose rounding bound is larger (its ``tol_NAME`` column, :func:`~acvf_design.codegen.vectors.vectors_csv`)
#: is checked to that bound instead.
TOLERANCE = {"double": 1e-7, "float": 2e-3}
#: Largest course rate (rad/s) an aircraft can be asked for: 10 rad/s at 10 m/s, about the slowest a
#: fixed-wing UAV flies, is a lateral acceleration of 100 m/s² (10 g), and more at any faster speed: beyond
#: any airframe (a 60° coordinated bank, 2 g, turns at 1.7 rad/s at 10 m/s). A path that demands more gets a warning.
MAX_TURN_RATE = 10.0
CFLAGS = "-std=c99 -O2 -Wall -Wextra -Werror -pedantic -Wconversion -Wshadow -Wdouble-promotion"
ANGLES = ("chi_t", "chi_d", "chi_c", "chi_tilde")
FLAGS = ("bank_limited", "guard", "evolute", "reseeded", "jump")


def _states_xy(derivation: Derivation, n: int, seed: int = 15) -> np.ndarray:
    """``n`` states (x, y, chi, v_g, [w_prev,] v_a, wind_x, wind_y) near the path, deterministic."""
    rng = np.random.default_rng(seed)
    spec = derivation.spec
    lines = spec.polylines()
    if lines:
        pts = np.vstack(lines)
        idx = rng.integers(0, len(pts), n)
        base = pts[idx]
        offset = rng.normal(0.0, 20.0, (n, 2))
        xy = base + offset
    else:
        xs = rng.uniform(-150.0, 150.0, n)
        f = spec.evaluate(xs)["f"]
        es = np.concatenate([[0.0, 1e-9, -40.0, 120.0, 300.0], rng.normal(0.0, 30.0, n - 5)])
        xy = np.column_stack([xs, np.broadcast_to(f, xs.shape) - es])
    chi = np.concatenate([[math.pi, -math.pi * 0.999, 0.0], rng.uniform(-math.pi, math.pi, n - 3)])
    v_a = rng.uniform(12.0, 20.0, n)
    v_a[: n // 10] = 0.0  # no airspeed given: the crab term is left out
    speed = rng.uniform(0.0, 0.6, n) * np.where(v_a > 0, v_a, 15.0)
    direction = rng.uniform(-math.pi, math.pi, n)
    wx, wy = speed * np.cos(direction), speed * np.sin(direction)
    air = np.where(v_a > 0, v_a, 15.0)
    cross = wx * np.sin(chi) - wy * np.cos(chi)
    v_g = wx * np.cos(chi) + wy * np.sin(chi) + np.sqrt(air**2 - cross**2)
    columns = [xy[:, 0], xy[:, 1], chi, v_g]
    if spec.has_projection_state:
        columns.append(np.asarray(closest_parameter(spec, xy[:, 0], xy[:, 1]), dtype=float))
    columns += [v_a, wx, wy]
    return np.column_stack(columns)


def _to_frame(states: np.ndarray, frame: str, curve: bool) -> np.ndarray:
    if frame == "xy":
        return states
    out = states.copy()
    out[:, 0], out[:, 1] = states[:, 1], states[:, 0]  # north = y, east = x
    out[:, 2] = np.arctan2(np.sin(math.pi / 2 - states[:, 2]), np.cos(math.pi / 2 - states[:, 2]))
    k = 5 if curve else 4
    out[:, k + 1], out[:, k + 2] = states[:, k + 2], states[:, k + 1]  # wind_n = wind_y, wind_e = wind_x
    return out


def _path_turn_rate(derivation: Derivation, states: np.ndarray) -> tuple[float, int]:
    """The largest |chi_t_dot| (rad/s) the path demands at ``states`` (toolkit frame), and at how many it is above :data:`MAX_TURN_RATE`.

    chi_t_dot is the rate of the path's tangent course at the state's speed and course: what a vehicle
    on the path must turn at, whatever the law. States in a curve's guard region (next to the evolute,
    where the closest point jumps) are left out.
    """
    from acvf_design.codegen.load import load_program

    program = derivation.program
    with np.errstate(all="ignore"):  # the inputs x, y, chi, v_g[, w_prev] are the states' first columns
        out = load_program(program, "numpy")(*[states[:, i] for i in range(len(program.inputs))], **program.defaults())
        rates = np.abs(np.broadcast_to(np.asarray(out["chi_t_dot"], dtype=float), (len(states),)))
        if "guard" in out:
            rates = np.where(np.asarray(out["guard"]) > 0.5, 0.0, rates)
    rates = np.where(np.isfinite(rates), rates, 0.0)
    return (float(rates.max()) if rates.size else 0.0), int((rates > MAX_TURN_RATE).sum())


def file_names(options: FlightOptions) -> tuple[str, str]:
    """``(c_file, header_file)``: ``guidance.c``/``.h``, or ``<prefix>_guidance.*`` with a prefix."""
    stem = "guidance" if options.prefix == "acvf" else f"{options.prefix}_guidance"
    return f"{stem}.c", f"{stem}.h"


@dataclass(frozen=True)
class GeneratedFolder:
    """What ``acvf derive --out`` writes, and what it found while making the test vectors.

    Attributes
    ----------
    files
        ``{file name: text}`` (see :func:`generated_files`).
    peak_turn_rate
        The largest turn rate |chi_t_dot| (rad/s) the path demands at the test states (0 when none is finite).
    warnings
        One line each: the path's turn rate (chi_t_dot) above :data:`MAX_TURN_RATE` at the test states.
    """

    files: dict[str, str]
    peak_turn_rate: float
    warnings: tuple[str, ...]


def generated_files(
    derivation: Derivation, options: FlightOptions | None = None, n_vectors: int = N_VECTORS, states: np.ndarray | None = None
) -> dict[str, str]:
    """``{file name: text}``: the code, the derivation and the folder that builds and checks it (:func:`generated_folder`'s files)."""
    return generated_folder(derivation, options, n_vectors, states).files


def generated_folder(
    derivation: Derivation, options: FlightOptions | None = None, n_vectors: int = N_VECTORS, states: np.ndarray | None = None
) -> GeneratedFolder:
    """The code, the derivation and the folder that builds and checks it, with the warnings on the path's demand.

    The C files carry the ``acvf_terms`` fields of the contract in ``docs/conventions.md`` (toolkit
    frame) and the flight-stack ``<prefix>_command`` in the frame of ``options``; the Python module also
    returns the law's extra terms (``e_dot``, ``omega``, ...) and has ``command``. All text is produced
    before anything is written, and is byte-identical for the same input.

    ``states`` (rows ``x, y, chi, v_g, [w_prev,] v_a, wind_x, wind_y`` in the toolkit frame) replaces the
    ``n_vectors`` states drawn near the path for ``test_vectors.csv`` (e.g. states along a simulated run).

    Parameters
    ----------
    derivation
        The law on the path (:func:`acvf_design.laws.derive.derive`).
    options
        Frame, precision, prefix and bank limit (default :class:`~acvf_design.codegen.flight.FlightOptions`).
    n_vectors
        States drawn near the path for the test vectors.
    states
        The test states instead of drawn ones.

    Returns
    -------
    GeneratedFolder
        The files, the peak turn rate at the test states and the warnings.
    """
    options = options or FlightOptions()
    title = f"Guidance law '{derivation.law.name}' on the path {derivation.spec.text}"
    # curves add their state and flags (w_star, guard, ...) to the C contract's fields
    c_program = derivation.program.subset(REQUIRED_OUTPUTS + derivation.geometry.extra_outputs())
    flight = flight_program(derivation.program, options, name=f"{options.prefix}_command")
    curve = None
    if derivation.spec.has_projection_state:
        d = derivation.geometry.derivatives
        spec = derivation.spec
        curve = CurveInit(d["X"], d["Y"], d["dX"], d["dY"], d["d2X"], d["d2Y"], spec.domain, spec.closed, S.t)
    c_file, h_file = file_names(options)
    c_text, h_text = c_sources(c_program, header_file=h_file, title=title, flight=flight, options=options, curve=curve)
    is_curve = derivation.spec.has_projection_state
    drawn = _states_xy(derivation, n_vectors) if states is None else np.asarray(states, dtype=float)
    states = _to_frame(drawn, options.frame, is_curve)
    command = f"cc {CFLAGS} -o example example_main.c {c_file} -lm && ./example && cc {CFLAGS} -o test_runner test_runner.c {c_file} -lm && ./test_runner test_vectors.csv"
    real = "float" if options.precision == "float" else "double"
    outputs = [n for n in flight.outputs]
    checks = []
    for i, name in enumerate(outputs):
        if name == "flags":
            continue
        kind = "angle" if name in ANGLES else ("exact" if name in FLAGS else "value")
        checks.append({"index": i, "name": name, "expr": f"out.{name}", "kind": kind})
    common = dict(
        title=title,
        version=__version__,
        prefix=options.prefix,
        header_file=h_file,
        c_file=c_file,
        real=real,
        command=command,
        curve=curve is not None,
    )
    example_rows = [[float_literal(float(v)) for v in row] for row in states[:: max(1, len(states) // 6)][:6]]
    family = [p.name for p in derivation.spec.family_params()]
    files = {
        "guidance.py": numpy_source(derivation.program, title=title, flight=flight),
        c_file: c_text,
        h_file: h_text,
        "derivation.md": derivation.markdown(),
        "example_main.c": render("example_main.c.j2", inputs=[s.name for s in flight.inputs], states=example_rows, **common),
        "test_runner.c": render(
            "test_runner.c.j2",
            inputs=[s.name for s in flight.inputs],
            outputs=outputs,
            checks=checks,
            flags_index=outputs.index("flags"),
            tol=float_literal(TOLERANCE[options.precision]),
            **common,
        ),
        "test_vectors.csv": vectors_csv(flight, states.tolist(), options.precision),
        "Makefile": render("Makefile.j2", **common),
        "README.md": render(
            "README.md.j2",
            frame=frame_description(options.frame),
            travel=derivation.spec.describe(),
            inputs=[s.name for s in flight.inputs],
            params=flight.params,
            family=family,
            bank=options.bank_limit_deg is not None,
            status=[(name.upper(), bit, STATUS_TEXT[name]) for name, bit in STATUS_BITS.items()],
            n_vectors=len(states),
            **common,
        ),
    }
    peak, above = _path_turn_rate(derivation, drawn)
    warnings: tuple[str, ...] = ()
    if peak > MAX_TURN_RATE:
        warnings = (
            f"the path demands turn rates up to {peak:.3g} rad/s at the test states (its tangent's rate chi_t_dot, above "
            f"{MAX_TURN_RATE:g} rad/s at {above} of {len(drawn)}; beyond any airframe): the code is checked, but no aircraft can fly this path",
        )
    return GeneratedFolder(files, peak, warnings)
