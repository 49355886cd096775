"""Eq. (6): the rate of the tracking error, e_dot = v_g sin(chi_t - chi) / cos(chi_t).

Re-derived for a generic path y = f(x) from e = f(x) - y (4), chi_t = atan f'(x) (5) and the
kinematics x_dot = v_g cos chi, y_dot = v_g sin chi (2), by the chain rule; then the package's
level-set form |grad phi| v_g sin(chi_t - chi) is checked against it, on the generic f and on the
paper's three paths.

Run ``python derivations/eq06_error_rate.py``.
"""

from __future__ import annotations

import sys

import sympy as sp
from _common import HOLDS, NOTE, PAPER_PATHS, Finding, chi, chi_t, f, is_zero, run, t, v_g, x

from acvf_design.geometry.level_set import Geometry
from acvf_design.paths import explicit_path, parse_path


def chain_rule_error_rate() -> sp.Expr:
    """ė for a generic f by the chain rule along the kinematics (2), in x, chi and v_g."""
    big_x, big_y, big_chi = (sp.Function(name)(t) for name in ("X", "Y", "CHI"))
    error = f(big_x) - big_y
    kinematics = {big_x.diff(t): v_g * sp.cos(big_chi), big_y.diff(t): v_g * sp.sin(big_chi)}
    return error.diff(t).subs(kinematics).subs(big_chi, chi).subs(big_x, x).doit()


def check_chain_rule_gives_eq6() -> Finding:
    """Lines 2-4 of (6): f'(x) v_g cos chi - v_g sin chi = v_g sin(chi_t - chi)/cos chi_t with f' = tan chi_t."""
    e_dot = chain_rule_error_rate()
    slope = f(x).diff(x)
    assert is_zero(e_dot - (slope * v_g * sp.cos(chi) - v_g * sp.sin(chi))), e_dot
    paper = v_g * sp.sin(chi_t - chi) / sp.cos(chi_t)
    assert is_zero(e_dot.subs(slope, sp.tan(chi_t)) - paper)
    return Finding(HOLDS, "the chain rule gives e_dot = f'(x) v_g cos(chi) - v_g sin(chi) = v_g sin(chi_t - chi)/cos(chi_t), as printed")


def check_gradient_norm_is_secant() -> Finding:
    """|grad phi| = sqrt(1 + f'^2) = 1/cos chi_t, because chi_t = atan f' lies in (-pi/2, pi/2)."""
    slope = sp.Symbol("s", real=True)
    assert is_zero(sp.sqrt(1 + slope**2) - 1 / sp.cos(sp.atan(slope)))
    # cos(atan s) = 1/sqrt(1 + s^2) > 0: the division in (6) is never by zero for a finite slope.
    assert sp.cos(sp.atan(slope)).is_positive
    return Finding(
        HOLDS, "|grad phi| = sqrt(1 + f'^2) = 1/cos(chi_t) > 0, so (6) equals the level-set form |grad phi| v_g sin(chi_t - chi)"
    )


def check_package_generic_path() -> Finding:
    """acvf_design's e_dot and chi_t_dot on a generic f equal the chain rule."""
    geom = Geometry(explicit_path(f(x), "f(x)"))
    e_dot = chain_rule_error_rate()
    assert is_zero(geom.e_dot - e_dot), geom.e_dot
    assert is_zero(geom.e_dot_chain - e_dot)
    slope, curvature = f(x).diff(x), f(x).diff(x, 2)
    assert is_zero(geom.chi_t_dot - curvature * v_g * sp.cos(chi) / (1 + slope**2)), geom.chi_t_dot
    return Finding(HOLDS, "acvf_design.geometry.level_set gives the same e_dot, and chi_t_dot = f'' v_g cos(chi)/(1 + f'^2), for a generic f")


def check_package_paper_paths() -> Finding:
    """The same on the paper's three paths, and the closed form equals the chain rule of the error map."""
    for text in PAPER_PATHS:
        spec = parse_path(text)
        geom = Geometry(spec)
        slope = spec.expr.diff(x)
        expected = slope * v_g * sp.cos(chi) - v_g * sp.sin(chi)
        assert is_zero(geom.e_dot - expected), text
        assert is_zero(geom.chi_t_dot - geom.chi_t_dot_chain), text
    return Finding(HOLDS, "on " + ", ".join(PAPER_PATHS) + " the package's e_dot and chi_t_dot equal the chain rule")


def check_error_is_vertical() -> Finding:
    """e of (4) is the vertical offset; the distance to the path is |e| cos chi_t to first order."""
    e_small = sp.Symbol("e", positive=True)
    slope = sp.Symbol("s", real=True)
    # Distance from (0, -e) to the tangent line y = s x: |s*0 - (-e)| / sqrt(1 + s^2) = e cos(atan s).
    distance = e_small / sp.sqrt(1 + slope**2)
    assert is_zero(distance - e_small * sp.cos(sp.atan(slope)))
    return Finding(
        NOTE,
        "e = f(x) - y is the vertical offset, not the distance: the distance is e cos(chi_t) to first order, "
        "so the 0.2 m settling band is tighter in distance where the path is steep",
    )


CHECKS = (
    check_chain_rule_gives_eq6,
    check_gradient_norm_is_secant,
    check_package_generic_path,
    check_package_paper_paths,
    check_error_is_vertical,
)


def main() -> int:
    """Print the findings on eq. (6); non-zero if any check fails."""
    return run("Eq. (6): tracking-error rate", CHECKS)


if __name__ == "__main__":
    sys.exit(main())
