"""Surface-tension calibration table: lookup, scaling with resolution, thesis comparison."""
import math

import pytest

from sph import calibration

TABLE = {"2": [{"radius_over_spacing": 10.0, "K": 3.0}, {"radius_over_spacing": 40.0, "K": 4.0}]}


def test_lookup_interpolates_in_log_radius_and_clamps():
    k, source = calibration.calibration_constant(2, 20.0, TABLE)
    assert k == pytest.approx(3.5) and "Laplace calibration" in source
    assert calibration.calibration_constant(2, 5.0, TABLE)[0] == 3.0
    assert calibration.calibration_constant(2, None, TABLE)[0] == 4.0
    k3, source3 = calibration.calibration_constant(3, 10.0, TABLE)
    assert k3 == pytest.approx(calibration.lattice_estimate(3)) and "no calibration" in source3


def test_epsilon_scales_with_spacing_to_the_dimension_minus_one():
    e1, k, _ = calibration.epsilon_for(0.0728, 2e-5, 2, radius=4e-4, table=TABLE)
    e2, _, _ = calibration.epsilon_for(0.0728, 1e-5, 2, radius=2e-4, table=TABLE)
    assert e1 == pytest.approx(0.0728 * 2e-5 / k) and e2 == pytest.approx(e1 / 2)
    assert calibration.surface_tension_for(e1, 2e-5, 2, radius=4e-4, table=TABLE) == pytest.approx(0.0728)


def test_thesis_epsilon():
    # Eq. 4.6 with the thesis' 2 µL cube of 8000 particles
    v = 2e-9
    eps = calibration.thesis_epsilon(v, v ** (1 / 3), 8000)
    assert eps == pytest.approx(1.5668e-9 * 101325 * v / (v ** (1 / 3) * 8000))
    assert math.isfinite(eps) and eps > 0


def test_csf_fit_recovers_the_inset_model():
    k, inset = 1.08, 0.7
    radii = [12.0, 20.0, 30.0]
    raw = [k * r / (r - inset) for r in radii]
    assert calibration.fit_csf(radii, raw) == pytest.approx((k, inset))


def test_csf_constants_lookup(tmp_path):
    path = tmp_path / "csf.json"
    path.write_text('{"2": {"1.8": {"K": 1.1, "inset_over_spacing": 0.5}}, "validated": false}')
    (k, inset), source = calibration.csf_constants(2, 1.8, path)
    assert (k, inset) == (1.1, 0.5) and "UNVALIDATED" in source
    (k3, inset3), source3 = calibration.csf_constants(3, 1.8, path)
    assert (k3, inset3) == (1.0, 0.0) and "uncalibrated" in source3
