"""The printed tables of ``hopperid identify``: modes of logs, of universal files (FRFs and
time histories); one row layout for each, shared by the command's entries."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from hopperid.formatting import format_uncertain

if TYPE_CHECKING:
    from hopperid.experiment.uff_identify import UffIdentification
    from hopperid.experiment.uff_operational import UffOperational
    from hopperid.model import Modes

TABLE_HEADER = (f"{'mode':>4} {'f ± std [Hz]':>20} {'zeta ± std [%]':>18} {'MPC':>5} "
                f"{'model mode (f [Hz])':>19} {'MAC':>5}")


def mode_row(k: int, m, model_frequency_hz) -> str:
    """Row ``k`` (0-based) of the modal table: an identified mode and its model pairing."""
    model = "-" if m.model_mode is None else \
        f"{m.model_mode + 1} ({model_frequency_hz[m.model_mode]:.3f})"
    mac = "-" if m.model_mode is None else f"{m.mac:.3f}"
    return (f"{k + 1:>4} {format_uncertain(m.frequency_hz, m.frequency_std_hz):>20} "
            f"{format_uncertain(100 * m.damping_ratio, 100 * m.damping_ratio_std):>18} "
            f"{m.mpc:5.3f} {model:>19} {mac:>5}  {','.join(str(t + 1) for t in m.tests)}")


def mode_lines(modes: Sequence, model_modes: Modes | None, model_mode: Sequence[int | None],
               macs: Sequence[float]) -> list[str]:
    """The modal table's header and one line per mode (``ModeEstimate``)."""
    paired = model_modes is not None
    lines = [f"{'mode':>4} {'f [Hz]':>10} {'+-':>8} {'zeta [%]':>8} {'+-':>6} {'MPC':>5}"
             + (f" {'model':>12} {'MAC':>5}" if paired else "")]
    for k, m in enumerate(modes):
        line = (f"{k + 1:>4} {m.frequency_hz:10.4f} {m.fit_frequency_std_hz:8.4f} "
                f"{100 * m.damping_ratio:8.3f} {100 * m.fit_damping_ratio_std:6.3f} {m.mpc:5.3f}")
        if paired:
            ref = model_mode[k]
            line += (" " * 13 + "    -" if ref is None else
                     f" {ref + 1:>3} ({model_modes.frequency_hz[ref]:6.2f}) {macs[k]:5.3f}")
        lines.append(line)
    return lines


def print_uff_table(result: UffIdentification) -> None:
    """Print the modal table of ``hopperid identify FILE.uff``."""
    frf = result.modes.frf
    for line in mode_lines(result.modes.modal.modes, result.model_modes, result.model_mode,
                           result.mac):
        print(line)
    for item in result.not_observed:
        print(f"model mode {item['model_mode']} ({item['frequency_hz']:.2f} Hz): "
              f"not observed: {item['reason']}")
    role = "references (by reciprocity)" if result.modes.reciprocal else "responses"
    print(f"{len(result.files)} file(s): {frf.estimate.H.shape[0]} responses x "
          f"{frf.estimate.H.shape[1]} references, {frf.frf_type} [{frf.unit}], band "
          f"{result.modes.band_hz[0]:g}..{result.modes.band_hz[1]:g} Hz; shapes at the {role}")
    if result.model_modes is not None:
        print(level_line(result.level_check))


def level_line(check) -> str:
    """The line of a universal file's level check (a ``LevelCheck``)."""
    if check.reason:
        return f"FRF level against the model: not checked: {check.reason}"
    left = "".join(f"; {ref} left out: {why}" for ref, why in check.not_used)
    return (f"FRF level against the model: {check.ratio:.3g} x (references "
            f"{', '.join(check.references)}){left}")


def print_uff_operational(found: UffOperational) -> None:
    """Print the modes and the lines of ``hopperid identify FILE.uff --output-only``."""
    for line in mode_lines(found.result.modal.modes, found.model_modes, found.model_mode,
                           found.mac):
        print(line)
    for h in found.result.harmonics:
        print(f"harmonic {h.frequency_hz:.4f} Hz (not a mode): {h.evidence}")
    for item in found.not_observed:
        print(f"model mode {item['model_mode']} ({item['frequency_hz']:.2f} Hz): "
              f"not observed: {item['reason']}")
    print(f"{len(found.files)} file(s): {len(found.history.channels)} time histories of "
          f"{found.history.time_s.size} samples at {found.sample_rate_hz:g} Hz, output-only "
          f"(SSI-cov), band {found.band_hz[0]:g}..{found.band_hz[1]:g} Hz; shapes unscaled")
    for note in found.notes:
        print(f"note: {note}")
