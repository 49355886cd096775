"""Fig. 5: the Table I sinusoid with the paper's three laws, and every law of the toolkit.

Thin script: the study is :func:`acvf_design.studies.catalog.run_study` ("fig5_comparison"); this writes its figures and
data files (JSON, CSV) into --out. Run: `python studies/fig5_comparison.py --out results/` (--duration for a short run).
"""

from __future__ import annotations

import sys

from acvf_design.studies.catalog import study_main

if __name__ == "__main__":
    sys.exit(study_main("fig5_comparison"))
