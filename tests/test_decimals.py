"""What the summaries print for η: four decimals where they carry it, significant figures where
four decimals would print 0.0000 (an absurd setup's η of 3e-5 mPa·s) or a run of digits."""
import math

import pytest

from frontrheo.decimals import fixed


@pytest.mark.parametrize("value, text", [
    (0.99575026, "0.9958"), (0.0123, "0.0123"), (1234.5, "1234.5000"), (0.0, "0.0000"),
    (3e-5, "3e-05"), (0.009, "0.009"), (-4.2e-6, "-4.2e-06"), (2.5e7, "2.5e+07"),
    (math.nan, "nan"), (math.inf, "inf"),
])
def test_fixed_keeps_three_significant_figures(value, text):
    assert fixed(value) == text


def test_a_tiny_viscosity_is_not_printed_as_zero():
    assert float(fixed(2.7e-5)) == pytest.approx(2.7e-5)
