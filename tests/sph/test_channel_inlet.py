"""The channel scene's experiment inlet (sph.channel.inlet, ``[channel] inlet = "experiment"``):
the slice's balance as frontrheo compare analyses it, and a tiny sph2d run from rest whose
drive budget closes with the tube's and the port's inertia and kinetic energy."""
import math

import h5py
import numpy as np
import pytest

from frontrheo.compare import analysis_setup
from frontrheo.runfile import read_run
from frontrheo.theory import Channel, Tube
from sph.case import parse_case
from sph.channel import lumped
from sph_cases import example_case


def _case(**overrides):
    return example_case("channel/water_300um.toml", **overrides)


def test_slice_inertia_of_compare_is_the_experiments_inlet(tmp_path):
    """A slice that carries inertia (front_model "inertia") is analysed with frontrheo.inertia's
    balance of the channel without side walls at the fluid's density: the tube's referred
    column and added mass and its kinetic energy at the real cross-section w b (docs/physics.md
    "Inertia and entrance"), the channel's entrance that of plates, as the inlet has them."""
    from dataclasses import replace

    from frontrheo.compare import theory_front
    from frontrheo.inertia import Inertia
    from frontrheo.inertia import lumped as balance
    from frontrheo.runfile import lumped_run

    tubes, b, w, rho = (Tube(0.01, 250e-6),), 300e-6, 1e-3, 998.0
    fluid = {"model": "newtonian", "viscosity_Pa_s": 1e-3, "density_kg_m3": rho}
    t = np.linspace(0, 0.03, 60)
    run = replace(lumped_run(t, b, w, 500.0, tubes, fluid), generator="sph-2d", front_model="inertia")
    s = analysis_setup(run)
    assert s.front_model == "auto" and s.density == rho and not s.side_walls
    coef = balance(1.0, s.channel, s.tubes, Inertia(s.density))
    area = w * b / (math.pi * 250e-6**2)  # the channel's over the tube's, at the real width
    assert coef.mass == pytest.approx(area * (0.01 + 7 / 6 * 250e-6) + 7 / 12 * b, rel=1e-12)
    assert coef.kinetic == pytest.approx(2.25 * area**2 + 1.6796, rel=1e-12)
    assert coef.c_ch == pytest.approx(12 / b**2, rel=1e-12)  # f = 1
    inlet = lumped.inlet_balance("experiment", 1.0, Channel(b, w), tubes, True, rho)
    assert inlet.mass_up == coef.mass
    assert inlet.kinetic_up == pytest.approx(2.25 * area**2 + 1.0, rel=1e-12)  # all but the development
    assert inlet.c_up == pytest.approx(coef.c_t + coef.c_ch * 4 * b / (3 * math.pi), rel=1e-12)
    x = lumped.inertial_front(t, 500.0, 1e-3, 1.0, Channel(b, w), tubes, True, rho)
    np.testing.assert_allclose(theory_front(run, s, t), x, rtol=1e-12)
    # from rest it lags the quasi-steady slice by more than a channel height at 30 ms
    assert lumped.front(t[-1], 500.0, 1e-3, 1.0, Channel(b, w), tubes, True) - x[-1] > b


@pytest.fixture(scope="module")
def tiny_experiment(tmp_path_factory):
    """The tiny run with the experiment's inlet: the tube's and port's inertia and kinetic
    energy in p_in, from rest (sph.channel.inlet)."""
    from sph.channel.simulation import run_channel

    out = tmp_path_factory.mktemp("channel") / "experiment.h5"
    case = parse_case(_case(spacing="30um", end_position="0.8mm", channel__length="1.2mm",
                            channel__tube=["6cm:250um"], channel__inlet="experiment"), "tiny")
    run_channel(case, out, init=False)
    return out, case


@pytest.mark.slow
def test_the_experiments_inlet_starts_from_rest_and_its_drive_budget_closes(tiny_experiment):
    out, case = tiny_experiment
    run = read_run(out)
    with h5py.File(out, "r") as f:
        d = {k: f["diagnostics"][k][()] for k in f["diagnostics"]}
        drive, xv = f.attrs["drive_Pa"], f["trace/x_volume_m"][()]
    g, rho = case.geometry, case.fluid.density
    # at rest until the drive is applied at t = 0, and run.h5 says the trace carries inertia
    assert run.front_model == "inertia" and run.t_s[0] == 0.0 and run.x_m[0] == pytest.approx(0.0, abs=1e-9)
    assert d["buffer_velocity_m_per_s"][0] == 0.0 and d["time_s"][0] == 0.0
    # the budget: p_in and the drops it leaves out add up to the drive, each term the balance's
    u = d["buffer_velocity_m_per_s"]
    spent = d["tube_drop_Pa"] + d["inlet_kinetic_drop_Pa"] + d["inlet_inertia_drop_Pa"]
    np.testing.assert_allclose(d["inlet_pressure_Pa"] + spent, drive, rtol=1e-12)
    up = lumped.inlet_balance("experiment", 1.0, g.channel, g.tubes, True, rho)
    np.testing.assert_allclose(d["tube_drop_Pa"], 1e-3 * up.c_up * u, rtol=1e-9)
    np.testing.assert_allclose(d["inlet_kinetic_drop_Pa"], 0.5 * rho * up.kinetic_up * u**2, rtol=1e-9)
    # the tube's inertia takes the whole drive at the start, and the piston's acceleration is the
    # buffer's: ∫ ρ M_up dU/dt dt = ρ M_up U
    assert d["inlet_inertia_drop_Pa"][0] == pytest.approx(drive, rel=1e-3)
    t = d["time_s"]
    impulse = np.concatenate([[0.0], np.cumsum(np.diff(t) * 0.5 * (d["inlet_inertia_drop_Pa"][1:]
                                                                    + d["inlet_inertia_drop_Pa"][:-1]))])
    np.testing.assert_allclose(impulse, rho * up.mass_up * u, atol=0.02 * rho * up.mass_up * u[-1])
    # p_in is the channel's pressure at x = 0: the probe's, late in the run, within 10 %
    late = t > 0.5 * t[-1]
    assert np.mean(d["inlet_probe_mean_Pa"][late]) == pytest.approx(np.mean(d["inlet_pressure_mean_Pa"][late]),
                                                                    rel=0.1)
    # the column follows frontrheo.inertia's balance from rest, not the quasi-steady front
    x_i = lumped.inertial_front(run.t_s, drive, 1e-3, 1.0, g.channel, g.tubes, True, rho)
    x_q = lumped.front(run.t_s, drive, 1e-3, 1.0, g.channel, g.tubes, True)
    assert np.max(np.abs(xv - x_i)) < 0.03 * x_i[-1] < np.max(np.abs(xv - x_q))
