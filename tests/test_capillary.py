"""Capillary drive (docs/physics.md "Capillary drive"): filling by p_c alone, p_c against η,
an unknown p_c warned of, the capillary number."""
import math

import numpy as np
import pytest

from frontrheo.analysis import analyze_trace, trace_summary
from frontrheo.config import Setup
from frontrheo.kinematics import FrontTrace
from frontrheo.theory import Tube
from recordings import moving_front

CAPILLARY = Setup(height=150e-6, width=1e-3, surface_tension=0.0728, contact_angle=math.radians(30.0))


def _trace(setup: Setup, eta=1e-3, t_end=0.5, noise=1e-6):
    t = np.linspace(0.0, t_end, 200)
    x = moving_front(t, setup, eta)
    rng = np.random.default_rng(0)
    return FrontTrace(np.arange(len(t)), t, x + rng.normal(0, noise, len(t)), np.full(len(t), noise))


@pytest.mark.slow
def test_capillary_filling_gives_eta_from_gamma_and_theta():
    assert CAPILLARY.drive == pytest.approx(2 * 0.0728 * math.cos(math.radians(30)) * (1 / 150e-6 + 1 / 1e-3))
    rh = analyze_trace(_trace(CAPILLARY), CAPILLARY)
    assert rh.fits["newtonian"].params["eta"] == pytest.approx(1e-3, rel=1e-3)
    assert any(n.startswith("capillary filling") for n in rh.notes)
    assert any("cannot be separated" in n for n in rh.notes)
    s = trace_summary(rh)
    assert s["capillary_share"] == 1.0
    light = Setup(**{**CAPILLARY.__dict__, "density": 1.0})  # η ∝ γ where inertia is negligible
    terms = {t["input"]: t for t in trace_summary(analyze_trace(_trace(light), light))["uncertainty_budget"]["terms"]}
    assert terms["surface_tension"]["dlneta_dlnq"] == pytest.approx(1.0, rel=1e-3)


@pytest.mark.slow
def test_the_washburn_coefficient_is_that_of_the_front():
    """On Washburn's front, x² − x0² = f b² p_c t/(6η) (quasi-steady, no tube), the free
    exponent fit reports that coefficient."""
    t = np.linspace(0.0, 0.5, 200)
    washburn = CAPILLARY.channel.f * 150e-6**2 * CAPILLARY.drive / (6 * 1e-3)
    x = np.sqrt(0.5e-3**2 + washburn * t) + np.random.default_rng(0).normal(0, 1e-6, t.size)
    s = trace_summary(analyze_trace(FrontTrace(np.arange(t.size), t, x, np.full(t.size, 1e-6)), CAPILLARY))
    assert s["washburn_coefficient_m2_s"] == pytest.approx(washburn, rel=2e-3)


@pytest.mark.slow
def test_capillary_number_is_eta_u_over_gamma():
    rh = analyze_trace(_trace(CAPILLARY), CAPILLARY)
    curve = rh.fits["newtonian"].curve
    u_max = np.max(np.abs(np.gradient(curve(rh.trace.t), rh.trace.t)))
    assert rh.checks["capillary_number"] == pytest.approx(1e-3 * u_max / 0.0728, rel=1e-6)
    assert rh.checks["dynamic_contact_angle_deg"] > 30.0  # an advancing front: a larger angle


@pytest.mark.slow
@pytest.mark.parametrize("pressure, warned", [(500.0, True), (50e3, False)])
def test_an_unknown_capillary_pressure_is_warned_of_where_it_would_matter(pressure, warned):
    setup = Setup(height=150e-6, width=1e-3, pressure=pressure, tubes=(Tube(0.01, 125e-6),))
    rh = analyze_trace(_trace(setup, t_end=0.1 if warned else 0.002), setup)
    assert any(n.startswith("warning: no surface tension") for n in rh.notes) == warned


def test_an_inlet_pressure_of_zero_is_capillary_filling_as_no_pressure_is():
    t = np.linspace(0.0, 0.5, 200)
    washburn = CAPILLARY.channel.f * 150e-6**2 * CAPILLARY.drive / (6 * 1e-3)
    x = np.sqrt(0.5e-3**2 + washburn * t) + np.random.default_rng(0).normal(0, 1e-6, t.size)
    trace = FrontTrace(np.arange(t.size), t, x, np.full(t.size, 1e-6))
    out = []
    for pressure in (None, 0.0):
        setup = Setup(**{**CAPILLARY.__dict__, "pressure": pressure, "front_model": "quasi-steady", "fluid": "newtonian"})
        assert setup.capillary_filling
        rh = analyze_trace(trace, setup)
        assert sum(n.startswith("capillary filling: the drive is p_c") for n in rh.notes) == 1
        out.append(trace_summary(rh))
    assert out[1]["washburn_coefficient_m2_s"] == pytest.approx(washburn, rel=2e-3)
    assert out[1]["washburn_coefficient_m2_s"] == out[0]["washburn_coefficient_m2_s"]
    assert out[1]["eta_Pa_s"] == pytest.approx(out[0]["eta_Pa_s"], rel=1e-9)
    assert not Setup(**{**CAPILLARY.__dict__, "pressure": 100.0}).capillary_filling
