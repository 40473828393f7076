"""Moved to :mod:`hopperid.experiment.identify` (issue 15).

Kept only for ``pipeline/review_inputs.py``, which issue 18 rewrites; delete this module
when that lands.
"""

from hopperid.experiment.identify import Identification

__all__ = ["Identification"]
