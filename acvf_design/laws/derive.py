"""Symbolic derivation of a guidance law on a path: every term, the generated program, the Lyapunov terms.

``derive(parse_path("0.008*x**2"))`` gives a :class:`Derivation` with the paper's terms e (4),
ė (6), χ_t (5), χ̇_t, χ_d (7), dχ_d/de, χ̇_d (13), χ_c with sign (16) and sat (19), V̇₁ on the
manifold (10) and the composite V̇ of (21)/(23), plus the :class:`~acvf_design.program.Program`
every backend is generated from.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property

import sympy as sp

from acvf_design import symbols as sym
from acvf_design.errors import ParameterError
from acvf_design.geometry import CHI_T, E_DOT, GRAD, PATH_ERROR, Geometry, geometry
from acvf_design.laws import Law, SlidingModeLaw, get_law
from acvf_design.laws.base import CHI_C, CHI_D, CHI_D_DOT, CHI_TILDE, DELTA, DELTA_DE, OMEGA
from acvf_design.laws.program_cache import cached_program, program_key, spec_fingerprint
from acvf_design.paths import PathSpec, parse_path
from acvf_design.program import Param, Program
from acvf_design.version import __version__

MU = Param("mu", 1.0, "weight μ of the course error in the composite Lyapunov function (21)", "paper eq. (21)")

V1DOT_MANIFOLD = sym.real("v1dot_manifold")
V2DOT = sym.real("v2dot")
VDOT = sym.real("vdot")
CHI_TILDE_DOT = sym.real("chi_tilde_dot")
E_DOT_ON_S = sym.real("e_dot_manifold")
E2DOT_ON_S = sym.real("e2dot_manifold")


def lyapunov_v1(geom: Geometry) -> tuple[str, sp.Expr]:
    """Proposition 1's V1 on ``geom`` and its name: ``phi^2/2`` for an implicit curve with the normalised error, else ``e^2/2``.

    Each geometry says which (:meth:`~acvf_design.geometry.level_set.Geometry.lyapunov_v1`).

    Parameters
    ----------
    geom
        The path's error map (:func:`acvf_design.geometry.geometry`).

    Returns
    -------
    tuple of (str, sympy.Expr)
        The name (``"e^2/2"`` or ``"phi^2/2"``) and V1 in the program's symbols (``e`` is the path-error
        symbol; ``phi`` is written out in ``x`` and ``y``).

    Examples
    --------
    >>> from acvf_design.geometry import geometry
    >>> from acvf_design.paths import parse_path
    >>> lyapunov_v1(geometry(parse_path("0.008*x**2")))
    ('e^2/2', e**2/2)
    >>> lyapunov_v1(geometry(parse_path("implicit: x**2 + y**2 - 100")))
    ('phi^2/2', (x**2 + y**2 - 100)**2/2)
    """
    return geom.lyapunov_v1()


def lyapunov_v1_rate(geom: Geometry, chi: sp.Expr, e_dot: sp.Expr) -> sp.Expr:
    """dV1/dt flying course ``chi`` at ground speed ``v_g`` (program symbols), with ``e_dot`` the error rate there.

    ``phi^2/2``: ``phi phi_dot`` with ``phi_dot = grad phi · v = v_g (phi_x cos chi + phi_y sin chi)`` (chain
    rule, written from phi itself, not from chi_t); ``e^2/2``: ``e e_dot``. On the manifold
    (``chi = chi_d``) the first is ``-|phi| |grad phi| v_g (1 - exp(-k|e|))`` (Proposition 1, generalised).

    Parameters
    ----------
    geom
        The path's error map (:func:`acvf_design.geometry.geometry`).
    chi
        The course flown (rad): the course symbol, or a law's desired course to evaluate on the manifold.
    e_dot
        The path error's rate along that course (used for ``e^2/2`` only).

    Returns
    -------
    sympy.Expr
        dV1/dt in the program's symbols.

    Examples
    --------
    >>> from acvf_design import symbols as sym
    >>> from acvf_design.geometry import E_DOT, geometry
    >>> from acvf_design.paths import parse_path
    >>> lyapunov_v1_rate(geometry(parse_path("0.008*x**2")), sym.chi, E_DOT)
    e*e_dot
    >>> lyapunov_v1_rate(geometry(parse_path("implicit: x**2 + y**2 - 100")), sym.chi, E_DOT)
    v_g*(2*x*cos(chi) + 2*y*sin(chi))*(x**2 + y**2 - 100)
    """
    name, _ = lyapunov_v1(geom)
    if name == "phi^2/2":
        return geom.phi * sym.v_g * (geom.phi_x * sp.cos(chi) + geom.phi_y * sp.sin(chi))
    return PATH_ERROR * e_dot


@dataclass(frozen=True)
class Term:
    """One derived term: a label, its equation number, and its expression in the program's symbols.

    Attributes
    ----------
    key
        Its name in :meth:`Derivation.term` and ``--json`` (``"e"``, ``"chi_d"``, ...).
    label
        What it is, in words.
    latex_name
        Its symbol in LaTeX.
    equation
        The paper's equation number, or ``""``.
    expr
        The expression, in the program's symbols (intermediates not substituted: :meth:`Derivation.expanded`).

    Examples
    --------
    >>> derive("0.008*x**2").term("e")
    Term(key='e', label='tracking error e', latex_name='e', equation='4', expr=0.008*x**2 - y)
    """

    key: str
    label: str
    latex_name: str
    equation: str
    expr: sp.Expr


@dataclass(frozen=True)
class Derivation:
    """All derived terms of ``law`` on ``spec``, the guidance program and the analysis program.

    Made by :func:`derive`.

    Attributes
    ----------
    spec
        The path.
    law
        The law, with its default parameters.
    geometry
        The error map of the path (e, chi_t and their derivatives).
    program
        The guidance program every backend is generated from (inputs ``x, y, chi, v_g``, and ``w_prev`` on a
        parametric curve).
    terms
        The derived terms (:class:`Term`), in the order they are printed.

    Examples
    --------
    >>> d = derive("0.008*x**2")
    >>> [t.key for t in d.terms][:5]
    ['e', 'e_dot', 'grad_norm', 'chi_t', 'chi_t_dot']
    >>> [s.name for s in d.program.inputs], d.lyapunov_function
    (['x', 'y', 'chi', 'v_g'], 'e^2/2')
    """

    spec: PathSpec
    law: Law
    geometry: Geometry
    program: Program
    terms: tuple[Term, ...] = field(default=())

    @cached_property
    def analysis(self) -> Program:
        """Program with the Lyapunov terms (sliding-mode laws only): V̇₁ on S, V̇₂ and the composite V̇.

        Inputs are the guidance inputs; ``v_g`` is the ground speed along ``chi``. For
        ``v1dot_manifold`` the state is taken on the manifold (χ = χ_d) with the same ``v_g``,
        so callers evaluate it with the ground speed along χ_d.
        """
        if not isinstance(self.law, SlidingModeLaw):
            raise TypeError(f"law {self.law.name!r} has no sliding-manifold analysis")
        e_dot_on_s = self.geometry.e_dot_closed(CHI_T, GRAD).subs(sym.chi, CHI_D)
        curve = self.spec.is_curve
        v1_name, _ = lyapunov_v1(self.geometry)
        if v1_name == "phi^2/2":
            v1dot_manifold = lyapunov_v1_rate(self.geometry, CHI_D, E_DOT_ON_S)
            v1dot = lyapunov_v1_rate(self.geometry, sym.chi, E_DOT)
        else:
            v1dot_manifold = self.lyapunov_e_factor() * E_DOT_ON_S
            v1dot = PATH_ERROR * E_DOT
        steps = list(self.program.steps) + [
            (CHI_TILDE_DOT, self.law.param_symbol("alpha") * (CHI_C - sym.chi) - CHI_D_DOT),
            (E_DOT_ON_S, e_dot_on_s),
            (V1DOT_MANIFOLD, v1dot_manifold),
            (V2DOT, CHI_TILDE * CHI_TILDE_DOT),
            (VDOT, v1dot + MU.symbol * V2DOT),
        ]
        outputs = ("e", "chi_tilde", "e_dot", "chi_tilde_dot", "e_dot_manifold", "v1dot_manifold", "v2dot", "vdot")
        if curve:
            # e e_dot on the manifold beside V1's rate (the two differ for phi^2/2), and the curve's flags
            steps.append((E2DOT_ON_S, PATH_ERROR * E_DOT_ON_S))
            outputs += ("e2dot_manifold",) + self.geometry.extra_outputs()
        return Program(
            name="acvf_analysis",
            inputs=self.program.inputs,
            params=self.program.params + (MU,),
            steps=tuple(steps),
            outputs=outputs,
            header=self.program.header,
        )

    def lyapunov_e_factor(self) -> sp.Expr:
        """∂V₁/∂e written as the factor multiplying ė: e for V₁ = e²/2.

        For an implicit curve with the normalised error V₁ is φ²/2 (:func:`lyapunov_v1`), whose rate
        φ·∇φ·v is not a multiple of ė; :meth:`analysis` then uses :func:`lyapunov_v1_rate` instead.
        """
        return PATH_ERROR

    @property
    def lyapunov_function(self) -> str:
        """The name of Proposition 1's V₁ here: ``"phi^2/2"`` or ``"e^2/2"``."""
        return lyapunov_v1(self.geometry)[0]

    def term(self, key: str) -> Term:
        """The term called ``key``.

        Parameters
        ----------
        key
            One of the keys of :attr:`terms` (``"e"``, ``"chi_d"``, ``"vdot"``, ...).

        Returns
        -------
        Term
            The term.
        """
        return next(t for t in self.terms if t.key == key)

    def expanded(self, key: str) -> sp.Expr:
        """Term ``key`` with every intermediate substituted: an expression in x, y, chi, v_g and gains.

        Parameters
        ----------
        key
            One of the keys of :attr:`terms`.

        Returns
        -------
        sympy.Expr
            The expression.

        Examples
        --------
        >>> derive("0.008*x**2").expanded("chi_t")
        atan(0.016*x)
        """
        env = {symbol: expr for symbol, expr in self.program.steps}
        expr = self.term(key).expr
        for _ in range(len(env) + 1):
            new = expr.xreplace(env)
            if new == expr:
                break
            expr = new
        return expr

    def markdown(self) -> str:
        """``derivation.md``: every term in LaTeX, with its equation number and the program steps.

        Returns
        -------
        str
            The Markdown text.
        """
        lines = [
            f"# Derivation: `{self.law.name}` on `{self.spec.text}`",
            "",
            f"Generated by acvf_design {__version__} -- do not edit.",
            "",
            f"- Path: {self.spec.describe()}.",
            f"- Law: {self.law.title}. {self.law.citation}.",
        ]
        if self.law.reconstruction:
            lines.append("- **Reconstruction:** the published formula of this law is not available; this is our reconstruction.")
        lines.append("- Parameters: " + ", ".join(f"{p.name} = {p.default:g} ({p.description}; {p.source})" for p in self.law.params))
        lines += ["", "## Terms", ""]
        for term in self.terms:
            eq = f" — eq. ({term.equation})" if term.equation else ""
            lines += [f"**{term.label}**{eq}", "", "$$", f"{term.latex_name} = {sp.latex(term.expr)}", "$$", ""]
        lines += ["## Program (evaluation order of the generated code)", ""]
        for symbol, expr in self.program.steps:
            lines += ["$$", f"{sp.latex(symbol)} = {sp.latex(expr)}", "$$", ""]
        return "\n".join(lines)

    def as_text(self) -> dict[str, str]:
        """Every term as plain text (for printing and ``--json``).

        Returns
        -------
        dict of str to str
            ``{key: expression}``.
        """
        return {t.key: str(t.expr) for t in self.terms}


