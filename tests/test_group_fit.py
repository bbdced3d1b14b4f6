"""Fits across pressures (docs/physics.md "Across pressures"): one fluid and channel at
several pressures share η (or K, n) and p_c."""
from dataclasses import replace

import numpy as np
import pytest

from frontrheo.config import Setup
from frontrheo.errors import SetupError
from frontrheo.group_fit import fit_pressure_series, undetermined
from frontrheo.kinematics import FrontTrace
from frontrheo.theory import Tube, front_position
from recordings import moving_front

TUBES = (Tube(0.01, 125e-6),)


def _series(K, n, p_c, pressures=(300.0, 400.0, 500.0), height=150e-6, tolerances=None, t_end=0.15,
            front_model="auto"):
    rng = np.random.default_rng(1)
    out = []
    for p in pressures:
        s = Setup(height=height, width=1e-3, pressure=p, tubes=TUBES, tolerances=tolerances or {},
                  front_model=front_model)
        t = np.linspace(0.0, t_end, 120)
        x = (moving_front(t, s, K, n, drive=p + p_c) if front_model == "auto" else
             front_position(t, p + p_c, K, n, s.channel, s.tubes, 0.5e-3))
        keep = x < 7e-3
        out.append((FrontTrace(np.arange(keep.sum()), t[keep], x[keep] + rng.normal(0, 2e-6, keep.sum()),
                               np.full(keep.sum(), 2e-6)), s))
    return out


@pytest.mark.slow
def test_a_pressure_series_separates_p_c_from_eta():
    g = fit_pressure_series(_series(1e-3, 1.0, 150.0, tolerances={"height": 2e-6}))
    assert g.failed is None
    assert g.params["eta"] == pytest.approx(1e-3, rel=2e-3) and g.params["p_c"] == pytest.approx(150.0, abs=2.0)
    assert abs(g.params["eta"] - 1e-3) < 3 * g.stderr["eta"] + 1e-7
    assert g.systematic["eta"] > g.stderr["eta"] > 0  # the height's ±2 µm dominates
    s = g.summary()
    assert s["eta_u_Pa_s"] == pytest.approx(np.hypot(s["eta_stderr_Pa_s"], s["eta_u_systematic_Pa_s"]))
    assert s["gamma_w_min_1_s"] < s["gamma_ref_1_s"] < s["gamma_w_max_1_s"]


@pytest.mark.slow
def test_a_power_law_series_gives_K_n_and_the_stress_at_a_reference_shear_rate():
    g = fit_pressure_series(_series(0.1, 0.6, 100.0, pressures=(200.0, 400.0, 800.0), height=300e-6, t_end=1.0),
                            fluid="power-law")
    assert g.params["K"] == pytest.approx(0.1, rel=0.02) and g.params["n"] == pytest.approx(0.6, abs=0.01)
    assert g.params["p_c"] == pytest.approx(100.0, abs=5.0)
    for name, truth in (("K", 0.1), ("n", 0.6), ("p_c", 100.0)):
        assert abs(g.params[name] - truth) < 3 * g.stderr[name]
    gamma = g.params["gamma_ref"]
    assert g.params["tau_ref"] == pytest.approx(0.1 * gamma**0.6, rel=0.005)
    assert g.stderr["tau_ref"] / g.params["tau_ref"] < g.stderr["K"] / g.params["K"]  # better determined than K


def test_a_series_needs_two_pressures_and_one_channel():
    with pytest.raises(SetupError, match="two or more different pressures"):
        fit_pressure_series(_series(1e-3, 1.0, 0.0, pressures=(500.0, 500.0)))
    mixed = _series(1e-3, 1.0, 0.0, pressures=(300.0,)) + _series(1e-3, 1.0, 0.0, pressures=(500.0,), height=300e-6)
    with pytest.raises(SetupError, match="share the channel"):
        fit_pressure_series(mixed)


