"""Compare the results.json of two runs leaf by leaf (not a benchmark: a check that a change
keeps a run's results).

    python benchmarks/compare_runs.py A/results.json B/results.json ROOT_A ROOT_B

Paths under ``ROOT_A`` / ``ROOT_B`` (the two checkouts) are normalised, and the creation
time is ignored; prints every top-level key with differing leaves, how many, and the
largest relative difference of a number (inf: a text or a structure differs).
"""

from __future__ import annotations

import json
import math
import sys
from typing import Any, Iterator


def leaves(x: Any, path: str = "") -> Iterator[tuple[str, Any]]:
    """(dotted path, value) of every leaf of a JSON document."""
    if isinstance(x, dict):
        for k, v in x.items():
            yield from leaves(v, f"{path}.{k}")
    elif isinstance(x, list):
        for i, v in enumerate(x):
            yield from leaves(v, f"{path}[{i}]")
    else:
        yield path, x


def differences(a: str, b: str, root_a: str, root_b: str) -> dict[str, list]:
    """Top-level key -> [differing leaves, largest relative difference, an example path]."""
    A = dict(leaves(json.loads(open(a).read().replace(root_a, "ROOT"))))
    B = dict(leaves(json.loads(open(b).read().replace(root_b, "ROOT"))))
    out: dict[str, list] = {}
    for k in sorted(set(A) | set(B)):
        x, y = A.get(k), B.get(k)
        if k == ".pipeline.created_utc" or x == y:
            continue
        numbers = isinstance(x, float) and isinstance(y, float)
        rel = abs(x - y) / max(abs(x), abs(y), 1e-300) if numbers else math.inf
        d = out.setdefault(k.split("[")[0].split(".")[1], [0, 0.0, k])
        d[0], d[1] = d[0] + 1, max(d[1], rel)
    return out


def main() -> None:
    diff = differences(*sys.argv[1:5])
    print("differing top-level keys:" if diff else "no difference")
    for top, (n, rel, k) in diff.items():
        print(f"  {top}: {n} leaves, max relative difference {rel:.2g} (e.g. {k})")


if __name__ == "__main__":
    main()
