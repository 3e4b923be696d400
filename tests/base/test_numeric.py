"""The one RMS every layer uses, and values printed to the digits their standard error supports."""

import math

import numpy as np
import pytest

from harvib.base.errors import HarvibError
from harvib.base.numeric import format_se, format_with_se, rms


def test_rms_of_a_whole_period_sine_is_amplitude_over_root_two():
    t = np.arange(1000) / 1000.0
    assert rms(3.0 * np.sin(2 * np.pi * 5 * t)) == pytest.approx(3.0 / np.sqrt(2), rel=1e-12)


def test_rms_along_an_axis_and_empty_input():
    x = np.array([[3.0, 4.0], [0.0, 0.0]])
    np.testing.assert_allclose(rms(x, axis=1), [np.sqrt(12.5), 0.0])
    with pytest.raises(HarvibError, match="empty"):
        rms([])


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
