"""The per-law Monte Carlo: every law from the same random starts and winds, fraction settled and why starts fail.

Thin script: the study is :mod:`acvf_design.studies.montecarlo_laws`; this writes ``montecarlo_laws.json`` and its figures into --out.
Run: `python studies/montecarlo_laws.py --out results/`.
"""

from __future__ import annotations

import sys

from acvf_design.studies.catalog import study_main

if __name__ == "__main__":
    sys.exit(study_main("montecarlo_laws"))
