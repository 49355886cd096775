"""The C project a flight stack drops in: the ``.c``/``.h`` pair and what builds and checks it on its own.

:func:`c_project` gives ``guidance.c``/``guidance.h`` (or ``<prefix>_guidance.*``), ``example_main.c``,
``test_runner.c`` with ``test_vectors.csv`` (the flight program at 30 digits), a ``Makefile`` and a
``README.md`` giving the one command that builds and runs both.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from acvf_design.codegen.c99.source import CurveInit, c_sources
from acvf_design.codegen.flight import STATUS_BITS, STATUS_TEXT, FlightOptions, frame_description
from acvf_design.codegen.straight_line import float_literal
from acvf_design.codegen.templating import render
from acvf_design.codegen.vectors import vectors_csv
from acvf_design.frames import ned_angle, xy_to_ne
from acvf_design.program import Program
from acvf_design.version import __version__

#: Tolerance of the test runner, relative to 1 + |value|: double agrees with the 30-digit reference to a few
#: rounding steps; float to what float rounding of the inputs and of every step allows (docs/codegen.md).
#: A value whose rounding bound is larger (its ``tol_NAME`` column, :func:`~acvf_design.codegen.vectors.vectors_csv`)
#: is checked to that bound instead.
TOLERANCE = {"double": 1e-7, "float": 2e-3}
CFLAGS = "-std=c99 -O2 -Wall -Wextra -Werror -pedantic -Wconversion -Wshadow -Wdouble-promotion"
#: Outputs the test runner compares as angles (modulo 2 pi) and as exact flags.
ANGLES = ("chi_t", "chi_d", "chi_c", "chi_tilde")
FLAGS = ("bank_limited", "guard", "evolute", "reseeded", "jump")


def file_names(options: FlightOptions) -> tuple[str, str]:
    """The C source and header names: ``guidance.c``/``.h``, or ``<prefix>_guidance.*`` with a prefix.

    Parameters
    ----------
    options
        The generation options; only :attr:`~acvf_design.codegen.flight.FlightOptions.prefix` matters.

    Returns
    -------
    tuple of str
        ``(c_file, header_file)``.

    Examples
    --------
    >>> file_names(FlightOptions())
    ('guidance.c', 'guidance.h')
    >>> file_names(FlightOptions(prefix="para"))
    ('para_guidance.c', 'para_guidance.h')
    """
    stem = "guidance" if options.prefix is None else f"{options.prefix}_guidance"
    return f"{stem}.c", f"{stem}.h"


def states_in_frame(states: np.ndarray, frame: str, curve: bool) -> np.ndarray:
    """Toolkit-frame states (rows ``x, y, chi, v_g, [w_prev,] v_a, wind_x, wind_y``) in the flight program's frame.

    Parameters
    ----------
    states
        One state per row, in the toolkit frame.
    frame
        ``"xy"`` (returned as given) or ``"ned"`` (rows ``north, east, course, v_g, [w_prev,] v_a, wind_n, wind_e``,
        the course wrapped to (-pi, pi]).
    curve
        Whether the rows carry a curve's ``w_prev`` column.

    Returns
    -------
    numpy.ndarray
        The states in ``frame``.

    Examples
    --------
    >>> states_in_frame(np.array([[1.0, 2.0, 0.0, 15.0, 15.0, 3.0, 4.0]]), "ned", curve=False).round(4).tolist()
    [[2.0, 1.0, 1.5708, 15.0, 15.0, 4.0, 3.0]]
    """
    if frame == "xy":
        return states
    out = states.copy()
    out[:, 0], out[:, 1] = xy_to_ne(states[:, 0], states[:, 1])
    out[:, 2] = np.arctan2(np.sin(ned_angle(states[:, 2])), np.cos(ned_angle(states[:, 2])))
    k = 5 if curve else 4
    out[:, k + 1], out[:, k + 2] = xy_to_ne(states[:, k + 1], states[:, k + 2])
    return out


def c_project(
    c_program: Program,
    flight: Program,
    options: FlightOptions,
    states: np.ndarray,
    *,
    title: str,
    travel: str,
    family: Sequence[str] = (),
    curve: CurveInit | None = None,
) -> dict[str, str]:
    """``{file name: text}`` of the C project: the source pair, an example, the test runner and vectors, a Makefile, a README.

    Parameters
    ----------
    c_program
        The toolkit-frame guidance program (the fields of ``<prefix>_terms``).
    flight
        Its flight-stack program in the frame of ``options`` (:func:`~acvf_design.codegen.flight.flight_program`).
    options
        Frame, precision, prefix and bank limit.
    states
        The test states, rows ``x, y, chi, v_g, [w_prev,] v_a, wind_x, wind_y`` in the toolkit frame.
    title
        First line of every file's comment.
    travel
        One line on the path and its direction of travel, for the README.
    family
        Names of the path-family parameters (run-time parameters of the code).
    curve
        A parametric curve's ``<prefix>_init_w`` data.

    Returns
    -------
    dict of str to str
        In the order ``c_file, header_file, example_main.c, test_runner.c, test_vectors.csv, Makefile, README.md``.

    Examples
    --------
    >>> from acvf_design.codegen.flight import flight_program
    >>> from acvf_design.laws.derive import derive
    >>> derivation = derive("0.008*x**2")
    >>> options = FlightOptions(frame="ned")
    >>> flight = flight_program(derivation.program, options)
    >>> states = np.array([[0.0, -20.0, 0.5, 15.0, 15.0, 1.0, 2.0]])
    >>> files = c_project(derivation.program, flight, options, states, title="demo", travel="y = 0.008 x^2")
    >>> list(files)
    ['guidance.c', 'guidance.h', 'example_main.c', 'test_runner.c', 'test_vectors.csv', 'Makefile', 'README.md']
    """
    c_file, h_file = file_names(options)
    c_text, h_text = c_sources(c_program, header_file=h_file, title=title, flight=flight, options=options, curve=curve)
    states = states_in_frame(states, options.frame, curve is not None)
    command = f"cc {CFLAGS} -o example example_main.c {c_file} -lm && ./example && cc {CFLAGS} -o test_runner test_runner.c {c_file} -lm && ./test_runner test_vectors.csv"
    real = "float" if options.precision == "float" else "double"
    outputs = list(flight.outputs)
    checks = []
    for i, name in enumerate(outputs):
        if name == "flags":
            continue
        kind = "angle" if name in ANGLES else ("exact" if name in FLAGS else "value")
        checks.append({"index": i, "name": name, "expr": f"out.{name}", "kind": kind})
    common = dict(
        title=title,
        version=__version__,
        prefix=options.symbol_prefix,
        header_file=h_file,
        c_file=c_file,
        real=real,
        command=command,
        curve=curve is not None,
    )
    example_rows = [[float_literal(float(v)) for v in row] for row in states[:: max(1, len(states) // 6)][:6]]
    inputs = [s.name for s in flight.inputs]
    return {
        c_file: c_text,
        h_file: h_text,
        "example_main.c": render("example_main.c.j2", inputs=inputs, states=example_rows, **common),
        "test_runner.c": render(
            "test_runner.c.j2",
            inputs=inputs,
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
            travel=travel,
            inputs=inputs,
            params=flight.params,
            family=list(family),
            bank=options.bank_limit_deg is not None,
            status=[(name.upper(), bit, STATUS_TEXT[name]) for name, bit in STATUS_BITS.items()],
            n_vectors=len(states),
            **common,
        ),
    }


__all__ = ["CFLAGS", "TOLERANCE", "c_project", "file_names", "states_in_frame"]
