"""FRFs of the hopper model: vectorized vs a per-frequency ``numpy.linalg.solve`` loop.

36 outputs (12 triaxial body points) x 2 inputs (magnet, hammer) x 4,000 frequencies.
Run: ``python benchmarks/bench_model.py``.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from hopperid.model import assemble, build_basis, excitation_vector, frf, point_outputs, read_model
from hopperid.model.lagrange import generalized_force
from hopperid.model.response import decompose

MODEL = Path(__file__).parents[1] / "data" / "models" / "scaled_hopper.toml"


def best_of(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    model = read_model(MODEL)
    basis = build_basis(model)
    lm = assemble(model, basis)
    chain = basis.chain
    rng = np.random.default_rng(0)
    points = rng.uniform(-0.3, 0.3, size=(12, 3))
    outputs = np.vstack([point_outputs(chain, "hopper", p) for p in points])
    inputs = np.column_stack([excitation_vector(model, chain, "magnet"),
                              generalized_force(chain, "hopper", [0.1, 0.2, 0.3],
                                                np.array([1.0, 1.0, 1.0]) / np.sqrt(3))])
    f = np.linspace(1.0, 50.0, 4000)
    omega = 2 * np.pi * f

    def loop():
        out = np.empty((outputs.shape[0], inputs.shape[1], len(f)), complex)
        for k, w in enumerate(omega):
            z = lm.C - w ** 2 * lm.M + 1j * w * lm.B
            out[:, :, k] = outputs @ np.linalg.solve(z, inputs)
        return out

    dec = decompose(lm)
    reference = loop()
    for method in ("modal", "direct"):
        got = frf(lm, f, inputs, outputs, method=method, decomposition=dec)
        err = np.abs(got - reference).max() / np.abs(reference).max()
        print(f"{method:>6}: max relative difference to the loop {err:.1e}")
    t_loop = best_of(loop, 5)
    t_modal = best_of(lambda: frf(lm, f, inputs, outputs, decomposition=dec), 50)
    t_modal_full = best_of(lambda: frf(lm, f, inputs, outputs), 50)
    t_direct = best_of(lambda: frf(lm, f, inputs, outputs, method="direct"), 20)
    print(f"shape {reference.shape} (outputs x inputs x frequencies)")
    print(f"per-frequency numpy.linalg.solve loop : {1e3 * t_loop:8.2f} ms")
    print(f"vectorized modal (decomposition given): {1e3 * t_modal:8.2f} ms  "
          f"speed-up {t_loop / t_modal:6.1f}x")
    print(f"vectorized modal (incl. eigen-solve)  : {1e3 * t_modal_full:8.2f} ms  "
          f"speed-up {t_loop / t_modal_full:6.1f}x")
    print(f"vectorized batched direct solve       : {1e3 * t_direct:8.2f} ms  "
          f"speed-up {t_loop / t_direct:6.1f}x")


if __name__ == "__main__":
    main()
