"""The memory stage of ``acvf bench``: peak resident memory of a fresh process running a V̇ verification on the kernels.

It runs in a child process, first: Linux carries a parent's resident size at spawn time into the
child's ``ru_maxrss``.
"""

from __future__ import annotations

import json
import subprocess
import sys
from typing import Any

from acvf_design.fileio import jsonable


def memory_child(samples: int) -> None:
    """Run in a fresh process: a V̇ verification of ``samples`` states on the kernels; print the peak RSS (MB) as JSON.

    Parameters
    ----------
    samples
        Sampled states.
    """
    import resource

    from acvf_design.analysis.verify import VerifyOptions, verify
    from acvf_design.laws.derive import derive
    from acvf_design.sim.scenarios import load_scenario

    derivation = derive(load_scenario("table1").path, "proposed")
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    out = verify(derivation, options=VerifyOptions(samples=samples, refine=False, certify=False, backend="compiled"))
    how = "acvf_design.analysis.verify.verify(options=VerifyOptions(samples, refine=False, certify=False, backend='compiled'))"
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    record = {"peak_mb": peak, "vm_hwm_mb": vm_hwm_mb(), "after_imports_mb": before, "how": how, "status": out.to_dict().get("status")}
    print(json.dumps(jsonable(record)))


def vm_hwm_mb() -> float | None:
    """This process's peak resident memory (MB), from ``/proc/self/status`` (``VmHWM``), or None where it is not available.

    Returns
    -------
    float or None
        Megabytes.

    Examples
    --------
    >>> value = vm_hwm_mb()
    >>> value is None or value > 0
    True
    """
    try:
        with open("/proc/self/status", encoding="utf-8") as handle:
            for line in handle:
                if line.startswith("VmHWM:"):
                    return float(line.split()[1]) / 1024.0
    except OSError:
        pass
    return None


def memory_run(samples: int) -> dict[str, Any]:
    """The memory stage of ``acvf bench``: :func:`memory_child` in a fresh Python process.

    Parameters
    ----------
    samples
        Sampled states of the verification.

    Returns
    -------
    dict
        ``samples`` and what the child printed (its peak RSS in MB), or ``peak_mb`` None and the child's last error line.

    Examples
    --------
    The child derives the Table I law and verifies it, too long for an example, so the call is shown, not run:
    ``memory_run(1000)`` returns ``{"samples": 1000, "peak_mb": ..., "vm_hwm_mb": ..., "after_imports_mb": ...,
    "how": ..., "status": ...}`` (megabytes; ``status``: the verification's), or ``{"peak_mb": None, "error": ...}``
    when the child fails.
    """
    code = f"from acvf_design.studies.bench_memory import memory_child; memory_child({int(samples)})"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=1800, check=False)
    if proc.returncode != 0:
        last = (proc.stderr.strip().splitlines() or [f"exit status {proc.returncode}"])[-1][:300]
        return {"peak_mb": None, "error": f"the memory child failed: {last}"}
    return {"samples": samples, **json.loads(proc.stdout.strip().splitlines()[-1])}


__all__ = ["memory_run"]
