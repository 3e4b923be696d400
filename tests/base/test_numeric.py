"""The one RMS every layer uses."""

import numpy as np
import pytest

from harvib.base.errors import HarvibError
from harvib.base.numeric import rms


def test_rms_of_a_whole_period_sine_is_amplitude_over_root_two():
    t = np.arange(1000) / 1000.0
    assert rms(3.0 * np.sin(2 * np.pi * 5 * t)) == pytest.approx(3.0 / np.sqrt(2), rel=1e-12)


def test_rms_along_an_axis_and_empty_input():
    x = np.array([[3.0, 4.0], [0.0, 0.0]])
    np.testing.assert_allclose(rms(x, axis=1), [np.sqrt(12.5), 0.0])
    with pytest.raises(HarvibError, match="empty"):
        rms([])
