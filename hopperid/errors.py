"""Package exceptions.

Every exception hopperid raises on bad input subclasses both :class:`HopperidError` and
the matching builtin, so callers may catch either.
"""

from __future__ import annotations


class HopperidError(Exception):
    """Base class of all hopperid errors."""


class ModelFileError(HopperidError, ValueError):
    """A model file is malformed: the message names the file and the key."""


class SetupFileError(HopperidError, ValueError):
    """A test-setup file is malformed: the message names the file and the key."""


class LogFormatError(HopperidError, ValueError):
    """A log file cannot be read, or is damaged: the message names the file and the place."""


class ParameterError(HopperidError, KeyError):
    """An unknown or invalid model parameter name."""

    def __str__(self) -> str:  # KeyError quotes its message; show it plainly
        return str(self.args[0]) if self.args else ""


class IdentificationError(HopperidError, ValueError):
    """The data cannot support the identification asked for (the message says why)."""


class RefinementDivergedError(IdentificationError):
    """The pole refinement left the stable half-plane or the band (its poles are unusable)."""


class UpdateError(HopperidError, ValueError):
    """A model update cannot be set up or did not converge."""


class PipelineFileError(HopperidError, ValueError):
    """A pipeline file is malformed: the message names the file and the key."""


class StreamError(HopperidError, ValueError):
    """A stream cannot be found or processed as asked: the message names the topic and why."""


class SignalError(HopperidError, ValueError):
    """Signal arrays are malformed: the message names the argument, channel and sample."""


class DesignError(HopperidError, ValueError):
    """A design request is malformed (the message names the option and why)."""


class OptionError(HopperidError, ValueError):
    """A command-line option or function argument has a bad value: the message names it."""


class OutputError(HopperidError, ValueError):
    """An output would overwrite an input or a file hopperid did not write: the message names
    the file and the option."""
