"""The scrambled Sobol sampler of a box: every sampled check and the Monte Carlo starts draw from here.

Scrambled Sobol draws are sequential, so reading the sequence ``chunk`` points at a time gives the same
points as reading it all at once: memory stays flat in the number of samples and the result does not
depend on the chunk size. Points are placed in the box as ``lo + u (hi - lo)`` with ``u`` in the unit cube.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterator, Sequence

import numpy as np


def sobol_chunks(bounds: Sequence[tuple[float, float]], n: int, chunk: int, seed: int) -> Iterator[np.ndarray]:
    """The first ``n`` points of the scrambled Sobol sequence seeded ``seed`` in the box ``bounds``, ``chunk`` at a time.

    Parameters
    ----------
    bounds
        One ``(lo, hi)`` per dimension (the dimension of the sequence is ``len(bounds)``).
    n
        Number of points in all.
    chunk
        Largest number of points per yielded array (each an ``(m, d)`` array, ``m <= chunk``).
    seed
        Seed of the scrambling.

    Yields
    ------
    numpy.ndarray
        The next ``(m, d)`` points, ``m <= chunk``.

    Examples
    --------
    >>> [c.shape for c in sobol_chunks([(0.0, 1.0)], 5, 2, 0)]
    [(2, 1), (2, 1), (1, 1)]
    """
    from scipy.stats import qmc

    lo = np.array([b[0] for b in bounds], dtype=float)
    hi = np.array([b[1] for b in bounds], dtype=float)
    sampler = qmc.Sobol(d=len(bounds), scramble=True, seed=seed)
    done = 0
    while done < n:
        m = min(chunk, n - done)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # balance is exact only for powers of two; recorded by callers
            unit = sampler.random(m)
        yield lo + unit * (hi - lo)
        done += m


def sobol_box(n: int, bounds: Sequence[tuple[float, float]], seed: int) -> np.ndarray:
    """``n`` scrambled Sobol points in the box ``bounds``: the points :func:`sobol_chunks` yields, at once.

    Parameters
    ----------
    n
        Number of points.
    bounds
        One ``(lo, hi)`` per dimension.
    seed
        Seed of the scrambling.

    Returns
    -------
    numpy.ndarray
        Shape ``(n, d)``.

    Examples
    --------
    >>> sobol_box(4, [(0.0, 1.0), (10.0, 20.0)], 0).shape
    (4, 2)
    """
    points = list(sobol_chunks(bounds, n, max(int(n), 1), seed))
    return points[0] if points else np.empty((0, len(bounds)))


__all__ = ["sobol_box", "sobol_chunks"]
