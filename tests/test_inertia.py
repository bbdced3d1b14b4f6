"""Inertia and entrance losses in the front model (docs/physics.md "Inertia and entrance")."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from frontrheo.analysis import analyze_trace
from frontrheo.config import Setup
from frontrheo.inertia_check import check_inertia
from frontrheo.inertia import (Inertia, channel_entrance, drive_shares, integrate, lumped, reynolds,
                               slow_velocity, startup_time)
from frontrheo.kinematics import FrontTrace
from frontrheo.theory import Channel, Tube, aspect_factor, front_position

CH = Channel(300e-6, 1e-3)
TUBE = (Tube(0.01, 250e-6),)
#: the issue's inertial case: water, 300 µm × 1 mm, 500 Pa, a 1 cm × 250 µm tube
INERTIAL = Setup(height=300e-6, width=1e-3, pressure=500.0, tubes=TUBE, density=998.0)


def _full_ode(t, b, w, drive, eta, rho, L, r):
    """The balance of docs/physics.md written out here from its coefficients (not through
    frontrheo.inertia), integrated with RK45 from rest at the inlet at t = 0."""
    alpha = min(b, w) / max(b, w)
    f = aspect_factor(alpha)
    k_inf = 0.6796 + 1.2197 * alpha + 3.3089 * alpha**2 - 9.5921 * alpha**3 + 8.9089 * alpha**4 - 2.9959 * alpha**5
    c_t = 8 * w * b * (L + 3 * np.pi * r / 8) / (np.pi * r**4)
    c_ch = 12 / (b**2 * f)
    dl = 4 * b / (3 * np.pi)
    a_ratio = w * b / (np.pi * r**2)
    mass = (L + 7 * r / 6) * a_ratio + 7 * b / 12
    kin = 2.25 * a_ratio**2 + 1 + k_inf

    def rhs(_t, y):
        x, u = y
        return [u, (drive - eta * u * (c_t + c_ch * (x + dl)) - 0.5 * rho * kin * u * abs(u)) / (rho * (mass + x))]

    sol = solve_ivp(rhs, (0.0, t[-1]), [0.0, 0.0], t_eval=t, method="RK45", rtol=1e-10, atol=[1e-14, 1e-11])
    return sol.y[0]


def _trace(t, x, lo=0.5e-3, hi=4.5e-3, noise=1e-6, seed=0):
    keep = (x > lo) & (x < hi)
    rng = np.random.default_rng(seed)
    return FrontTrace(np.arange(keep.sum()), t[keep], x[keep] + rng.normal(0, noise, keep.sum()),
                      np.full(keep.sum(), noise))


@pytest.mark.parametrize("drive, K, n", [(500.0, 1e-3, 1.0), (300.0, 0.1, 0.6)])
def test_without_entrance_losses_it_tends_to_the_quasi_steady_front_as_the_density_vanishes(drive, K, n):
    t = np.linspace(0.0, 0.1, 60)
    qs = front_position(t, drive, K, n, CH, TUBE, 0.4e-3)
    error = [np.max(np.abs(integrate(t, drive, K, n, CH, TUBE, Inertia(rho, entrance=0.0), 0.0, 0.4e-3)[0] / qs - 1))
             for rho in (1.0, 0.1)]
    assert error[1] < 2e-5 and error[0] / error[1] == pytest.approx(10.0, rel=0.1)  # first order in ρ


def test_integration_is_the_balance_written_out():
    t = np.linspace(0.0, 0.03, 61)
    x, _ = integrate(t, 500.0, 1e-3, 1.0, CH, TUBE, Inertia(998.0), 0.0, 0.0, 0.0)
    assert x[1:] == pytest.approx(_full_ode(t, 300e-6, 1e-3, 500.0, 1e-3, 998.0, 0.01, 250e-6)[1:], rel=1e-6)


def test_shares_add_up_on_a_front_of_the_model():
    t = np.linspace(0.0, 0.03, 3000)
    x, u = integrate(t, 500.0, 1e-3, 1.0, CH, TUBE, Inertia(998.0), 0.0, 0.0, 0.0)
    s = drive_shares(x, u, np.gradient(u, t), 500.0, 1e-3, 1.0, CH, TUBE, Inertia(998.0))
    total = s.inertia + s.kinetic + s.ends + s.developed
    assert total[5:-5] == pytest.approx(1.0, abs=2e-4)
    assert s.inertia[10] > 0.5 and s.kinetic[-1] > 0.15  # the start accelerates; the kinetic energy stays


def test_a_front_on_its_slow_manifold_is_where_an_old_start_leads():
    coef = lumped(1.0, CH, TUBE, Inertia(998.0))
    t = np.linspace(0.0, 0.2, 4001)
    x, u = integrate(t, 500.0, 1e-3, 1.0, CH, TUBE, Inertia(998.0), 0.0, 0.0, 0.0)
    k = np.searchsorted(x, 15e-3)  # 25 start-up times later
    assert slow_velocity(float(x[k]), 500.0, 1e-3, 1.0, coef, 998.0) == pytest.approx(u[k], rel=1e-4)


def test_coefficients_and_numbers():
    assert channel_entrance(0.0) == pytest.approx(1.6796)  # between plates: Shah & London's 0.68 + 1
    assert channel_entrance(1.0) == pytest.approx(2.5291, abs=1e-4)
    assert startup_time(998.0, 1e-3, CH, TUBE) == pytest.approx(998.0 * 250e-6**2 / 8e-3)
    re_ch, (re_t,) = reynolds(0.2, 998.0, 1e-3, 1.0, CH, TUBE)
    assert re_ch == pytest.approx(998.0 * 0.2 * (2 * 300e-6 * 1e-3 / 1.3e-3) / 1e-3)
    assert re_t == pytest.approx(998.0 * 0.2 * 3e-7 / (np.pi * 250e-6**2) * 500e-6 / 1e-3)


@pytest.fixture(scope="module")
def inertial_case():
    t = np.arange(0.0, 0.04, 1 / 2000)
    return _trace(t, _full_ode(t, 300e-6, 1e-3, 500.0, 1e-3, 998.0, 0.01, 250e-6))


@pytest.mark.slow
def test_inertial_case_is_read_within_2_percent_where_quasi_steady_is_10_percent_off(inertial_case):
    rh = analyze_trace(inertial_case, INERTIAL)
    assert rh.fluid == "newtonian"
    assert rh.fits["newtonian"].params["eta"] == pytest.approx(1e-3, rel=0.02)
    assert rh.fits["newtonian_quasi_steady"].params["eta"] / 1e-3 - 1 > 0.10
    c = rh.checks
    assert c["inertia_modelled"] and c["quasi_steady_bias"] > 0.10 and c["inertia_entrance_share_mean"] > 0.05
    assert c["startup_time_s"] == pytest.approx(998.0 * 250e-6**2 / 8e-3, rel=0.05)
    assert 30 < c["reynolds_channel"] < 200 and c["reynolds_tube"] > c["reynolds_channel"]
    assert any(n.startswith("warning: inertia and entrance take") for n in rh.notes)


@pytest.mark.slow
def test_without_density_water_is_assumed_and_inertia_modelled(inertial_case):
    setup = Setup(height=300e-6, width=1e-3, pressure=500.0, tubes=TUBE)
    rh = analyze_trace(inertial_case, setup)
    assert rh.checks["inertia_modelled"] and rh.checks["density_kg_m3"] == pytest.approx(998.2, abs=0.1)
    assert rh.checks["density_source"].startswith("water's")
    assert rh.fits["newtonian"].params["eta"] == pytest.approx(1e-3, rel=0.02)


@pytest.mark.slow
def test_inertia_is_judged_on_the_power_law_where_the_newtonian_quasi_steady_fit_fails(monkeypatch):
    """Where the Newtonian quasi-steady fit fails (as on a real wetting front), the power law's
    decides on inertia: it is modelled, not left out with a note to pass the default again."""
    from dataclasses import replace

    import frontrheo.fitting as fitting

    plain = fitting.fit_newtonian_front

    def failing_without_inertia(*args, **kwargs):
        fit = plain(*args, **kwargs)
        with_inertia = kwargs.get("inertia") is not None or len(args) > 4
        return fit if with_inertia else replace(fit, failed="undefined standard errors (made to fail)")

    monkeypatch.setattr(fitting, "fit_newtonian_front", failing_without_inertia)
    setup = Setup(height=300e-6, width=1e-3, pressure=300.0, tubes=(Tube(0.02, 250e-6),), density=998.0)
    t = np.arange(0.0, 0.1, 2.5e-4)  # inertia and entrance take 9 % of the drive, the power law's fit holds
    rh = analyze_trace(_trace(t, _full_ode(t, 300e-6, 1e-3, 300.0, 1e-3, 998.0, 0.02, 250e-6)), setup)
    assert rh.checks["inertia_modelled"]
    assert rh.fits["newtonian"].params["eta"] == pytest.approx(1e-3, rel=0.02)
    assert not any("--front-model auto fits them" in n for n in rh.notes)


def test_the_quasi_steady_front_model_leaves_inertia_out(inertial_case):
    setup = Setup(height=300e-6, width=1e-3, pressure=500.0, tubes=TUBE, front_model="quasi-steady")
    rh = analyze_trace(inertial_case, setup)
    assert not rh.checks["inertia_modelled"] and "newtonian_quasi_steady" not in rh.fits
    assert rh.fits["newtonian"].params["eta"] / 1e-3 - 1 > 0.10  # the quasi-steady error, now reported
    assert any("not modelled" in n for n in rh.notes) and any("--front-model auto fits them" in n for n in rh.notes)
    # not an instruction to refit a video of sph's quasi-steady inlet, which is right as it is
    assert any("not in a video of an sph run with the quasi-steady inlet" in n for n in rh.notes)


@pytest.mark.slow
def test_the_estimate_that_decides_on_inertia_is_the_quasi_steady_error(inertial_case):
    """The first-order estimate from the shares along the quasi-steady fit, on which the
    analysis decides to model inertia, is within ×1.5 of that fit's actual error."""
    qs = analyze_trace(inertial_case, INERTIAL).fits["newtonian_quasi_steady"]
    estimate = check_inertia(INERTIAL, inertial_case.t, qs.curve, qs.params["eta"], 1.0, None).quasi_steady_bias
    actual = qs.params["eta"] / 1e-3 - 1
    assert actual / 1.5 < estimate < actual * 1.5


