"""Suite-wide settings, applied before any test module imports numpy.

One BLAS thread, as the command line runs (hopperid/cli.py): the suite's matrices are
small, and OpenBLAS threads on a shared 2-core machine mostly wait for each other.
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
