"""``python -m hopperid`` runs the command line."""

import sys

from hopperid.cli import main

sys.exit(main())
