"""Segmented velocity and the global fits on exact and noisy synthetic traces."""
import warnings

import numpy as np
import pytest

from frontrheo.duct import shipped_table
from frontrheo.fitting import (N_BOUNDS, fit_flow_curve, fit_front_exponent, fit_newtonian_front,
                               fit_power_law_front)
from frontrheo.inertia import Inertia, integrate
from frontrheo.kinematics import FrontTrace, Segments, crossing_time, segment_velocities
from frontrheo.theory import Channel, Tube, equivalent_tube_length, front_position, front_time, front_velocity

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


def test_front_fit_from_rest_at_the_inlet_has_errors():
    """A simulated front that sits at the inlet (x = 1e-17 m, not 0) before it moves: the
    fitted start must still get a finite-difference step, and the fit its standard errors."""
    t = np.linspace(0, 0.2, 300)
    moving = t >= 0.02
    x = np.full(t.size, 2e-17)
    x[moving] += front_position(t[moving] - 0.02, 500.0, 1.3e-3, 1.0, CH, TUBE)
    x[moving] += np.random.default_rng(0).normal(0.0, 1e-6, moving.sum())
    run_trace = FrontTrace(np.arange(t.size), t, x, np.zeros(t.size))  # a run.h5 gives no x_err
    for fit in (fit_newtonian_front(run_trace, 500.0, CH, TUBE), fit_power_law_front(run_trace, 500.0, CH, TUBE)):
        assert fit.failed is None
        assert np.isfinite(fit.stderr["x0"]) and fit.stderr["x0"] > 0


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


@pytest.mark.parametrize("n, tubes", [(0.4, ()), (0.6, ()), (0.8, ()), (0.6, (Tube(0.01, 250e-6),))])
def test_segment_mean_is_the_velocity_at_x_at_mean(n, tubes):
    """A power-law front's Δx/Δt over [x_lo, x_hi] is v(x*), exactly, and not v(x_mid)."""
    ch = Channel(300e-6, 1e-3)
    x_lo, x_hi = np.arange(1, 6) * 1e-3, np.arange(2, 7) * 1e-3
    t_lo, t_hi = (front_time(x, 500.0, 0.1, n, ch, tubes) for x in (x_lo, x_hi))
    seg = Segments(x_lo, x_hi, t_lo, t_hi, (x_hi - x_lo) / (t_hi - t_lo), np.zeros(5))
    x_star = seg.x_at_mean(n, equivalent_tube_length(ch, tubes, n))
    np.testing.assert_allclose(front_velocity(x_star, 500.0, 0.1, n, ch, tubes), seg.v, rtol=1e-12)
    assert np.all(x_star > seg.x_mid)
    midpoint_error = front_velocity(seg.x_mid, 500.0, 0.1, n, ch, tubes)[0] / seg.v[0] - 1
    if not tubes:  # over [1, 2] mm: 6.9 %, 2.0 %, 0.6 % at n = 0.4, 0.6, 0.8
        assert midpoint_error == pytest.approx({0.4: 0.069, 0.6: 0.020, 0.8: 0.006}[n], abs=1e-3)


def test_tracked_power_law_segments_follow_x_at_mean():
    ch, n = Channel(300e-6, 1e-3), 0.5
    t = np.linspace(0, front_time(7.2e-3, 500.0, 0.5, n, ch, x0=0.5e-3), 1500)
    seg = segment_velocities(trace(front_position(t, 500.0, 0.5, n, ch, x0=0.5e-3), t), 1e-3)
    at_mean = front_velocity(seg.x_at_mean(n), 500.0, 0.5, n, ch, ())
    np.testing.assert_allclose(seg.v, at_mean, rtol=2e-3)  # the crossing estimator's own bias
    assert np.max(np.abs(front_velocity(seg.x_mid, 500.0, 0.5, n, ch, ()) / seg.v - 1)) > 0.02


