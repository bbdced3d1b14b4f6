"""The microchannel filling scene: case keys, the lumped model, a tiny sph2d run (front, walls,
inlet probe), the power-law viscosity, the leading edge, and the render CLI."""
import math
import subprocess
import sys
import tomllib
from pathlib import Path

import h5py
import numpy as np
import pytest

from frontrheo.compare import analysis_setup
from frontrheo.runfile import read_run
from frontrheo.theory import Channel, Tube, capillary_pressure, front_position
from sph.channel import lumped
from sph.case import CaseError, parse_case
from sph.validation import channel_budget as budget

CASES = Path(__file__).resolve().parents[2] / "sph" / "cases" / "channel"


def _case(name="water_300um.toml", **top):
    data = tomllib.loads((CASES / name).read_text())
    for key, value in top.items():
        section, _, leaf = key.rpartition("__")
        (data[section] if section else data)[leaf] = value
    return data


# ---------------------------------------------------------------- case keys
@pytest.mark.parametrize("name", sorted(p.name for p in CASES.glob("*.toml")))
def test_example_cases_parse(name):
    case = parse_case(_case(name), name)
    assert case.model in ("sph2d", "sph3d") and case.geometry.height <= case.geometry.width
    attrs = case.attributes()
    assert attrs["case_height_m"] == case.geometry.height and attrs["model"] == case.model


@pytest.mark.parametrize("change, message", [
    (dict(model="sph4d"), "unknown model"),
    (dict(end_position=None), "end_time' or 'end_position"),
    (dict(channel__heigth="300um"), "unknown key 'heigth'"),
    (dict(channel__height="300"), "has no unit"),
    (dict(spacing="14um"), "not a whole number of spacings"),
    (dict(channel__height="2mm"), "exceeds width"),
    (dict(end_position="6mm"), "beyond the channel length"),
    (dict(channel__pressure="-1000Pa"), "would not enter"),
    (dict(fluid__K=0.1), "Newtonian fluid takes 'viscosity'"),
])
def test_bad_case_is_a_case_error(change, message):
    data = _case()
    for key, value in change.items():
        section, _, leaf = key.rpartition("__")
        target = data[section] if section else data
        if value is None:
            del target[leaf]
        else:
            target[leaf] = value
    with pytest.raises(CaseError, match=message):
        parse_case(data, "case")


@pytest.mark.parametrize("model, spacing, warned", [
    ("sph2d", "20um", True),      # 15 across the height: a row on the centre line
    ("sph2d", "18.75um", False),  # 16
    ("sph3d", "20um", False),     # 15 x 50: the width's mid-plane holds no row, the centre line none
    ("sph3d", "60um", True),      # 5 x 17 (a 1.02 mm channel)
])
def test_an_odd_particle_count_across_is_warned_of(caplog, model, spacing, warned):
    data = _case(model=model, spacing=spacing)
    if spacing == "60um":
        data["channel"]["width"] = "1.02mm"
    with caplog.at_level("WARNING", logger="sph.channel.case"):
        parse_case(data, "case")
    assert ("centre line" in caplog.text) is warned


@pytest.mark.parametrize("model, inlet, warned", [("lumped", "experiment", True), ("lumped", "quasi-steady", False),
                                                  ("sph2d", "experiment", False)])
def test_a_lumped_case_with_the_experiments_inlet_is_warned_of(caplog, model, inlet, warned):
    """The lumped model is the quasi-steady front whatever the inlet: a case that asks for the
    experiment's inlet must hear that it is not applied, not get that front unannounced."""
    with caplog.at_level("WARNING", logger="sph.channel.case"):
        parse_case(_case(model=model, channel__inlet=inlet), "case")
    assert ("applies to sph2d and sph3d only" in caplog.text) is warned


@pytest.mark.slow
def test_cli_bad_case_one_line_no_output(tmp_path):
    case = tmp_path / "bad.toml"
    case.write_text((CASES / "water_300um.toml").read_text().replace('height = "300um"', 'height = "301um"'))
    out = tmp_path / "run.h5"
    r = subprocess.run([sys.executable, "-m", "sph.cli", "run", str(case), "-o", str(out), "--quiet"],
                       capture_output=True, text=True)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and lines[0].startswith("error: ")
    assert "whole number of spacings" in lines[0] and not out.exists()


