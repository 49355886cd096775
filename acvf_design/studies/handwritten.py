"""The honest baseline of ``acvf bench``: the Table I closed loop written by hand as the tightest single-core scalar C loop.

The proposed law (13), (16), (19) on the path y = 10 sin(0.05 x) in steady wind, flown with fixed-step
RK4 over (x, y, χ, J = ∫ a_u² dt) and the settling time tracked online, one case after another, compiled
with ``-O3 -march=native`` and nothing generated: every trigonometric value is computed once per
right-hand side and the path's tangent is used through f′ directly (sin(χ − χ_t) = (sin χ − f′ cos χ)/√(1 + f′²),
so χ̃ is wrapped with one ``remainder`` instead of an ``atan2`` of a sine and a cosine). IEEE arithmetic (no
``-ffast-math``): it computes the same closed loop as the generated kernels, to rounding, and
:func:`handwritten_run` returns its efforts and settling times so that ``acvf bench`` can show that it does.
"""

from __future__ import annotations

import ctypes
from typing import Any

import numpy as np

#: Compiler flags of the hand-written loop.
HANDWRITTEN_FLAGS = ("-O3", "-march=native")

#: The loop (C99). ``p``: k, eta, eps, w_x, w_y, v_a (alpha cancels out of the course rate: chi_dot = omega).
HANDWRITTEN_SOURCE = r"""
#include <math.h>

typedef struct { double xd, yd, cd, jd, e; } rates;

static inline rates rhs(double x, double y, double chi, const double *p)
{
    const double k = p[0], eta = p[1], eps = p[2], wx = p[3], wy = p[4], va = p[5];
    const double sc = sin(chi), cc = cos(chi);
    const double sx = sin(0.05 * x), cx = cos(0.05 * x);
    const double cross = wx * sc - wy * cc;
    const double vg = wx * cc + wy * sc + sqrt(va * va - cross * cross);
    const double fp = 0.5 * cx;                      /* f'(x)  */
    const double fpp = -0.025 * sx;                  /* f''(x) */
    const double q = 1.0 + fp * fp;
    const double e = 10.0 * sx - y;
    const double ae = fabs(e);
    const double em1 = expm1(-k * ae);               /* E - 1, E = exp(-k|e|) */
    const double delta = e > 0.0 ? -asin(em1) : (e < 0.0 ? asin(em1) : 0.0);
    const double chi_d = atan(fp) + delta;
    const double edot = -vg * (sc - fp * cc);        /* -|grad| v_g sin(chi - chi_t) */
    const double ddelta = k * sqrt((1.0 + em1) / (1.0 - em1));
    const double chi_d_dot = fpp / q * vg * cc + ddelta * edot;
    const double wrapped = remainder(chi - chi_d, 6.283185307179586);
    double s = wrapped / eps;
    s = s > 1.0 ? 1.0 : (s < -1.0 ? -1.0 : s);
    const double omega = chi_d_dot - eta * s;
    const double a = vg * omega;
    rates r = {vg * cc, vg * sc, omega, a * a, e};
    return r;
}

/* Fly cases lo..hi-1 for n_steps steps of dt; J and the settling time (NAN: never inside the band) per case. */
void acvf_handwritten(long n, const double *x0, const double *y0, const double *c0, long n_steps, double dt,
                      double band, const double *p, double *J_out, double *settle_out)
{
    const double h = 0.5 * dt, w = dt / 6.0;
    for (long j = 0; j < n; ++j) {
        double x = x0[j], y = y0[j], c = c0[j], J = 0.0, settle = NAN, prev = NAN;
        for (long i = 0; i <= n_steps; ++i) {
            const rates k1 = rhs(x, y, c, p);
            const double ae = fabs(k1.e), t = (double)i * dt;
            if (ae > band)
                settle = NAN;
            else if (settle != settle)
                settle = i == 0 ? 0.0 : t - dt + dt * (prev > ae ? (prev - band) / (prev - ae) : 1.0);
            prev = ae;
            if (i == n_steps)
                break;
            const rates k2 = rhs(x + h * k1.xd, y + h * k1.yd, c + h * k1.cd, p);
            const rates k3 = rhs(x + h * k2.xd, y + h * k2.yd, c + h * k2.cd, p);
            const rates k4 = rhs(x + dt * k3.xd, y + dt * k3.yd, c + dt * k3.cd, p);
            x += w * (k1.xd + 2.0 * k2.xd + 2.0 * k3.xd + k4.xd);
            y += w * (k1.yd + 2.0 * k2.yd + 2.0 * k3.yd + k4.yd);
            c += w * (k1.cd + 2.0 * k2.cd + 2.0 * k3.cd + k4.cd);
            J += w * (k1.jd + 2.0 * k2.jd + 2.0 * k3.jd + k4.jd);
        }
        J_out[j] = J;
        settle_out[j] = settle;
    }
}
"""