def test_x_at_mean_is_the_midpoint_for_a_newtonian_front():
    seg = segment_velocities(trace(*_newtonian()), 1e-3)
    assert np.array_equal(seg.x_at_mean(1.0, 0.3), seg.x_mid)
    np.testing.assert_allclose(seg.x_at_mean(1.0 - 1e-9, 0.01), seg.x_mid, rtol=1e-8)


def _newtonian():
    t = np.linspace(0, 0.25, 400)
    return front_position(t, 500.0, 1e-3, 1.0, CH, TUBE), t


def test_good_fits_are_not_failed():
    x, t = _newtonian()
    tr = trace(x, t, 1e-6)
    assert fit_newtonian_front(tr, 500.0, CH, TUBE).failed is None
    assert fit_power_law_front(tr, 500.0, CH, TUBE).failed is None
    t = np.linspace(0.01, 0.5, 150)
    assert fit_front_exponent(trace(front_position(t, 500.0, 1e-3, 1.0, CH), t, 1e-6), CH).failed is None
    g_a = np.geomspace(100, 2000, 6)
    fit = fit_flow_curve(g_a, 0.2 * g_a**0.5 * np.exp(np.random.default_rng(1).normal(0, 0.01, 6)), np.full(6, 0.01))
    assert fit.failed is None and fit.notes == ()
    assert fit.params["shear_rate_span"] == pytest.approx(20.0)


def test_fit_at_a_bound_is_failed():
    g_a = np.geomspace(100, 150, 5)
    fit = fit_flow_curve(g_a, 1e-6 * g_a**4.0, np.full(5, 0.01))  # wants n = 4 > 3
    assert fit.params["n"] == pytest.approx(3.0)
    assert "n = 3 is at its upper bound 3" in fit.failed
    ch = Channel(300e-6, 1e-3)
    t = np.linspace(0.01, 0.3, 150)
    steep = 2e-2 * t**0.85  # x ∝ t^m with m = n/(n+1): n = 5.7, beyond the fit's range
    fit = fit_power_law_front(trace(steep, t, 1e-7), 500.0, ch)
    assert fit.failed is not None and "n = 3" in fit.failed


def test_fit_with_undetermined_errors_is_failed():
    t = np.array([0.0, 0.05])  # two positions for η and x0: no degree of freedom for the errors
    fit = fit_newtonian_front(trace(front_position(t, 500.0, 1e-3, 1.0, CH, x0=1e-3), t, 1e-6), 500.0, CH)
    assert fit.params["eta"] == pytest.approx(1e-3, rel=1e-3)
    assert np.isnan(fit.stderr["eta"]) and fit.failed.startswith("undefined standard errors for η")


def test_short_flow_curve_says_its_K_is_extrapolated():
    n, K = 0.6, 0.1
    g_a = np.geomspace(300, 390, 5)  # ×1.3, as one recording gives
    tau = K * ((2 * n + 1) / (3 * n) * g_a) ** n
    fit = fit_flow_curve(g_a, tau * np.exp(np.random.default_rng(2).normal(0, 0.002, 5)), np.full(5, 0.002))
    assert fit.params["shear_rate_span"] == pytest.approx(1.3)
    assert len(fit.notes) == 1 and "extrapolation" in fit.notes[0] and "×1.30" in fit.notes[0]


def test_power_law_fit_bounds_lie_inside_the_duct_table():
    lo, hi = shipped_table().n_range
    assert lo <= N_BOUNDS[0] and N_BOUNDS[1] < hi


def test_front_position_of_a_far_out_trial_step_is_not_finite_rather_than_an_error():
    """A fit's trial (K, n) can put (drive/K)^(1/n) past the float range: x must come out
    infinite (a residual the fit steps back from), not raise OverflowError."""
    slice_ = Channel(300e-6, 1e-3, side_walls=False)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        x = front_position(np.array([0.0, 1e-3]), 515.8, 5.3e-78, 0.183, slice_, (Tube(0.02, 250e-6),))
    assert not np.isfinite(x[1])


