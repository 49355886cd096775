"""What the paper compares, shared by the reproduction (:mod:`~acvf_design.studies.reproduce`) and the
sensitivity studies (:mod:`~acvf_design.studies.sensitivity`), so that neither imports the other.
"""

from __future__ import annotations

#: The paper's Fig. 5 compares these three laws.
FIG5_LAWS = ("proposed", "nelson", "arcsine")

__all__ = ["FIG5_LAWS"]