_LIB: Any = None


def handwritten_library() -> Any:
    """The compiled loop (built once per machine, cached like every kernel).

    Returns
    -------
    ctypes function
        ``acvf_handwritten`` with its argument types set.

    Raises
    ------
    CompilerUnavailable
        Without a C compiler.

    Examples
    --------
    >>> handwritten_library() is handwritten_library()
    True
    """
    global _LIB
    if _LIB is None:
        from acvf_design.codegen.compiler import build_library

        lib = build_library(HANDWRITTEN_SOURCE, HANDWRITTEN_FLAGS, label="handwritten_table1")
        fn = lib.acvf_handwritten
        dp = ctypes.POINTER(ctypes.c_double)
        fn.argtypes = [ctypes.c_long, dp, dp, dp, ctypes.c_long, ctypes.c_double, ctypes.c_double, dp, dp, dp]
        fn.restype = None
        _LIB = fn
    return _LIB


def handwritten_run(
    starts: np.ndarray,
    n_steps: int,
    dt: float = 1e-3,
    k: float = 0.12,
    eta: float = 1.0,
    eps: float = 1.0,
    wind: tuple[float, float] = (4.330127018922194, 2.4999999999999996),
    airspeed: float = 10.0,
    band: float = 0.2,
) -> dict[str, np.ndarray]:
    """Fly ``starts`` on one core with the hand-written loop: the effort and the settling time of each case.

    Parameters
    ----------
    starts
        ``(n, 3)`` array of x (m), y (m), χ (rad).
    n_steps
        RK4 steps of each case.
    dt
        RK4 step (s).
    k, eta, eps
        Gains of the proposed law.
    wind
        Wind components (w_x, w_y) in m/s (default Table I's, 5 m/s toward 30°).
    airspeed
        Airspeed v_a (m/s).
    band
        Settling band on |e| (m).

    Returns
    -------
    dict
        ``J``: effort (m²/s³) and ``settle``: settling time (s, NaN: not settled), one per case.

    Examples
    --------
    >>> out = handwritten_run(np.array([[-100.0, -20.0, 1.5707963267948966]]), 100)
    >>> out["J"].shape
    (1,)
    """
    fn = handwritten_library()
    starts = np.ascontiguousarray(starts, dtype=float)
    x0, y0, c0 = (np.ascontiguousarray(starts[:, i]) for i in range(3))
    n = starts.shape[0]
    params = np.array([k, eta, eps, wind[0], wind[1], airspeed], dtype=float)
    J, settle = np.zeros(n), np.zeros(n)

    def ptr(a: np.ndarray) -> Any:
        return a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))

    fn(n, ptr(x0), ptr(y0), ptr(c0), int(n_steps), float(dt), float(band), ptr(params), ptr(J), ptr(settle))
    return {"J": J, "settle": settle}


__all__ = ["HANDWRITTEN_FLAGS", "HANDWRITTEN_SOURCE", "handwritten_library", "handwritten_run"]
