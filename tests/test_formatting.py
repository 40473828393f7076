"""Numbers rounded to their uncertainty, with their unit (hopperid.formatting)."""

import math

import pytest

from hopperid.formatting import format_uncertain, format_value, parameter_unit, plural


@pytest.mark.parametrize("value, std, unit, text", [
    (83996.756, 1.507, "N/m", "83 997 ± 2 N/m"),            # the example
    (33.99713, 0.00037, "Hz", "33.9971 ± 0.0004 Hz"),
    (0.0157008, 6.7e-6, "", "0.015701 ± 0.000007"),
    (4830.0257, 0.0768, "N/m", "4830.03 ± 0.08 N/m"),       # 4 digits: not grouped
    (123456.0, 960.0, "", "123 000 ± 1000"),                 # 960 rounds up a decade
    (-3.24, 0.96, "", "-3 ± 1"),
    (12.3, 0.0, "Hz", "12.30 Hz"),                           # no spread: 4 digits
    (5.0, math.inf, "N/m", "5.000 ± ? N/m"),                 # undetermined
    (None, 1.0, "Hz", "-"),
    (math.nan, 1.0, "Hz", "-"),
])
def test_format_uncertain(value, std, unit, text):
    assert format_uncertain(value, std, unit) == text


def test_the_rounding_keeps_one_significant_digit_of_the_std():
    for std in (0.012, 0.15, 1.9, 24.0, 350.0):
        text = format_uncertain(1000.0 + std, std)
        shown = text.split(" ± ")[1].replace(" ", "")
        digits = shown.replace(".", "").lstrip("0").rstrip("0") or "0"
        assert len(digits) == 1, text
        assert float(shown) == pytest.approx(std, rel=0.5)


def test_format_value():
    assert format_value(34, "Hz", decimals=2) == "34.00 Hz"      # not "34"
    assert format_value(0.23864) == "0.2386"
    assert format_value(35000.0, "N/m") == "35 000 N/m"
    assert format_value(True) == "-" and format_value(None) == "-"


def test_units_and_plurals():
    assert [parameter_unit(n) for n in ("support.c_x", "support.3.b_z", "rod.c", "hopper.m",
                                        "hopper.J_xx", "mystery")] == \
        ["N/m", "N s/m", "N/m", "kg", "kg m^2", ""]
    assert plural(1, "mode") == "1 mode" and plural(2, "mode") == "2 modes"
