"""Merge FRFs of separate tests as references: stack along the input axis."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from hopperid.errors import IdentificationError
from hopperid.frf.result import FrfEstimate


def _interpolate(
    estimate: FrfEstimate, frequency_hz: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(H, H_variance, coherence)`` of ``estimate`` linearly interpolated onto the grid
    (real and imaginary parts of ``H`` separately)."""
    f = estimate.frequency_hz
    if frequency_hz.min() < f.min() or frequency_hz.max() > f.max():
        raise IdentificationError(
            f"frequency_hz spans {frequency_hz.min()}-{frequency_hz.max()} Hz, beyond a "
            f"reference's {f.min()}-{f.max()} Hz: interpolation would extrapolate"
        )

    def along(values: np.ndarray) -> np.ndarray:
        flat = values.reshape(-1, f.size)
        return np.stack([np.interp(frequency_hz, f, row) for row in flat]).reshape(
            values.shape[:-1] + (frequency_hz.size,)
        )

    h = along(estimate.H.real) + 1j * along(estimate.H.imag)
    return h, along(estimate.H_variance), along(estimate.coherence)


def merge_references(
    estimates: Sequence[FrfEstimate], *, frequency_hz: np.ndarray | None = None
) -> FrfEstimate:
    """Stack the FRFs of separate tests (one per reference) along the input axis.

    Parameters
    ----------
    estimates : sequence of FrfEstimate
        Tests with the same outputs, in reference order.
    frequency_hz : array_like, optional
        A common grid [Hz] onto which every estimate is interpolated linearly (recorded in
        ``settings["interpolated"]``). Default: the grids must be equal, else an error.

    Returns
    -------
    FrfEstimate
        ``H[output, reference input, frequency]``; ``coherence`` is the smallest over the
        references, ``n_averages`` the smallest; each test's settings are in
        ``settings["references"]``.

    Raises
    ------
    IdentificationError
        For differing grids without ``frequency_hz``, differing output counts, or
        differing exponential windows.
    """
    if len(estimates) == 0:
        raise IdentificationError("merge_references needs at least one estimate")
    outputs = {e.n_outputs for e in estimates}
    if len(outputs) != 1:
        raise IdentificationError(f"the references have different output counts {sorted(outputs)}")
    taus = {e.exponential_window_tau_s for e in estimates}
    if len(taus) != 1:
        raise IdentificationError(
            f"the references used different exponential windows (tau_s {sorted(taus, key=str)}): "
            "their poles shift differently; re-estimate them with one tau_s"
        )
    if frequency_hz is None:
        grid = estimates[0].frequency_hz
        for k, e in enumerate(estimates):
            if e.frequency_hz.shape != grid.shape or not np.allclose(
                e.frequency_hz, grid, rtol=1e-12, atol=0.0
            ):
                raise IdentificationError(
                    f"reference {k} has a different frequency grid ({e.frequency_hz.size} lines, "
                    f"{e.frequency_hz[0]}-{e.frequency_hz[-1]} Hz) from reference 0 ({grid.size} lines, "
                    f"{grid[0]}-{grid[-1]} Hz): pass frequency_hz to interpolate explicitly"
                )
        parts = [(e.H, e.H_variance, e.coherence) for e in estimates]
    else:
        grid = np.asarray(frequency_hz, dtype=float)
        parts = [_interpolate(e, grid) for e in estimates]
    settings = dict(
        references=tuple(
            dict(e.settings) | dict(estimator=e.estimator, window=e.window) for e in estimates
        ),
        interpolated=frequency_hz is not None,
        coherence="minimum over references",
    )
    return FrfEstimate(
        frequency_hz=grid,
        H=np.concatenate([p[0] for p in parts], axis=1),
        coherence=np.min(np.stack([p[2] for p in parts]), axis=0),
        n_averages=min(e.n_averages for e in estimates),
        H_variance=np.concatenate([p[1] for p in parts], axis=1),
        estimator="+".join(e.estimator for e in estimates),
        window="+".join(sorted({e.window for e in estimates})),
        settings=settings,
        exponential_window_tau_s=taus.pop(),
    )
