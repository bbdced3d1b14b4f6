"""Segmented velocity and the global fits on exact and noisy synthetic traces."""
import numpy as np
import pytest

from frontrheo.fitting import fit_flow_curve, fit_front_exponent, fit_newtonian_front, fit_power_law_front
from frontrheo.kinematics import FrontTrace, crossing_time, segment_velocities
from frontrheo.theory import Channel, Tube, front_position, front_time, front_velocity

CH = Channel(150e-6, 1e-3)
TUBE = (Tube(0.01, 125e-6),)


def trace(x, t, sigma=0.0, seed=0):
    rng = np.random.default_rng(seed)
    noisy = x + rng.normal(0.0, sigma, x.size) if sigma else x
    return FrontTrace(np.arange(x.size), t, noisy, np.full(x.size, max(sigma, 1e-9)))


def test_crossing_time_of_exact_trace():
    t = np.linspace(0, 0.2, 101)
    x = front_position(t, 500.0, 1e-3, 1.0, CH, TUBE)
    tc, err = crossing_time(trace(x, t), 2e-3, 0.1e-3)
    assert tc == pytest.approx(front_time(2e-3, 500.0, 1e-3, 1.0, CH, TUBE), rel=1e-4)
    assert err < 1e-4


def test_segment_velocities_equal_midpoint_velocity():
    t = np.linspace(0, 0.25, 400)
    x = front_position(t, 500.0, 1e-3, 1.0, CH, TUBE)
    seg = segment_velocities(trace(x, t), 1e-3)
    # x runs from 0 to 7.05 mm: the crossing at the inlet itself cannot be bracketed
    np.testing.assert_allclose(seg.x_lo, np.arange(1, 7) * 1e-3)
    np.testing.assert_allclose(seg.v, front_velocity(seg.x_mid, 500.0, 1e-3, 1.0, CH, TUBE), rtol=2e-4)


def test_segment_velocity_errors_are_honest():
    """The stated errors cover the scatter of noisy replicates (chi² per dof ≈ 1)."""
    t = np.linspace(0, 0.25, 200)
    x = front_position(t, 500.0, 1e-3, 1.0, CH, TUBE)
    z = []
    for seed in range(20):
        seg = segment_velocities(trace(x, t, 2e-6, seed), 1e-3)
        z.append((seg.v - front_velocity(seg.x_mid, 500.0, 1e-3, 1.0, CH, TUBE)) / seg.v_err)
    assert 0.5 < np.std(np.concatenate(z)) < 2.0


def test_newtonian_fit_recovers_viscosity_from_noisy_trace():
    t = np.linspace(0, 0.2, 150)
    x = front_position(t, 500.0, 1.3e-3, 1.0, CH, TUBE, x0=0.6e-3)
    fit = fit_newtonian_front(trace(x, t, 1e-6), 500.0, CH, TUBE)
    assert fit.params["eta"] == pytest.approx(1.3e-3, rel=2e-3)
    assert abs(fit.params["eta"] - 1.3e-3) < 4 * fit.stderr["eta"] + 1e-9
    assert fit.r_squared > 0.9999
    assert fit.mse == pytest.approx(1e-12, rel=0.4)  # the noise variance, m²


def test_power_law_front_fit_recovers_K_and_n_with_tube():
    ch = Channel(300e-6, 1e-3)
    tubes = (Tube(0.01, 250e-6),)
    t = np.linspace(0, 0.3, 200)
    x = front_position(t, 500.0, 0.1, 0.6, ch, tubes, x0=0.5e-3)
    fit = fit_power_law_front(trace(x, t, 1e-6), 500.0, ch, tubes)
    assert fit.params["n"] == pytest.approx(0.6, abs=0.01)
    assert fit.params["K"] == pytest.approx(0.1, rel=0.03)


def test_flow_curve_fit_on_power_law_data():
    n, K = 0.55, 0.2
    g_a = np.geomspace(100, 2000, 6)
    tau = K * ((2 * n + 1) / (3 * n) * g_a) ** n
    fit = fit_flow_curve(g_a, tau, np.full(6, 0.01), np.zeros(6))
    assert fit.params["n"] == pytest.approx(n, rel=1e-6)
    assert fit.params["K"] == pytest.approx(K, rel=1e-5)
    with pytest.raises(ValueError):
        fit_flow_curve(g_a[:2], tau[:2])


def test_front_exponent_gives_n_without_tube():
    ch = Channel(300e-6, 1e-3)
    t = np.linspace(0.01, 0.5, 150)
    x = front_position(t, 500.0, 0.1, 0.6, ch)
    fit = fit_front_exponent(trace(x, t), ch)
    assert fit.params["m"] == pytest.approx(0.6 / 1.6, abs=2e-3)
    assert fit.params["n"] == pytest.approx(0.6, abs=0.01)
    assert fit.params["tube_share"] == 0.0