def test_a_slow_viscous_front_is_not_warned_of():
    setup = Setup(height=150e-6, width=1e-3, pressure=300.0, tubes=(Tube(0.05, 125e-6),), density=1260.0)
    t = np.linspace(0.0, 2.0, 150)
    x = front_position(t, 300.0, 1.0, 1.0, setup.channel, setup.tubes, 0.5e-3)  # glycerol-like, 1 Pa·s
    rh = analyze_trace(_trace(t, x, hi=1.0, noise=2e-6), setup)
    assert rh.checks["inertia_entrance_share_mean"] < 0.01
    assert not any(n.startswith("warning: inertia") for n in rh.notes)
    assert rh.fits["newtonian"].params["eta"] == pytest.approx(1.0, rel=0.01)  # end corrections: 0.2 %


def test_a_failed_quasi_steady_fit_beside_one_with_inertia_is_named_so(caplog):
    """A power-law fit with inertia is reported while the quasi-steady one that started it
    failed (a simulated front from rest): the warning must name the quasi-steady fit, or it
    reads as the failure of the fit the summary then reports."""
    from types import SimpleNamespace

    from frontrheo.analysis import _fit_notes

    fits = {"power_law": SimpleNamespace(name="power-law front (inertia and entrance)", failed=None, notes=()),
            "power_law_quasi_steady": SimpleNamespace(name="power-law front", failed="n at a bound", notes=())}
    with caplog.at_level("WARNING"):
        notes = _fit_notes(fits)
    assert notes == ["the power-law front (quasi-steady, beside the one with inertia) fit failed (n at a bound): "
                     "its values are not reported"]
    assert "quasi-steady, beside the one with inertia" in caplog.text
