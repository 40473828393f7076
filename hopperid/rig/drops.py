"""Message drops of the virtual rig's logger: random per-topic drops and bursts.

A ROS 2 logger under load drops single messages (each topic its own) and, when a
subscriber stalls or a chunk is lost, bursts of consecutive messages. A
:class:`DropPattern` says which; :func:`pattern_indices` draws the dropped sample indices
of one stream (seeded). The truth sidecar records the pattern and every dropped index.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hopperid.rig.sensors import drop_indices


@dataclass(frozen=True)
class DropPattern:
    """Which messages the logger loses.

    Attributes
    ----------
    fraction : float
        Fraction of each affected stream's messages dropped at random, each stream its
        own (interior messages) [-], in [0, 1).
    burst_samples : int
        Length of each burst of consecutive dropped messages [samples]; 0: no bursts.
    bursts : int
        Bursts per affected stream (at seeded random interior positions unless
        ``burst_starts_s`` gives them).
    burst_starts_s : tuple of float
        Times of the bursts' first dropped message from the record start [s]
        (overrides ``bursts``).
    topics : tuple of str
        Streams affected; empty: every stream.
    """

    fraction: float = 0.0
    burst_samples: int = 0
    bursts: int = 1
    burst_starts_s: tuple[float, ...] = ()
    topics: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if not 0.0 <= self.fraction < 1.0:
            raise ValueError(f"drop fraction {self.fraction} must be in [0, 1)")
        if self.burst_samples < 0 or self.bursts < 0:
            raise ValueError(f"burst_samples={self.burst_samples} and bursts={self.bursts} "
                             "must be >= 0")

    def affects(self, topic: str) -> bool:
        """Whether ``topic`` loses messages under this pattern."""
        return not self.topics or topic in self.topics


def _burst_starts(pattern: DropPattern, samples: int, rate_hz: float,
                  rng: np.random.Generator) -> np.ndarray:
    if pattern.burst_samples == 0:
        return np.zeros(0, dtype=np.int64)
    last = samples - 1 - pattern.burst_samples
    if last < 1:
        raise ValueError(f"a burst of {pattern.burst_samples} samples does not fit in a record of "
                         f"{samples} samples")
    if pattern.burst_starts_s:
        starts = np.rint(np.asarray(pattern.burst_starts_s) * rate_hz).astype(np.int64)
        if starts.min() < 1 or starts.max() > last:
            raise ValueError(f"burst starts {pattern.burst_starts_s} s must lie within "
                             f"(0, {last / rate_hz:g}] s")
        return starts
    return rng.integers(1, last + 1, size=pattern.bursts)


def pattern_indices(pattern: DropPattern, topic: str, samples: int, rate_hz: float,
                    rng: np.random.Generator) -> np.ndarray:
    """Sorted indices of ``topic``'s dropped samples out of ``samples`` at ``rate_hz`` [Hz]."""
    if not pattern.affects(topic):
        return np.zeros(0, dtype=np.int64)
    single = drop_indices(samples, pattern.fraction, rng)
    starts = _burst_starts(pattern, samples, rate_hz, rng)
    bursts = (starts[:, None] + np.arange(pattern.burst_samples)[None, :]).ravel()
    return np.union1d(single, bursts).astype(np.int64)