def test_quasi_steady_power_law_fit_of_a_front_from_rest_fails_without_warnings():
    """An sph2d slice's exact front started from rest (the experiment's inlet) is no
    quasi-steady power-law front: the fit must come back failed, with no NumPy warning, and
    not settle on a trial step whose curve is infinite (K → 0, where a fixed penalty for the
    non-finite residuals was smaller than the exact trace's weighted residuals)."""
    slice_, tubes = Channel(300e-6, 1e-3, side_walls=False), (Tube(0.02, 250e-6),)
    t = np.linspace(0.0, 0.0144, 200)
    x = integrate(t, 515.8, 1e-3, 1.0, slice_, tubes, Inertia(998.0), 0.0, 0.0, 0.0)[0]
    front = FrontTrace(np.arange(t.size), t, x, np.zeros(t.size))  # exact, as a simulated trace
    eta = fit_newtonian_front(front, 515.8, slice_, tubes).params["eta"]  # as analyze starts it
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fit = fit_power_law_front(front, 515.8, slice_, tubes, K0=eta)
    assert fit.failed and np.all(np.isfinite(fit.curve()))


def test_minimise_steps_back_from_a_trial_step_out_of_the_models_domain():
    """Weighted residuals of an exact simulated trace reach 1e9: a trial step that leaves the
    model's domain (here ln k of k < 0) must cost more than the start, not a fixed 1e6 that
    made the fit accept the step and stop there, at k = −7.7."""
    import lmfit

    from frontrheo.fitting import minimise

    def residual(p):
        with np.errstate(invalid="ignore"):
            return np.full(3, 1e9 * (np.log(p["k"].value) - np.log(5.0)))

    params = lmfit.Parameters()
    params.add("k", value=20.0)  # the Gauss–Newton step from here lands at k = −7.7
    out = minimise(residual, params)
    assert out.params["k"].value == pytest.approx(5.0, rel=1e-9)


def test_a_front_fit_that_does_not_describe_the_trace_is_failed_not_reported():
    """A front held at an obstacle after 10 frames (a stalled tracker): R² ≈ 0.3 and residuals far
    beyond the positions' errors, so no η (a trace merely within its noise keeps its η: test_inertia)."""
    from frontrheo.analysis import analyze_trace, trace_summary
    from frontrheo.config import Setup

    t = np.arange(54) / 50.0
    x = np.sqrt(1.4e-3 ** 2 + 1.2e-5 * np.minimum(t, 0.18))
    rh = analyze_trace(trace(x, t, 1e-6), Setup(height=150e-6, width=1e-3, pressure=500.0, tubes=TUBE))
    fit = rh.fits["newtonian"]
    assert fit.r_squared < 0.9 and "does not describe the tracked x(t)" in fit.failed
    assert "eta_Pa_s" not in trace_summary(rh)
    assert any("newtonian" in n and "R² = " in n and "its values are not reported" in n for n in rh.notes)


def test_a_front_that_pinned_for_a_few_frames_is_warned_of_though_its_fit_looks_good():
    """A front held for 6 of 80 frames, then on its way again: R² > 0.99, yet the fit misses it by
    far more than the positions' errors, which a warning says; the same front unpinned gets none."""
    from frontrheo.analysis import MISFIT_WARNED, analyze_trace
    from frontrheo.config import Setup

    setup = Setup(height=150e-6, width=1e-3, pressure=500.0, tubes=TUBE, front_model="quasi-steady")
    t = np.arange(80) / 50.0
    held = np.where(t < 0.8, t, np.maximum(t - 6 / 50.0, 0.8))  # frames 40–45 at the same place
    for times, warned in ((t, False), (held, True)):
        x = front_position(times, 500.0, 0.01, 1.0, setup.channel, TUBE, 0.5e-3)
        rh = analyze_trace(trace(x, t, 1e-6), setup)
        assert rh.model_fit.r_squared > 0.99
        said = [n for n in rh.notes if "misses the tracked front by" in n]
        assert bool(said) == warned and (not said or float(said[0].split("by ")[1].split("×")[0]) > MISFIT_WARNED)
