"""Trends across the tests of a campaign.

Each series (one quantity of one item over the tests, in test order) gets a robust
Theil-Sen slope and a Mann-Kendall test (Kendall's tau of the values against the test
order). A series is flagged when its change is both significant (``p < alpha``) and large
(``|slope| * (n - 1) / |median| >= min_total_change``). Model parameters and mode
frequencies are flagged for a drift either way; a resonance margin only when it shrinks
(the mode moves toward the operating band), and also when it shrinks at every test.

References
----------
H. B. Mann, "Nonparametric tests against trend", Econometrica 13 (1945) 245-259.
P. K. Sen, "Estimates of the regression coefficient based on Kendall's tau", JASA 63
(1968) 1379-1389.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats

#: (kind, quantity, direction): the series examined; direction -1 flags decreases only.
SERIES = (("parameter", "value", 0), ("mode", "frequency_hz", 0),
          ("model_mode", "frequency_hz", 0), ("margin", "margin_ratio", -1))


@dataclass(frozen=True)
class Trend:
    """The trend of one series across the tests.

    Attributes
    ----------
    kind, item, quantity : str
        The table's columns naming the series (e.g. ``"parameter", "support.c_x", "value"``).
    n : int
        Tests with a value.
    slope_per_test : float
        Theil-Sen slope [quantity's unit per test].
    relative_change_per_test : float
        ``slope_per_test / |median|``.
    total_relative_change : float
        ``slope_per_test * (n - 1) / |median|``.
    p_value : float
        Two-sided Mann-Kendall p-value.
    monotonic : bool
        The values change in the slope's direction at every test.
    flagged : bool
    statement : str
    """

    kind: str
    item: str
    quantity: str
    n: int
    slope_per_test: float
    relative_change_per_test: float
    total_relative_change: float
    p_value: float
    monotonic: bool
    flagged: bool
    statement: str


def fit_trend(order: np.ndarray, values: np.ndarray) -> tuple[float, float, float, bool]:
    """Theil-Sen slope, intercept, Mann-Kendall p-value and monotonicity of one series.

    Parameters
    ----------
    order : ndarray, shape (n,)
        Test order (index or days) [-].
    values : ndarray, shape (n,)
        Finite values, n >= 3.
    """
    order, values = np.asarray(order, float), np.asarray(values, float)
    if order.shape != values.shape or order.size < 3:
        raise ValueError(f"need matching series of >= 3 points, got {order.shape}, {values.shape}")
    slope, intercept, _, _ = stats.theilslopes(values, order)
    _, p = stats.kendalltau(order, values)
    steps = np.diff(values[np.argsort(order, kind="stable")])
    monotonic = bool(np.all(steps * np.sign(slope) > 0)) if slope != 0 else False
    return float(slope), float(intercept), float(p if np.isfinite(p) else 1.0), monotonic


def _statement(t: dict, required_ratio: float | None, last: float) -> str:
    what = f"{t['item']} {t['quantity']}"
    text = (f"{what} changes {100 * t['relative_change_per_test']:+.2f} % per test "
            f"({100 * t['total_relative_change']:+.1f} % over {t['n']} tests, "
            f"Mann-Kendall p = {t['p_value']:.2g})")
    if t["kind"] == "margin" and t["slope_per_test"] < 0 and required_ratio is not None:
        if last <= required_ratio:
            return text + "; the margin is already below the required ratio"
        tests = (last - required_ratio) / -t["slope_per_test"]
        text += f"; at this rate it falls below {required_ratio:g} in about {tests:.0f} tests"
    return text


def series_trend(kind: str, item: str, quantity: str, order: np.ndarray, values: np.ndarray, *,
                 direction: int = 0, alpha: float = 0.01, min_total_change: float = 0.05,
                 required_ratio: float | None = None) -> Trend:
    """The :class:`Trend` of one series (see the module docstring for the flagging rule)."""
    slope, intercept, p, monotonic = fit_trend(order, values)
    scale = abs(float(np.median(values))) or 1.0
    n = int(len(values))
    total = slope * (float(np.ptp(order)) if n > 1 else 0.0) / scale
    toward = direction == 0 or np.sign(slope) == direction
    large = abs(total) >= min_total_change
    flagged = bool(toward and large and (p < alpha or (monotonic and n >= 5)))
    t = dict(kind=kind, item=item, quantity=quantity, n=n, slope_per_test=slope,
             relative_change_per_test=slope / scale, total_relative_change=total, p_value=p,
             monotonic=monotonic, flagged=flagged)
    last = intercept + slope * float(np.max(order))
    return Trend(**t, statement=_statement(t, required_ratio, last))


def find_trends(table: pd.DataFrame, *, alpha: float = 0.01, min_total_change: float = 0.05,
                min_tests: int = 4, required_ratio: float | None = None) -> list[Trend]:
    """Trends of every examined series of a campaign table (flagged ones first).

    Parameters
    ----------
    table : DataFrame
        The long campaign table (columns ``order, status, kind, item, quantity, value``).
    alpha : float
        Significance level of the Mann-Kendall test.
    min_total_change : float
        Smallest relative change over the campaign that is flagged (0.05 = 5 %).
    min_tests : int
        Series with fewer finite values are skipped.
    required_ratio : float, optional
        The required margin ratio, to say when a shrinking margin would reach it.
    """
    ok = table[(table["status"] == "ok") & np.isfinite(table["value"].astype(float))]
    trends = []
    for kind, quantity, direction in SERIES:
        rows = ok[(ok["kind"] == kind) & (ok["quantity"] == quantity)]
        for item, group in rows.groupby("item", sort=True):
            if len(group) < min_tests:
                continue
            trends.append(series_trend(kind, str(item), quantity, group["order"].to_numpy(float),
                                       group["value"].to_numpy(float), direction=direction,
                                       alpha=alpha, min_total_change=min_total_change,
                                       required_ratio=required_ratio))
    return sorted(trends, key=lambda t: (not t.flagged, t.p_value))