def test_a_common_scale_error_moves_eta_and_each_recordings_own_moves_p_c():
    """In the quasi-steady model, where a common stretch of the scale scales the velocities
    and so η alone (the kinetic losses, ∝ U², would pass some of it to p_c)."""
    series = _series(1e-3, 1.0, 150.0, front_model="quasi-steady")
    common = fit_pressure_series(series, scale_u=0.005)
    own = fit_pressure_series(series, scale_u_each=[2e-4] * 3)
    assert common.systematic["eta"] / 1e-3 == pytest.approx(0.005 * 1.1, rel=0.3)  # η ∝ scale¹⁻² (tube-dominated)
    # p_c rests on the drives' differences: a common stretch of 0.5 % moves it less than 0.02 % of each's own
    assert common.systematic["p_c"] < 0.5 * own.systematic["p_c"] and own.systematic["p_c"] > own.stderr["p_c"]
    assert own.systematic["eta"] < 0.2 * common.systematic["eta"]


def test_a_series_whose_traces_do_not_determine_eta_and_p_c_is_reported_failed():
    """One trace labelled 300 and 500 Pa: no η and p_c make the same front at both drives."""
    (trace, setup), = _series(1e-3, 1.0, 0.0, pressures=(300.0,), front_model="quasi-steady")
    g = fit_pressure_series([(trace, setup), (trace, replace(setup, pressure=500.0))])
    assert g.failed is not None and "not determined" in g.failed and "p_c" in g.failed
    assert g.summary()["failed"] == g.failed


def test_undetermined_names_what_the_series_leaves_open():
    values = {"eta": 1e-3, "p_c": 100.0}
    assert undetermined(values, {"eta": 1e-5, "p_c": 5.0}, (300.0, 500.0)) is None
    assert "η = 0.001 ± 0.002 Pa·s" in undetermined(values, {"eta": 2e-3, "p_c": 5.0}, (300.0, 500.0))
    assert "smallest drive ΔP + p_c = 400 Pa" in undetermined(values, {"eta": 1e-5, "p_c": 500.0}, (300.0, 500.0))
    assert undetermined(values, {"eta": np.nan, "p_c": 5.0}, (300.0, 500.0)) is not None  # NaN: undetermined


def test_the_width_of_a_wall_read_scale_moves_the_series_as_it_moves_each_recordings_budget():
    """A scale read off the walls is w apart: moving w stretches x too (the budget's d ln η/d ln w ≈ −2, not the
    geometry's alone); the series' width term matches the single recordings' budgets."""
    from frontrheo.analysis import analyze_trace
    from frontrheo.uncertainty import budget
    from frontrheo.uncertainty_inputs import Video

    series = [(tr, replace(s, tolerances={"width": 1e-5}, fluid="newtonian"))
              for tr, s in _series(1e-3, 1.0, 0.0, pressures=(300.0, 500.0), front_model="quasi-steady")]
    video = Video(120e3, "channel walls", 500.0, "given", 0.0, wall_width_px=120.0)
    single = [budget(analyze_trace(tr, s), video).terms for tr, s in series]
    width = np.mean([next(t.contribution["eta"] for t in terms if t.key == "width") for terms in single]) / 1e-3
    walls = fit_pressure_series(series, capillary="given", origins=[0.0, 0.0], wall_scaled=[True, True])
    geometry = fit_pressure_series(series, capillary="given", origins=[0.0, 0.0])
    assert walls.systematic["eta"] / walls.params["eta"] == pytest.approx(width, rel=0.05)
    assert geometry.systematic["eta"] / geometry.params["eta"] < 0.6 * width  # the geometry alone: less than half


def test_the_temperature_and_its_coefficients_tolerance_enter_the_series_budget():
    tol = {"temperature": 0.5, "viscosity_tc": 0.01}
    series = [(tr, replace(s, temperature=295.15, viscosity_tc=-0.02, tolerances=tol))
              for tr, s in _series(1e-3, 1.0, 150.0, pressures=(300.0, 500.0), front_model="quasi-steady")]
    g = fit_pressure_series(series)
    assert g.systematic["eta"] == pytest.approx(g.params["eta"] * 0.5 * np.hypot(0.02, 0.01), rel=1e-9)
