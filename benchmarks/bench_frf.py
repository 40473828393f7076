"""Benchmark: the FRF stage's cross-spectral core against scipy.signal.csd.

Same data (2 inputs x 18 outputs, 60 s at 1 kHz, Hann, nperseg 4096, 50 % overlap): the
core's one pass for Gxx, Gyx and Gyy versus scipy.signal.csd called (a) once with
broadcasting over all pairs and (b) pair by pair. Prints the times, their ratios and the
largest relative difference between the spectra.

Run: python benchmarks/bench_frf.py
"""

from __future__ import annotations

import timeit

import numpy as np
import scipy.signal

from hopperid.frf.spectra import cross_spectral_matrices

FS, SECONDS, N_IN, N_OUT, NPERSEG = 1000.0, 60.0, 2, 18, 4096


def scipy_broadcast(x, y):
    kwargs = dict(fs=FS, window="hann", nperseg=NPERSEG, noverlap=NPERSEG // 2)
    _, gxx = scipy.signal.csd(
        x[np.newaxis], x[:, np.newaxis], **kwargs
    )  # [i, j] = E[X_i conj(X_j)]
    _, gyx = scipy.signal.csd(x[np.newaxis], y[:, np.newaxis], **kwargs)
    _, gyy = scipy.signal.welch(y, **kwargs)
    return gxx, gyx, gyy


def scipy_pairs(x, y):
    kwargs = dict(fs=FS, window="hann", nperseg=NPERSEG, noverlap=NPERSEG // 2)
    gxx = np.array(
        [[scipy.signal.csd(x[j], x[i], **kwargs)[1] for j in range(N_IN)] for i in range(N_IN)]
    )
    gyx = np.array(
        [[scipy.signal.csd(x[i], y[o], **kwargs)[1] for i in range(N_IN)] for o in range(N_OUT)]
    )
    gyy = np.array([scipy.signal.welch(y[o], **kwargs)[1] for o in range(N_OUT)])
    return gxx, gyx, gyy


def core(x, y):
    spectra = cross_spectral_matrices(x, y, FS, nperseg=NPERSEG, window="hann")
    return spectra.Gxx, spectra.Gyx, spectra.Gyy


def best_of(function, *args, repeat=5):
    return min(timeit.repeat(lambda: function(*args), number=1, repeat=repeat))


def main() -> None:
    rng = np.random.default_rng(0)
    n = int(SECONDS * FS)
    x = rng.standard_normal((N_IN, n))
    y = rng.standard_normal((N_OUT, N_IN)) @ x + 0.1 * rng.standard_normal((N_OUT, n))
    ours = core(x, y)
    print(
        f"data: {N_IN} inputs x {N_OUT} outputs x {SECONDS:g} s at {FS:g} Hz, Hann, nperseg={NPERSEG}, 50 % overlap"
    )
    t_core = best_of(core, x, y)
    for name, function in (
        ("scipy.signal.csd broadcast", scipy_broadcast),
        ("scipy.signal.csd pair by pair", scipy_pairs),
    ):
        reference = function(x, y)
        worst = max(
            float(np.max(np.abs(a - b)) / np.max(np.abs(b))) for a, b in zip(ours, reference)
        )
        t_ref = best_of(function, x, y)
        print(
            f"{name:32s} {t_ref * 1e3:8.1f} ms   core {t_core * 1e3:7.1f} ms   "
            f"ratio scipy/core {t_ref / t_core:5.2f}   max rel. difference {worst:.1e}"
        )


if __name__ == "__main__":
    main()
