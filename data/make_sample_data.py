"""Rebuild the bundled sample campaign in data/logs/ (deterministic: same bytes every run).

Run from anywhere: ``python data/make_sample_data.py``. Each log is one ``hopperid simulate``
command (listed in data/README.md), run from the repository root with relative paths so
that the truth sidecars hold no machine-specific path.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from hopperid.cli import main

ROOT = Path(__file__).resolve().parents[1]
#: The slightly worn rig of the campaign (data/README.md lists the resulting modes).
TRUE = "support.c_x=33000,support.c_z=84000,support.b_x=88,rod.c=4830,rod.b=1.5"
COMMON = ["data/models/scaled_hopper.toml", "--setup", "data/setup.toml", "--rate-hz", "200",
          "--true", TRUE, "--format", "ros2"]
RUNS = {
    "chirp": ["--test", "chirp", "--duration-s", "60", "--band", "2,45", "--seed", "1",
              "--out", "data/logs/chirp.mcap"],
    "hammer": ["--test", "hammer", "--duration-s", "50", "--seed", "2", "--oversample", "8",
               "--out", "data/logs/hammer.mcap"],
}


def build() -> int:
    """Write every log and its truth sidecar; return the first non-zero exit code, else 0."""
    os.chdir(ROOT)
    (ROOT / "data" / "logs").mkdir(exist_ok=True)
    for args in RUNS.values():
        code = main(["simulate", *COMMON, *args])
        if code:
            return code
    return 0


if __name__ == "__main__":
    sys.exit(build())