# ---------------------------------------------------------------- lumped
def test_lumped_model_is_the_theory(tmp_path):
    from sph.channel.simulation import run_channel

    case = parse_case(_case(model="lumped"), "case")
    out = tmp_path / "lumped.h5"
    run_channel(case, out)
    run = read_run(out)
    g, fl = case.geometry, case.fluid
    drive = g.pressure + capillary_pressure(fl.surface_tension, fl.contact_angle, g.channel)
    assert run.generator == "lumped" and run.x_m[-1] == pytest.approx(4e-3, rel=1e-9)
    np.testing.assert_allclose(run.x_m, front_position(run.t_s, drive, 1e-3, 1.0, g.channel, g.tubes), rtol=1e-12)
    assert run.extra["case_pressure_Pa"] == 300.0 and "case_toml" in run.extra
    # x² + 2 L_eq x = f b² drive t/(6η) (docs/physics.md) at the last sample
    b, f, x = g.height, g.channel.f, run.x_m[-1]
    l_eq = 8 * g.width * b * 0.02 / (math.pi * 250e-6**4) / (12 / (b**2 * f))
    assert x**2 + 2 * l_eq * x == pytest.approx(f * b**2 * drive * run.t_s[-1] / (6e-3), rel=1e-9)


def test_an_end_time_past_the_channels_end_stops_the_lumped_run_there(tmp_path, caplog):
    from sph.channel.simulation import run_channel

    data = _case(model="lumped", end_time="30ms", channel__length="2mm")
    del data["end_position"]
    out = tmp_path / "lumped.h5"
    with caplog.at_level("WARNING", logger="sph"):
        run_channel(parse_case(data, "case"), out)
    assert read_run(out).x_m[-1] == pytest.approx(2e-3, rel=1e-9)
    assert "reached the channel's end (2 mm)" in caplog.text and "before end_time = 30 ms" in caplog.text


def test_an_sph_run_without_end_position_stops_at_the_channels_end():
    """An end time that carries the lumped front past the channel's end (2 mm at 30 ms) sizes the
    buffer for the channel and stops the run there; an end time short of it can only run the
    buffer dry by outrunning the lumped front, and the error says so."""
    from sph.channel.scene import Channel

    data = _case(end_time="30ms", channel__length="2mm")
    del data["end_position"]
    scene = Channel.of_case(parse_case(data, "case"))
    assert scene.x_stop == scene.x_end == pytest.approx(2e-3, abs=15e-6)  # the length, whole spacings
    assert "where the run stops" in scene.dry_cause
    data["end_time"] = "5ms"
    scene = Channel.of_case(parse_case(data, "case"))
    assert scene.x_end < scene.x_stop == pytest.approx(2e-3, abs=15e-6)
    assert "where the lumped front is at end_time" in scene.dry_cause and "end_position" in scene.dry_cause
    scene = Channel.of_case(parse_case(_case(), "case"))  # end_position = 4 mm of 5 mm
    assert scene.x_stop == pytest.approx(4e-3)


@pytest.mark.slow
def test_tiny_run_with_an_end_time_past_the_channel_is_written_to_its_end(tmp_path, caplog):
    from sph.channel.simulation import run_channel

    data = _case(spacing="30um", end_time="0.5s", channel__length="0.6mm", channel__tube=["6cm:250um"])
    del data["end_position"]
    out = tmp_path / "end.h5"
    with caplog.at_level("WARNING", logger="sph"):
        summary = run_channel(parse_case(data, "case"), out, init=False)
    assert summary["end_reason"] == "channel_end" and "reached the channel's end" in caplog.text
    with h5py.File(out, "r") as f:
        assert f.attrs["completed"] and f.attrs["end_reason"] == "channel_end"
        assert f["trace/x_m"][-1] >= 0.6e-3 and f["trace/t_s"][-1] < 0.5


