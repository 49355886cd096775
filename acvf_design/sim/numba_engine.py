"""The batched RK4 kernel as numba code emitted by the Python backend: the alternative to the C kernel.

Kept so that ``acvf bench`` can measure both on the same closed-loop program (the C kernel won: see
:mod:`acvf_design.studies.benchmark`). The source is printed by :mod:`acvf_design.codegen.numba_kernel`; numba's own compilation is cached next to
the generated module (in ``cache_dir()/kernels/__pycache__``, a folder :func:`~acvf_design.fileio.cache_dir`
checks is private to this user, since numba's index and code files there are unpickled when loaded).
The module itself is run from its source text, never imported from the cache (no ``.pyc`` is read or written).
"""

from __future__ import annotations

import hashlib
import math
import sys
from collections.abc import Mapping
from types import ModuleType
from typing import Any

import numpy as np

from acvf_design.codegen.c_kernel import batch_arrays
from acvf_design.codegen.numba_kernel import batch_source
from acvf_design.codegen.python import module_from_source
from acvf_design.fileio import cache_dir, write_text_if_changed
from acvf_design.laws.derive import Derivation
from acvf_design.sim.batch import BatchState
from acvf_design.sim.closed_loop import RollForm, closed_loop_program
from acvf_design.sim.metrics import SETTLING_BAND


def numba_available() -> bool:
    """Whether numba can be imported.

    Returns
    -------
    bool
        ``True`` where ``import numba`` succeeds.

    Examples
    --------
    >>> isinstance(numba_available(), bool)
    True
    """
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


def numba_source(derivation: Derivation, limited: bool = False, bank_limited: bool = False, roll: RollForm | None = None) -> str:
    """Python source of the numba batched kernel of ``derivation``'s closed loop."""
    return batch_source(closed_loop_program(derivation, limited, bank_limited, roll=roll).program)


def load_module(source: str, label: str = "numba_batch") -> ModuleType:
    """Run generated ``source`` as a module registered under its name (numba's cache needs one), saved in the cache folder.

    The file is written for numba, whose cache is keyed by the file's contents; the module is compiled
    from ``source`` itself (:func:`~acvf_design.codegen.python.module_from_source`).
    """
    digest = hashlib.sha256(source.encode("utf-8")).hexdigest()[:20]
    name = f"acvf_generated_{label}_{digest}"
    if name in sys.modules:
        return sys.modules[name]
    path = cache_dir() / "kernels" / f"{name}.py"
    write_text_if_changed(path, source)
    return module_from_source(source, name, path, register=True)


class NumbaBatchKernel:
    """The numba counterpart of :class:`~acvf_design.sim.batch.BatchKernel` (same arrays, same results).

    Building one prints the kernel's source and loads it (numba compiles it on the first :meth:`run`).

    Parameters
    ----------
    derivation
        The derived law; its closed loop is printed into the kernel.
    limited
        Clip the lateral acceleration to ``a_max`` (then ``model_a_max`` is a per-case parameter).
    bank_limited
        Limit the bank to φ_max (then ``model_bank_limit`` is a per-case parameter).
    roll
        Roll dynamics (:class:`~acvf_design.sim.closed_loop.RollForm`): the bank integrated from wings level.

    Raises
    ------
    ~acvf_design.sim.closed_loop.Unsupported
        For a law the kernels cannot run (a stateful one among them).
    ImportError
        Where numba is not installed (:func:`numba_available`).

    Examples
    --------
    >>> import os
    >>> import tempfile
    >>> from unittest import mock
    >>> from acvf_design.sim.loop import resolve
    >>> derivation = resolve("10*sin(0.05*x)", "proposed")
    >>> with tempfile.TemporaryDirectory() as folder, mock.patch.dict(os.environ, {"ACVF_CACHE_DIR": folder}):
    ...     kernel = NumbaBatchKernel(derivation)
    >>> kernel.param_names
    ('k', 'eta', 'eps', 'alpha', 'model_w_x', 'model_w_y', 'model_v_a')
    """

    def __init__(self, derivation: Derivation, limited: bool = False, bank_limited: bool = False, roll: RollForm | None = None) -> None:
        self.closed_loop = closed_loop_program(derivation, limited, bank_limited, roll=roll)
        self.arrays = batch_arrays(False, tuple(name for name, _ in roll.states) if roll else ())
        self.source = numba_source(derivation, limited, bank_limited, roll)
        self.module = load_module(self.source)

    @property
    def param_names(self) -> tuple[str, ...]:
        """Per-case parameters, in kernel order."""
        return self.closed_loop.program.param_names

    def run(self, starts: np.ndarray, params: Mapping[str, Any], n_steps: int, dt: float, band: float = SETTLING_BAND) -> BatchState:
        """Fly every case of ``starts`` for ``n_steps`` RK4 steps of ``dt`` (all threads numba has)."""
        starts = np.asarray(starts, dtype=float)
        n = starts.shape[0]
        a = np.zeros((len(self.arrays), n))
        index = {name: i for i, name in enumerate(self.arrays)}
        a[index["x"]], a[index["y"]], a[index["chi"]] = starts[:, 0], starts[:, 1], starts[:, 2]
        a[index["alive"]] = 1.0
        for name in ("settle", "fail_t", "fail_x", "fail_y"):
            a[index[name]] = math.nan
        p = np.stack([np.broadcast_to(np.asarray(params[name], dtype=float), (n,)) for name in self.param_names])
        self.module.batch(a, np.ascontiguousarray(p), 0, n, 0, n_steps + 1, n_steps, float(dt), float(band))
        return BatchState({name: a[i] for name, i in index.items()})


__all__ = ["NumbaBatchKernel", "numba_available"]