def _terms_for(law: Law, geom: Geometry, program: Program) -> tuple[Term, ...]:
    chi_t_dot = geom.chi_t_dot
    terms = [
        Term("e", "tracking error e", "e", "4", geom.e),
        Term("e_dot", "error rate ė", r"\dot e", "6", geom.e_dot_closed(CHI_T, GRAD)),
        Term("grad_norm", "|∇φ| (= 1/cos χ_t for y = f(x))", r"\lVert\nabla\phi\rVert", "", geom.grad_norm),
        Term("chi_t", "path course χ_t", r"\chi_t", "5", geom.chi_t),
        Term("chi_t_dot", "path course rate χ̇_t", r"\dot\chi_t", "", chi_t_dot),
    ]
    steps = dict(program.steps)
    if isinstance(law, SlidingModeLaw):
        terms += [
            Term("delta", "offset of the desired course from the tangent", r"\delta(e)", "7", steps[DELTA]),
            Term("chi_d", "desired course χ_d", r"\chi_d", "7", steps[CHI_D]),
            Term("ddelta_de", "dχ_d/de (stable form)", r"\frac{\partial \chi_d}{\partial e}", "13", steps[DELTA_DE]),
            Term("chi_d_dot", "desired course rate χ̇_d", r"\dot\chi_d", "13", steps[CHI_D_DOT]),
            Term("chi_tilde", "course error χ̃ (wrapped)", r"\tilde\chi", "12", steps[CHI_TILDE]),
        ]
        chi_c = steps[CHI_C].xreplace({OMEGA: steps[OMEGA]})  # the command with omega written out
        if law.switching == "sat":
            eps = law.param_symbol("eps")
            sat_cmd = chi_c
            sign_cmd = sat_cmd.xreplace({sp.Min(1, sp.Max(-1, CHI_TILDE / eps)): sp.sign(CHI_TILDE)})
            terms += [
                Term("chi_c_sign", "commanded course with sign", r"\chi_c^{\mathrm{sign}}", "16", sign_cmd),
                Term("chi_c", "commanded course with sat", r"\chi_c", "19", sat_cmd),
            ]
        else:
            terms.append(Term("chi_c", "commanded course with sign", r"\chi_c", "16", chi_c))
        e_dot_on_s = geom.e_dot_closed(CHI_T, GRAD).subs(sym.chi, CHI_D)
        v1_name, _ = lyapunov_v1(geom)
        rate = "φ φ̇ (V₁ = φ²/2)" if v1_name == "phi^2/2" else "e ė"
        terms += [
            Term(
                "v1dot_manifold",
                f"V̇₁ = {rate} on the manifold χ = χ_d",
                r"\dot V_1\big|_{\mathcal S}",
                "10",
                lyapunov_v1_rate(geom, CHI_D, e_dot_on_s),
            ),
            Term(
                "vdot",
                f"composite V̇ = {rate} + μ χ̃ dχ̃/dt under the law",
                r"\dot V",
                "23",
                lyapunov_v1_rate(geom, sym.chi, E_DOT) + MU.symbol * CHI_TILDE * (law.param_symbol("alpha") * (chi_c - sym.chi) - CHI_D_DOT),
            ),
        ]
    else:
        terms += [
            Term("chi_d", "desired course χ_d", r"\chi_d", "", steps[CHI_D]),
            Term("chi_tilde", "course error χ̃", r"\tilde\chi", "", steps[CHI_TILDE]),
            Term("chi_c", "commanded course χ_c", r"\chi_c", "", steps[CHI_C]),
        ]
    return tuple(terms)


