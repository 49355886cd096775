"""Table I: the paper's value, the toolkit's value and the difference for every row (arcsine = RECONSTRUCTION).

Thin script: the study is :func:`acvf_design.studies.catalog.run_study` ("table1"); this writes its figures and
data files (JSON, CSV) into --out. Run: `python studies/table1.py --out results/` (--duration for a short run).
"""

from __future__ import annotations

import sys

from acvf_design.studies.catalog import study_main

if __name__ == "__main__":
    sys.exit(study_main("table1"))