@pytest.mark.parametrize("n, tubes", [(1.0, (Tube(0.02, 250e-6),)), (0.6, ()), (0.6, (Tube(0.01, 250e-6),))])
def test_slice_lumped_is_the_channel_without_side_walls_of_compare(tmp_path, n, tubes):
    """sph2d is compared with f = 1: sph.channel.lumped(slice) and compare's analysis_setup agree."""
    from dataclasses import replace

    from frontrheo.runfile import lumped_run

    fluid = ({"model": "newtonian", "viscosity_Pa_s": 1e-3} if n == 1 else
             {"model": "power-law", "K_Pa_sn": 0.1, "n": n})
    fluid.update(surface_tension_N_m=0.07, contact_angle_deg=60.0)
    t = np.linspace(0, 0.05, 50)
    run = replace(lumped_run(t, 300e-6, 1e-3, 300.0, tubes, fluid), generator="sph-2d")
    s = analysis_setup(run)
    K = 1e-3 if n == 1 else 0.1
    drive = 300.0 + capillary_pressure(0.07, math.radians(60), Channel(300e-6, 1e-3))
    assert s.drive == pytest.approx(drive, rel=1e-12) and s.width == 1e-3 and s.tubes == tubes
    wide = front_position(t, s.drive, K, n, s.channel, s.tubes)
    np.testing.assert_allclose(wide, lumped.front(t, drive, K, n, Channel(300e-6, 1e-3), tubes, True), rtol=1e-12)
    # and the slice runs ahead of the real channel by its missing side-wall resistance
    assert lumped.front(t[-1], drive, K, n, Channel(300e-6, 1e-3), tubes, True) > \
        lumped.front(t[-1], drive, K, n, Channel(300e-6, 1e-3), tubes, False)


# ---------------------------------------------------------------- SPH
@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    from sph.channel.simulation import run_channel

    out = tmp_path_factory.mktemp("channel") / "tiny.h5"
    case = parse_case(_case(spacing="30um", end_position="0.8mm", channel__length="1.2mm",
                            channel__tube=["6cm:250um"]), "tiny")
    summary = run_channel(case, out, init=False)
    return out, case, summary


