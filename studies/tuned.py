"""The tuned comparison: every law tuned to one settle-by time and bank limit, its Pareto front over its gains, the OCP front.

Thin script: the study is :mod:`acvf_design.studies.tuned`; this writes ``tuned.json`` and its figures into --out.
Run: `python studies/tuned.py --out results/`.
"""

from __future__ import annotations

import sys

from acvf_design.studies.catalog import study_main

if __name__ == "__main__":
    sys.exit(study_main("tuned"))