def derive(path: PathSpec | str, law: Law | str = "proposed", path_params: Mapping[str, float] | None = None) -> Derivation:
    """Derive ``law`` on ``path``: every term of the paper (e, ė, χ_t, χ_d, χ_c, V̇, ...) and the program.

    A registered law's derivation is kept in this process by path text and by the path's content
    (:func:`~acvf_design.laws.program_cache.spec_fingerprint`), and its program on disk
    (:mod:`~acvf_design.laws.program_cache`): deriving it again, from text or from an equal spec parsed
    elsewhere, does no symbolic work. A spec equal in content to one derived before gets a
    :class:`Derivation` of its own (``derivation.spec is spec``) sharing the program and the terms.

    Parameters
    ----------
    path
        A :class:`~acvf_design.paths.specs.PathSpec` or path text (parsed with :func:`parse_path`).
    law
        A :class:`~acvf_design.laws.Law` or its registered name.
    path_params
        With path text: the path-family parameters ``{name: default}`` (see :func:`parse_path`); they
        become parameters of the program, after the law's.

    Returns
    -------
    Derivation
        The terms, the guidance program and (for sliding-mode laws) the Lyapunov analysis program.

    Raises
    ------
    ParameterError
        For a path parameter named like a parameter of the law or a step of its program.

    Examples
    --------
    >>> d = derive("10*sin(0.05*x)", "proposed")
    >>> d.law.name, d.term("chi_t").expr
    ('proposed', atan(0.5*cos(0.05*x)))
    >>> derive("A*sin(0.05*x)", "nelson", path_params={"A": 10}).program.param_names[-1]
    'A'
    """
    if path_params and not isinstance(path, str):
        raise ParameterError("path_params go with path text; a parsed spec already has its parameters")
    memo = (
        (path, law, type(get_law(law)), tuple(sorted((str(k), repr(v)) for k, v in (path_params or {}).items())))
        if isinstance(path, str) and isinstance(law, str)
        else None
    )
    if memo is not None and memo in _DERIVED:
        return _DERIVED[memo]
    derivation = _derive(path, law, path_params)
    if memo is not None:
        _remember(memo, derivation)
    return derivation


