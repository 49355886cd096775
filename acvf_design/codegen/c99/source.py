"""The C99 backend: a ``.c``/``.h`` pair with no allocation and no mutable globals.

The pair holds the toolkit-frame guidance function (``<prefix>_guidance``, the contract of
``docs/conventions.md``) and, given a flight program (:func:`acvf_design.codegen.flight.flight_program`),
the flight-stack entry point ``<prefix>_command`` that returns a status word, with every symbol and the
include guard prefixed so that several paths link into one binary.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from acvf_design.codegen.c99.printer import C99Printer, c_literal
from acvf_design.codegen.flight import STATUS_BITS, STATUS_TEXT, FlightOptions
from acvf_design.codegen.straight_line import straight_line
from acvf_design.codegen.templating import render
from acvf_design.program import Program
from acvf_design.version import __version__


@dataclass(frozen=True)
class CurveInit:
    """What ``<prefix>_init_w`` needs: the curve ``X(t), Y(t)`` and its first derivatives, the domain, closed or not.

    ``<prefix>_init_w`` gives a parametric curve's caller-owned state its first value: the parameter of
    the closest of evenly spaced samples of the curve.

    Attributes
    ----------
    X, Y
        The coordinates (m), SymPy expressions in ``variable``.
    dX, dY
        Their first derivatives.
    d2X, d2Y
        Their second derivatives.
    domain
        ``(A, B)``, the range of the parameter.
    closed
        Whether the curve ends where it starts (the parameter then wraps).
    variable
        The curve parameter's symbol (:data:`acvf_design.symbols.t`).

    Examples
    --------
    >>> import math
    >>> import sympy as sp
    >>> from acvf_design import symbols as sym
    >>> from acvf_design.paths.tracing import parametric_derivatives
    >>> from acvf_design.program import Program
    >>> d = parametric_derivatives(50 * sp.cos(sym.t), 50 * sp.sin(sym.t))
    >>> curve = CurveInit(**d, domain=(0.0, 2 * math.pi), closed=True, variable=sym.t)
    >>> e = sp.Symbol("e", real=True)
    >>> c, h = c_sources(Program("acvf_guidance", (sym.x, sym.y), (), ((e, sym.x),), ("e",)), curve=curve)
    >>> "acvf_init_w(" in c and "acvf_init_w(" in h
    True
    """

    X: sp.Expr
    Y: sp.Expr
    dX: sp.Expr
    dY: sp.Expr
    d2X: sp.Expr
    d2Y: sp.Expr
    domain: tuple[float, float]
    closed: bool
    variable: sp.Symbol


def _body(program: Program, printer: C99Printer) -> tuple[list[dict[str, str]], set[str]]:
    lines = straight_line(program)
    code = [{"name": line.name, "code": printer.doprint(line.expr)} for line in lines]
    used = set().union(*(line.expr.free_symbols for line in lines)) if lines else set()
    return code, {s.name for s in used}


def c_sources(
    program: Program,
    header_file: str = "guidance.h",
    title: str | None = None,
    *,
    flight: Program | None = None,
    options: FlightOptions | None = None,
    curve: CurveInit | None = None,
) -> tuple[str, str]:
    """The ``(c_source, header_source)`` of the program (and of the flight program, when given).

    The guidance function is ``void <name>(real <inputs>..., const <prefix>_params *p, <prefix>_terms *out)``
    with ``prefix`` the program name less ``_guidance`` (``acvf`` for ``acvf_guidance``) unless ``options``
    names one; ``real`` is ``double`` or, with ``options.precision == "float"``, ``float``.

    Parameters
    ----------
    program
        The toolkit-frame guidance program (its outputs are the fields of ``<prefix>_terms``).
    header_file
        Name of the header the source includes.
    title
        First line of both files' comment (default: from the program name).
    flight
        The flight-stack program (:func:`~acvf_design.codegen.flight.flight_program`), for ``<prefix>_command``.
    options
        Precision, frame and prefix (default :class:`~acvf_design.codegen.flight.FlightOptions`).
    curve
        A parametric curve's ``<prefix>_init_w`` data.

    Returns
    -------
    tuple of str
        ``(c_source, header_source)``.

    Examples
    --------
    >>> import sympy as sp
    >>> from acvf_design.program import Program
    >>> x = sp.Symbol("x", real=True)
    >>> e = sp.Symbol("e", real=True)
    >>> c, h = c_sources(Program("acvf_guidance", (x,), (), ((e, 2 * x),), ("e",)))
    >>> "void acvf_guidance(" in c and "GUIDANCE_H_INCLUDED" in h
    True
    """
    options = options or FlightOptions()
    printer = C99Printer(precision=options.precision)
    code, used_names = _body(program, printer)
    default_prefix = program.name.removesuffix("_guidance") if program.name.endswith("_guidance") else program.name
    prefix = default_prefix if options.prefix is None else options.prefix
    function = program.name if options.prefix is None else f"{prefix}_guidance"
    params = flight.params if flight is not None else program.params
    if options.prefix is None and header_file == "guidance.h":
        guard = "GUIDANCE_H_INCLUDED"
    else:
        guard = prefix.upper() + "_H"
    context = dict(
        title=title or f"{program.name}: generated guidance terms",
        version=__version__,
        header=(flight.header if flight is not None else program.header),
        params=params,
        param_names=[p.name for p in params],
        defaults=[c_literal(p.default, options.precision) for p in params],
        used_params=[p.name for p in params if p.name in used_names],
        inputs=[s.name for s in program.inputs],
        unused_inputs=[s.name for s in program.inputs if s.name not in used_names],
        outputs=program.outputs,
        function=function,
        prefix=prefix,
        lines=code,
        header_file=header_file,
        guard=guard,
        real=options.precision,
        suffix="f" if options.precision == "float" else "",
        zero=c_literal(0.0, options.precision),
        flight=None,
        curve=None,
        status=[(name.upper(), bit, STATUS_TEXT[name]) for name, bit in STATUS_BITS.items()],
    )
    if flight is not None:
        f_code, f_used = _body(flight, printer)
        context["flight"] = dict(
            inputs=[s.name for s in flight.inputs],
            unused_inputs=[s.name for s in flight.inputs if s.name not in f_used],
            used_params=[p.name for p in flight.params if p.name in f_used],
            outputs=[name for name in flight.outputs if name != "flags"],
            commands=[name for name in ("omega", "a_u", "phi_c") if name in flight.outputs],
            course=flight.inputs[2].name,
            lines=f_code,
        )
    if curve is not None:
        lo, hi = curve.domain
        sub = {curve.variable: sp.Symbol("w", real=True)}
        exprs = {key: getattr(curve, key).xreplace(sub) for key in ("X", "Y", "dX", "dY", "d2X", "d2Y")}
        lines = straight_line(Program("curve", (sp.Symbol("w", real=True),), (), tuple((sp.Symbol(f"c_{k}", real=True), v) for k, v in exprs.items()), tuple(f"c_{k}" for k in exprs)))
        context["curve"] = dict(
            lines=[{"name": line.name, "code": printer.doprint(line.expr)} for line in lines],
            lo=c_literal(lo, options.precision),
            hi=c_literal(hi, options.precision),
            span=c_literal(hi - lo, options.precision),
            closed=curve.closed,
            samples=2048,
            pos=flight.inputs[:2] if flight is not None else program.inputs[:2],
            ned=options.frame == "ned",
        )
        context["curve"]["pos"] = [s.name for s in context["curve"]["pos"]]
    return render("guidance.c.j2", **context), render("guidance.h.j2", **context)


__all__ = ["CurveInit", "c_sources"]
