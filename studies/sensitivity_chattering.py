"""eps -> 0 for the sliding-mode laws and the sign law at several steps: chattering makes the effort step-dependent.

Thin script: the study is :func:`acvf_design.studies.catalog.run_study` ("sensitivity_chattering"); this writes its figures and
data files (JSON, CSV) into --out. Run: `python studies/sensitivity_chattering.py --out results/` (--duration for a short run).
"""

from __future__ import annotations

import sys

from acvf_design.studies.catalog import study_main

if __name__ == "__main__":
    sys.exit(study_main("sensitivity_chattering"))
