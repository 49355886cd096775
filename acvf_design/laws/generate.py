"""The files ``acvf derive --out`` writes: generated Python and C, the derivation, and what ships beside the code.

The folder builds on its own: ``guidance.c``/``guidance.h`` (or ``<prefix>_guidance.*``), ``example_main.c``,
``test_runner.c`` with ``test_vectors.csv`` (the flight program at 30 digits), a ``Makefile`` and a
``README.md`` giving the one command that builds and runs both.
"""

from __future__ import annotations

import math

import numpy as np

from acvf_design import symbols as S
from acvf_design.codegen.c99.source import CurveInit, c_sources
from acvf_design.codegen.common import float_literal
from acvf_design.codegen.flight import STATUS_BITS, STATUS_TEXT, FlightOptions, flight_program, frame_description
from acvf_design.codegen.python.module import numpy_source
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
TOLERANCE = {"double": 1e-7, "float": 2e-3}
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


def file_names(options: FlightOptions) -> tuple[str, str]:
    """``(c_file, header_file)``: ``guidance.c``/``.h``, or ``<prefix>_guidance.*`` with a prefix."""
    stem = "guidance" if options.prefix == "acvf" else f"{options.prefix}_guidance"
    return f"{stem}.c", f"{stem}.h"


def generated_files(
    derivation: Derivation, options: FlightOptions | None = None, n_vectors: int = N_VECTORS, states: np.ndarray | None = None
) -> dict[str, str]:
    """``{file name: text}``: the code, the derivation and the folder that builds and checks it.

    The C files carry the ``acvf_terms`` fields of the contract in ``docs/conventions.md`` (toolkit
    frame) and the flight-stack ``<prefix>_command`` in the frame of ``options``; the Python module also
    returns the law's extra terms (``e_dot``, ``omega``, ...) and has ``command``. All text is produced
    before anything is written, and is byte-identical for the same input.

    ``states`` (rows ``x, y, chi, v_g, [w_prev,] v_a, wind_x, wind_y`` in the toolkit frame) replaces the
    ``n_vectors`` states drawn near the path for ``test_vectors.csv`` (e.g. states along a simulated run).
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
    return {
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
        "test_vectors.csv": vectors_csv(flight, states.tolist()),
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