#: Derivations of registered laws in this process (a :class:`Derivation` is immutable), by path text and
#: law name (``(text, law, law class, path parameters)``) and by content (``("program", program key)``).
_DERIVED: dict[tuple[object, ...], Derivation] = {}
#: Entries of :data:`_DERIVED` kept (the oldest is dropped first).
_DERIVED_SIZE = 256


def _remember(key: tuple[object, ...], derivation: Derivation) -> None:
    if len(_DERIVED) >= _DERIVED_SIZE:
        _DERIVED.pop(next(iter(_DERIVED)))  # the oldest
    _DERIVED[key] = derivation


def _registered(law: Law) -> bool:
    """Whether ``law`` is a registered law of this package (its program is then fixed by its name and parameters)."""
    if not type(law).__module__.startswith("acvf_design.laws."):
        return False
    try:
        return type(get_law(law.name)) is type(law)
    except ParameterError:
        return False


def _derive(path: PathSpec | str, law: Law | str, path_params: Mapping[str, float] | None) -> Derivation:
    spec = parse_path(path, path_params=path_params) if isinstance(path, str) else path
    law_obj = get_law(law) if isinstance(law, str) else law
    family = {p.name for p in spec.family_params()}
    clash = family & {p.name for p in law_obj.params}
    if clash:
        raise ParameterError(f"path parameter(s) {', '.join(sorted(clash))} are named like parameters of law {law_obj.name!r}; rename them")
    fingerprint = spec_fingerprint(spec) if _registered(law_obj) else None
    key = program_key(fingerprint, law_obj.name, law_obj.params) if fingerprint is not None else None
    if key is not None and ("program", key) in _DERIVED:
        known = _DERIVED[("program", key)]
        if known.spec is spec:
            return known if known.law is law_obj else Derivation(spec, law_obj, known.geometry, known.program, known.terms)
        return Derivation(spec, law_obj, geometry(spec), known.program, known.terms)
    geom = geometry(spec)
    # a registered law on a path known by content: the key covers everything the program depends on
    program = cached_program(key, lambda: law_obj.program(geom)) if key is not None else law_obj.program(geom)
    clash = family & ({s.name for s, _ in program.steps} | {s.name for s in program.inputs})
    if clash:
        raise ParameterError(f"path parameter(s) {', '.join(sorted(clash))} are named like a term of the program; rename them")
    derivation = Derivation(spec, law_obj, geom, program, _terms_for(law_obj, geom, program))
    if key is not None:
        _remember(("program", key), derivation)
    return derivation


__all__ = ["MU", "Derivation", "Term", "derive", "lyapunov_v1", "lyapunov_v1_rate"]