@pytest.mark.slow
def test_tiny_sph2d_front_advances_like_the_slice_lumped_curve(tiny_run):
    out, case, summary = tiny_run
    run = read_run(out)
    assert run.generator == "sph-2d" and summary["end_reason"] == "end_position"
    assert run.x_m[0] == pytest.approx(0.0, abs=1e-9) and run.x_m[-1] >= 0.8e-3
    assert len(run.t_s) == summary["steps"] + 1  # every step
    with h5py.File(out, "r") as f:
        xv = f["trace/x_volume_m"][()]
        assert f.attrs["completed"] and f.attrs["n_fluid"] > 0 and f.attrs["detached_particles_max"] == 0
        drive = f.attrs["drive_Pa"]
    g = case.geometry
    x_l = lumped.front(run.t_s, drive, 1e-3, 1.0, g.channel, g.tubes, True)
    # the volume front (column length) follows the slice's lumped curve
    assert np.max(np.abs(xv - x_l)) < 0.06 * x_l[-1]
    # the leading edge leads the column, by less than the channel height
    lead = run.x_m[len(xv) // 2:] - xv[len(xv) // 2:]
    assert np.all(lead > -0.5 * case.spacing) and np.all(lead < g.height)


@pytest.mark.slow
def test_tiny_sph2d_inlet_probe_sees_p_in(tiny_run):
    out, _, _ = tiny_run
    with h5py.File(out, "r") as f:
        d = {k: f["diagnostics"][k][()] for k in ("time_s", "inlet_pressure_mean_Pa", "inlet_probe_mean_Pa",
                                                   "tube_drop_Pa", "buffer_velocity_m_per_s")}
        drive = f.attrs["drive_Pa"]
    late = d["time_s"] > 0.5 * d["time_s"][-1]
    p_in, probe = d["inlet_pressure_mean_Pa"][late], d["inlet_probe_mean_Pa"][late]
    # p_in = ΔP + p_c − ΔP_tube(Q): the inlet balance holds exactly, the probe at x = 0 within 15 %
    np.testing.assert_allclose(p_in + d["tube_drop_Pa"][late], drive, rtol=0.02)
    assert np.mean(probe) == pytest.approx(np.mean(p_in), rel=0.15)
    # the tube takes 98 % of the drive here: p_in is the small difference of two large pressures,
    # positive up to the buffer velocity's noise (measured dips to −0.08 Pa of the 516)
    assert np.all(p_in > -1e-3 * drive) and np.mean(p_in) > 0 and np.all(d["buffer_velocity_m_per_s"] > 0)


def test_leading_edge_ignores_detached_droplets():
    import taichi as ti

    from sph.fields import ParticleFields
    from sph.channel.front import LeadingEdge
    from sph.particles import ParticleSet, ParticleType, lattice, make_particles

    ds = 1e-5
    bulk = make_particles(lattice((-5 * ds, 0), (40 * ds, 10 * ds), ds), ParticleType.FLUID, 1.0)
    drop = make_particles(np.array([[50.5 * ds, 5.5 * ds], [51.5 * ds, 5.5 * ds]]), ParticleType.FLUID, 1.0)
    wall = make_particles(np.array([[60.5 * ds, -0.5 * ds]]), ParticleType.WALL, 1.0)
    f = ParticleFields(ParticleSet.concatenate(bulk, drop, wall))
    edge = LeadingEdge(f, ds, 80 * ds, (10 * ds,))

    @ti.kernel
    def compute():  # as the channel's survey, finish loop and close call it (sph.channel.stages)
        for i in range(f.n):
            if f.kind[i] == ParticleType.FLUID:
                edge.count(i)
        edge.cut()
        for i in range(f.n):
            if f.kind[i] == ParticleType.FLUID:
                edge.reach(i)
        edge.finish()

    compute()
    out = edge.read()
    assert out["front"] == pytest.approx(40 * ds) and out["detached"] == 2
    assert out["contact_line"] == pytest.approx(40 * ds)


@pytest.mark.slow
def test_power_law_viscosity_on_a_shear_flow():
    from sph.particles import ParticleSet, ParticleType, lattice, make_particles
    from sph.solver import Solver, SolverConfig
    from sph.viscosity import PowerLaw

    ds, n_side, rate = 1e-5, 24, 200.0
    p = make_particles(lattice((0, 0), (n_side * ds, n_side * ds), ds), ParticleType.FLUID, 1.0)
    from sph.kernels import lattice_sum

    p = ParticleSet(p.x, np.stack([rate * p.x[:, 1], 0 * p.x[:, 1]], axis=1), p.kind,
                    np.full(p.n, 1000.0 / lattice_sum(ds, 1.8 * ds, 2)))
    box = (0.0, 0.0), (n_side * ds, n_side * ds)
    cfg = SolverConfig(dim=2, spacing=ds, rho0=1000.0, mu=1e-3, c0=1.0, gravity=(0.0, 0.0), lower=box[0],
                       upper=box[1], periodic=(False, False), region_lower=box[0], region_upper=box[1])
    s = Solver(p, cfg)
    K, n = 0.1, 0.6
    model = s.viscosity = PowerLaw(s.f, s.grid, s.kernel, K, n, 1.0, 1e4, ds)
    s.initialise()  # the state at t = 0: the shear rates of the velocities given
    x, g = s.f.x.to_numpy(), model.shear_rate.to_numpy()
    mu = s.f.nu.to_numpy() * s.f.rho.to_numpy()
    inner = np.all((x > 4 * ds) & (x < (n_side - 4) * ds), axis=1)
    np.testing.assert_allclose(g[inner], rate, rtol=5e-3)
    np.testing.assert_allclose(mu[inner], K * g[inner] ** (n - 1), rtol=1e-9)
    np.testing.assert_allclose(mu[inner], K * rate ** (n - 1), rtol=5e-3)
    assert model.viscosity(0.1) == pytest.approx(K * 1.0 ** (n - 1))  # clipped below at 1/s


# ---------------------------------------------------------------- render
@pytest.mark.slow
def test_render_cli_units_and_size(tmp_path):
    from sph.cli import main
    from sph.channel.simulation import run_channel

    run = tmp_path / "lumped.h5"
    run_channel(parse_case(_case(model="lumped", end_position="2mm"), "case"), run)
    video = tmp_path / "run.avi"
    assert main(["render", str(run), "-o", str(video), "--scale", "150px/mm", "--fps", "1000",
                 "--size", "640x480", "--inlet-offset", "0.2mm", "--quiet"]) == 0
    r = read_run(run)
    assert video.is_file() and r.rendering.px_per_m == pytest.approx(150e3) and r.rendering.fps == 1000
    assert r.rendering.inlet_offset_m == pytest.approx(2e-4)
    import cv2

    cap = cv2.VideoCapture(str(video))
    assert (cap.get(cv2.CAP_PROP_FRAME_WIDTH), cap.get(cv2.CAP_PROP_FRAME_HEIGHT)) == (640, 480)
    assert main(["render", str(run), "-o", str(video), "--size", "640", "--quiet"]) == 2
    assert main(["render", str(run), "-o", str(video), "--scale", "150", "--quiet"]) == 2


@pytest.mark.slow
def test_front_key_selects_the_trace(tmp_path):
    from sph.channel.simulation import run_channel

    case = parse_case(_case(spacing="30um", end_position="0.4mm", channel__length="1mm",
                            channel__tube=["6cm:250um"], output={"front": "volume"}), "case")
    out = tmp_path / "vol.h5"
    run_channel(case, out, init=False)
    with h5py.File(out, "r") as f:
        np.testing.assert_array_equal(f["trace/x_m"][()], f["trace/x_volume_m"][()])
        assert f.attrs["case_front"] == "volume" and "trace/x_edge_m" in f
    with pytest.raises(CaseError, match="front must be one of"):
        parse_case(_case(output={"front": "tip"}), "case")


@pytest.mark.parametrize("K, n, tubes", [(1e-3, 1.0, (Tube(0.02, 250e-6),)), (0.1, 0.6, ())])
def test_lumped_acceleration_is_u_du_dx(K, n, tubes):
    """The inlet's feedforward (sph.channel.inlet): dU/dt = U dU/dx of the quasi-steady column."""
    ch, x, h = Channel(300e-6, 1e-3), 1e-3, 1e-8
    u = lumped.velocity(x, 300.0, K, n, ch, tubes, True)
    du = np.diff(lumped.velocity(np.array([x - h, x + h]), 300.0, K, n, ch, tubes, True))[0]
    a = lumped.acceleration(x, 300.0, K, n, ch, tubes, True)
    assert a < 0
    assert a == pytest.approx(u * du / (2 * h), rel=1e-6)


@pytest.mark.slow
def test_the_drive_budget_of_a_tiny_run_closes(tiny_run):
    """sph.validation.channel_budget (pipelines/sph_channel_budget.py): the channel walls' shear stress, rebuilt from a snapshot,
    is the exact slit value for the flow rate, and the flow follows the lumped U(x). (The whole
    friction over p_in b is not checked here: with a tube, p_in is a few Pa of the 300 and
    swings with U from row to row.)"""
    out, case, _ = tiny_run
    run = budget.load_run(out)
    x, ratio = budget.flow_ratio(run)
    assert len(x) > 10 and np.mean(ratio) == pytest.approx(1.0, abs=0.1)
    front, u, per_bin, _ = budget.wall_stress(run, run["snapshots"][-1])
    assert front > 0.6e-3 and u > 0 and len(per_bin) == int(front / budget.BIN)
    assert np.median(per_bin) == pytest.approx(1.0, abs=0.2)


def test_zero_shear_viscosity_is_the_power_laws_plateau():
    """[fluid] zero_shear_viscosity: μ = min(η0, K γ̇ⁿ⁻¹), the low clip at (η0/K)^(1/(n−1)); not
    with shear_rate_min, nor for a fluid that does not thin."""
    from sph.channel.scene import Channel

    data = _case("powerlaw_300um.toml")
    del data["solver"]["shear_rate_min"]
    data["fluid"]["zero_shear_viscosity"] = "20mPa*s"
    case = parse_case(data, "case")
    rate = (0.02 / 0.1) ** (1 / (0.6 - 1))
    assert case.fluid.plateau_shear_rate == pytest.approx(rate, rel=1e-12)
    scene = Channel.of_case(case)
    assert scene.shear_rate_range[0] == pytest.approx(rate, rel=1e-12)
    assert scene.viscosity_max == pytest.approx(0.02, rel=1e-12)
    assert case.attributes()["case_fluid_zero_shear_viscosity_Pa_s"] == 0.02
    data["solver"]["shear_rate_min"] = "25/s"
    with pytest.raises(CaseError, match="give one"):
        parse_case(data, "case")
    water = _case()
    water["fluid"]["zero_shear_viscosity"] = "2mPa*s"
    with pytest.raises(CaseError, match="shear-thinning"):
        parse_case(water, "case")
