"""Reading a 200-function UFF58b file: hopperid's reader vs pyuff alone.

Run: ``python benchmarks/bench_uff.py [--functions 200] [--lines 4001] [--repeat 3]``

Writes ``--functions`` binary FRFs (58b, double, ``--lines`` lines each; 20 responses x 10
references) with pyuff into a temporary folder, then times, best of ``--repeat``:

- pyuff alone: ``pyuff.UFF(path).read_sets()`` (every dataset as a dict);
- hopperid: :func:`hopperid.exchange.read.read_uff` (pyuff plus the checks, SI units, DOFs)
  and :func:`hopperid.exchange.functions.frf_set` (the ``H[response, reference, f]`` matrix).

Prints both times and their ratio (hopperid / pyuff), and whether both read the same values.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from hopperid.exchange.functions import frf_set  # noqa: E402
from hopperid.exchange.read import Dof, read_uff  # noqa: E402
from hopperid.exchange.write import frf_datasets, write_uff  # noqa: E402


def make_file(path: Path, n_functions: int, n_lines: int) -> np.ndarray:
    """A 58b file of ``n_functions`` FRFs (10 references); returns ``H[resp, ref, f]``."""
    n_ref = 10
    n_resp = max(n_functions // n_ref, 1)
    rng = np.random.default_rng(0)
    f = np.linspace(0.0, 2000.0, n_lines)
    H = rng.standard_normal((n_resp, n_ref, n_lines)) + 1j * rng.standard_normal((n_resp, n_ref, n_lines))
    write_uff(path, frf_datasets(f, H, [Dof(k + 1, 3) for k in range(n_resp)],
                                 [Dof(1000 + j, -3) for j in range(n_ref)], binary=True))
    return H


def best_of(repeat: int, func) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = func()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--functions", type=int, default=200)
    parser.add_argument("--lines", type=int, default=4001)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    import pyuff

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.uff"
        H = make_file(path, args.functions, args.lines)
        size = path.stat().st_size / 1e6
        t_pyuff, sets = best_of(args.repeat, lambda: pyuff.UFF(str(path)).read_sets())
        t_ours, frfs = best_of(args.repeat, lambda: frf_set(read_uff(path).functions))
    same = np.array_equal(frfs.estimate.H, H) and \
        all(np.array_equal(d["data"], H[k // 10, k % 10]) for k, d in enumerate(sets))
    print(f"{args.functions} FRFs x {args.lines} lines, 58b double, {size:.1f} MB")
    print(f"pyuff read_sets           : {t_pyuff:8.3f} s")
    print(f"hopperid read_uff+frf_set : {t_ours:8.3f} s")
    print(f"ratio hopperid / pyuff    : {t_ours / t_pyuff:8.2f}")
    print(f"same values               : {same}")


if __name__ == "__main__":
    main()
