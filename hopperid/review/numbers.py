"""Numbers as a test engineer reads them: rounded to their uncertainty."""

from __future__ import annotations

import math


def _decimals(std: float) -> int:
    """Decimal places that keep one significant digit of ``std`` (two when it starts with 1)."""
    exponent = math.floor(math.log10(std))
    lead = std / 10.0 ** exponent
    places = -exponent + (1 if round(lead, 6) < 2 else 0)
    if round(std, max(places, 0)) >= 10.0 ** (exponent + 1) and round(lead) >= 10:
        places -= 1   # 0.96 -> 1.0, not 0.96
    return places


def with_uncertainty(value: float, std: float, digits: int = 4) -> tuple[str, str]:
    """``value`` and ``std`` as strings rounded to the uncertainty's leading digit(s).

    ``(83997.3, 1.5)`` -> ``("83997.3", "1.5")``; ``(83997.3, 2.4)`` -> ``("83997", "2")``;
    ``(34.0, 0.004)`` -> ``("34.000", "0.004")``. Without a finite positive std the value
    keeps ``digits`` significant digits (trailing zeros kept) and the std reads ``"-"``.
    """
    if not math.isfinite(value):
        return "-", "-"
    if not (math.isfinite(std) and std > 0):
        places = max(digits - 1 - math.floor(math.log10(abs(value))), 0) if value else digits - 1
        return f"{value:.{places}f}", "-"
    places = _decimals(std)
    if places >= 0:
        return f"{value:.{places}f}", f"{std:.{places}f}"
    q = 10.0 ** -places
    return f"{math.floor(value / q + 0.5) * q:.0f}", f"{math.floor(std / q + 0.5) * q:.0f}"


def plain(value: float, digits: int = 4) -> str:
    """``value`` with ``digits`` significant digits, trailing zeros kept (``34.00``)."""
    return with_uncertainty(value, math.nan, digits)[0]
