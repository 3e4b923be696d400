"""harvib.base.numeric: values printed to the digits their standard error supports."""

import math

import pytest

from harvib.base.numeric import format_se, format_with_se


@pytest.mark.parametrize(("value", "se", "text"), [
    (15.362017, 0.00012, "15.36202"),  # SE 0.00012: two digits of the SE -> five decimals, not "15.36"
    (15.362017, 0.0031, "15.3620"),
    (15.362017, 0.031, "15.362"),
    (1234.5, 37.0, "1234"),
    (1234.5, 370.0, "1230"),
    (-0.70316, 0.0101, "-0.703"),
    (0.5, math.nan, "0.5"),  # no SE: four significant digits
    (15.362017, 0.0, "15.36"),
    (math.inf, 0.1, "n/a"),
])  # fmt: skip
def test_format_with_se(value, se, text):
    assert format_with_se(value, se) == text


def test_format_se():
    assert format_se(0.000123456) == "0.00012" and format_se(math.nan) == "n/a"
