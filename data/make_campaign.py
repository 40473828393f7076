"""Make a small campaign in data/campaign/ for ``pipelines/scaled_hopper_campaign.toml``.

Five dated hammer tests of the scaled hopper while its supports wear (vertical support
stiffness from 84 down to 76 kN/m; the rest as the bundled sample rig, data/README.md), one
folder per test, each written by one ``hopperid simulate`` command (deterministic seeds).
Five tests, because a trend over three cannot be significant. Run from anywhere:
``python data/make_campaign.py [OUT]`` (about 15 s; default OUT data/campaign); then
``hopperid campaign pipelines/scaled_hopper_campaign.toml``. The folder is not shipped
(it is listed in .gitignore); rebuild it whenever needed.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from hopperid.cli import main

ROOT = Path(__file__).resolve().parents[1]
#: The bundled sample rig without its vertical support stiffness, which wears.
WORN = "support.c_x=33000,support.b_x=88,rod.c=4830,rod.b=1.5"
#: Test folder (date and label) -> true vertical support stiffness [N/m].
TESTS = {"2025-01-15_new": 84000, "2025-03-15": 82000, "2025-05-15": 80000,
         "2025-07-15": 78000, "2025-09-15_worn": 76000}


def commands(out_dir: str = "data/campaign") -> list[list[str]]:
    """The ``hopperid simulate`` argument lists, one per test, relative to the repo root
    (``out_dir`` relative to it, or absolute)."""
    out = []
    for seed, (folder, c_z) in enumerate(TESTS.items(), start=11):
        out.append(["simulate", "data/models/scaled_hopper.toml", "--setup", "data/setup.toml",
                    "--rate-hz", "200", "--format", "ros2", "--test", "hammer",
                    "--duration-s", "50", "--oversample", "8", "--seed", str(seed),
                    "--true", f"{WORN},support.c_z={c_z}",
                    "--out", f"{out_dir}/{folder}/hammer.mcap"])
    return out


def build(out_dir: str | Path = "data/campaign") -> int:
    """Write every test's log and truth sidecar into ``out_dir`` (relative to the repository
    root); the first non-zero exit code, else 0."""
    here = Path.cwd()
    os.chdir(ROOT)
    try:
        for args in commands(str(out_dir)):
            Path(args[-1]).parent.mkdir(parents=True, exist_ok=True)
            code = main(args)
            if code:
                return code
    finally:
        os.chdir(here)
    return 0


if __name__ == "__main__":
    sys.exit(build(*sys.argv[1:2]))
