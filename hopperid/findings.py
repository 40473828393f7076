"""Diagnostics as data: what a stage found, as fields, and its sentence rendered once.

A stage that finds something the caller must act on (a channel of low coherence, a pole
refinement that diverged) issues a :class:`FindingWarning` carrying a :class:`Finding`.
Callers that record warnings decide by the finding's fields (:func:`findings_of`), never by
the warning's text, so rewording a sentence changes no behaviour; the text a user reads is
:meth:`Finding.render`'s, the one place it is written.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace

#: Finding kinds (the ``kind`` field), one per thing a caller acts on.
NOTE = "note"                          # a plain warning of a stage, kept as it was worded
LOW_COHERENCE = "low-coherence"        # an estimator's, model-blind
COHERENCE_WHERE_EXPECTED = "low-coherence-where-expected"  # screened against the model
FORCE_SCALE = "force-scale"            # measured FRFs far from the model's level
REFINEMENT_DIVERGED = "refinement-diverged"


@dataclass(frozen=True)
class Finding:
    """One diagnostic of a stage.

    Attributes
    ----------
    kind : str
        What was found (:data:`LOW_COHERENCE`, :data:`REFINEMENT_DIVERGED`, ...).
    source : str or None
        The log(s) it was found in, as the user named them (``"sweep.mcap"``).
    text : str
        The sentence, without the channel it concerns (``"coherence below 0.5 on 12 lines,
        at 30-31 Hz"``).
    channel : int or None
        Index of the output channel the finding concerns, in the arrays of the stage that
        found it (``outputs[channel]``); None for a finding of the whole estimate.
    channel_name : str or None
        The channel's name once a caller that knows it has named it (:meth:`named`).
    band_hz : tuple of (float, float)
        The bands [Hz] it concerns (may be empty).
    values : mapping of str to float
        Its figures (e.g. ``{"min_coherence": 0.5, "lines": 12}``).
    """

    kind: str
    text: str
    source: str | None = None
    channel: int | None = None
    channel_name: str | None = None
    band_hz: tuple[tuple[float, float], ...] = ()
    values: Mapping[str, float] = field(default_factory=dict)

    def render(self) -> str:
        """The user's sentence: ``"<source>: <channel>: <text>"`` (``outputs[k]`` while the
        channel is unnamed; each part only when known)."""
        parts = [self.source] if self.source else []
        if self.channel is not None:
            parts.append(self.channel_name or f"outputs[{self.channel}]")
        return ": ".join([*parts, self.text])

    def named(self, channels: Sequence[str]) -> Finding:
        """This finding with its channel named from ``channels`` (indexed as the stage's
        outputs)."""
        if self.channel is None or self.channel_name is not None:
            return self
        return replace(self, channel_name=channels[self.channel])


class FindingWarning(UserWarning):
    """A warning that carries a :class:`Finding` (``.finding``); its text is the render."""

    def __init__(self, finding: Finding | str) -> None:
        # a tool that rebuilds a warning from its text (``cls(*args)``: pytest-xdist, copy)
        # gets a NOTE of that text
        finding = finding if isinstance(finding, Finding) else Finding(NOTE, str(finding))
        super().__init__(finding.render())
        self.finding = finding

    def __reduce__(self):
        return FindingWarning, (self.finding,)


def finding_of(message: Warning | str) -> Finding | None:
    """The finding a recorded warning's ``message`` carries, or None for a plain warning."""
    return message.finding if isinstance(message, FindingWarning) else None


def as_finding(message: Warning | str) -> Finding:
    """The finding of a recorded warning's ``message``; a plain warning becomes a
    :data:`NOTE` of its text."""
    return finding_of(message) or Finding(NOTE, str(message))


def findings_of(caught: Iterable[warnings.WarningMessage], kind: str | None = None
                ) -> list[Finding]:
    """The findings among recorded warnings (``warnings.catch_warnings(record=True)``),
    only those of ``kind`` if given."""
    found = [finding_of(w.message) for w in caught]
    return [f for f in found if f is not None and (kind is None or f.kind == kind)]


def warn_finding(finding: Finding, stacklevel: int = 2) -> None:
    """Issue ``finding`` as a :class:`FindingWarning` (``stacklevel`` as for
    :func:`warnings.warn`, counted from the caller)."""
    warnings.warn(FindingWarning(finding), stacklevel=stacklevel + 1)
