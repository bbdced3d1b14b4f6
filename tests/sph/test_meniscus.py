"""The channel front's resolved meniscus: the deficit-corrected surface pressure, the walls'
neutral wetting, the tension the particles carry, and what it does to the leading edge."""
import tomllib
from pathlib import Path

import h5py
import numpy as np
import pytest

from sph.case import CaseError, parse_case
from sph.surface_force import surface_rows
from sph.channel.surface_pressure import coverage_table

CASES = Path(__file__).resolve().parents[2] / "sph" / "cases" / "channel"


def _tiny(surface_force=None, spacing="30um", channel__pressure="300Pa", channel__tube=("6cm:250um",),
          **fluid):
    data = tomllib.loads((CASES / "water_300um.toml").read_text())
    data.update(spacing=spacing, end_position="0.8mm")
    data["channel"].update(length="1.2mm", tube=list(channel__tube), pressure=channel__pressure)
    data["fluid"].update(fluid)
    if surface_force is not None:
        data["solver"] = {"surface_force": surface_force}
    return parse_case(data, "tiny")


@pytest.mark.parametrize("dim", [2, 3])
def test_flat_surface_rows_coverage(dim):
    s, c = surface_rows(1.0, 1.8, dim)
    # the bulk row has the full lattice sum (the particle mass is set by it), the outer row least
    assert c[-1] == pytest.approx(1.0, abs=1e-12) and s[-1] == pytest.approx(0.0, abs=1e-12)
    assert np.all(np.diff(c) > -1e-12) and np.all(np.diff(s) < 1e-12)
    assert 0.65 < c[0] < 0.75 and s[0] > 0.6
    s_t, c_t = coverage_table(1.0, 1.8, dim)
    assert np.all(np.diff(s_t) > 0) and len(s_t) == len(np.unique(np.round(s, 12)))


def test_surface_force_key():
    assert _tiny().scene_params.meniscus_resolved  # the default where the case gives γ and θ
    assert not _tiny("none").scene_params.meniscus_resolved
    data = tomllib.loads((CASES / "water_300um.toml").read_text())
    del data["fluid"]["surface_tension"], data["fluid"]["contact_angle"]
    data["solver"] = {"surface_force": "csf"}
    with pytest.raises(CaseError, match="needs \\[fluid\\] surface_tension"):
        parse_case(data, "case")
    data["solver"] = {"surface_force": "pair"}
    with pytest.raises(CaseError, match="surface_force must be one of"):
        parse_case(data, "case")


def test_meniscus_tension_is_the_least_that_keeps_the_shape():
    """γ_p = min(γ, μ U_peak/Ca, μ²/(ρ0 ds Oh²), D b (ΔP + p_c)): water at 30 µm and a slower
    front at 15 µm by the capillary number, water at 15 µm by the particle Ohnesorge number,
    the shipped 30 Pa power law by its drive, a liquid of low tension carries its full γ."""
    from sph.case import load_case
    from sph.channel.scene import MENISCUS_CAPILLARY, MENISCUS_DRIVE, MENISCUS_OHNESORGE, Channel

    mu, rho = 1e-3, 998.0
    water = Channel.of_case(_tiny())
    assert water.meniscus_tension == pytest.approx(mu * water.u_peak / MENISCUS_CAPILLARY, rel=1e-12)
    fine = Channel.of_case(_tiny(spacing="15um", channel__pressure="500Pa", channel__tube=["2cm:250um"]))
    assert fine.meniscus_tension == pytest.approx(mu**2 / (rho * 15e-6 * MENISCUS_OHNESORGE**2), rel=1e-12)
    slow = Channel.of_case(_tiny(spacing="15um", channel__pressure="30Pa"))
    assert slow.meniscus_tension == pytest.approx(mu * slow.u_peak / MENISCUS_CAPILLARY, rel=1e-12)
    for scene in (water, fine, slow):
        assert scene.meniscus_tension < 0.0728
    power_law = Channel.of_case(load_case(CASES / "powerlaw_300um.toml"))
    assert power_law.meniscus_tension == pytest.approx(MENISCUS_DRIVE * 300e-6 * 30.0, rel=1e-9)
    weak = Channel.of_case(_tiny(surface_tension="1mN/m"))
    assert weak.meniscus_tension == pytest.approx(1e-3, rel=1e-12)
    assert Channel.of_case(_tiny("none")).meniscus_tension == 0.0


@pytest.fixture(scope="module")
def resolved():
    from sph.channel.simulation import ChannelSimulation

    sim = ChannelSimulation(_tiny())
    sim.solver.initialise()
    return sim


@pytest.mark.slow
def test_resting_flat_front_has_no_surface_pressure(resolved):
    """At t = 0 the front is a flat lattice face: its rows' deficit-corrected pressure is zero,
    where the plain Tait pressure of the outer row would be −0.91 B."""
    s = resolved.solver
    d = s.f.to_numpy("x", "p", "kind", "surface")
    b = resolved.case.geometry.height
    front = (d["kind"] == 0) & (d["x"][:, 0] > -3 * s.config.h) & (np.abs(d["x"][:, 1] - b / 2) < b / 2 - 2 * s.config.h)
    assert front.sum() >= 8 and d["surface"][front].max() > 0.6
    assert np.max(np.abs(d["p"][front])) < 1e-9 * s.eos.B


@pytest.mark.slow
def test_normals_square_to_the_walls_and_none_at_the_buffer_back(resolved):
    s = resolved.solver
    d = s.f.to_numpy("x", "kind")
    normal = np.empty((s.f.n, 2))
    normal[s.f.pid.to_numpy()] = s.csf.normal.to_numpy()
    fluid, x, y = d["kind"] == 0, d["x"][:, 0], d["x"][:, 1]
    b, ds = resolved.case.geometry.height, resolved.case.spacing
    has = fluid & (np.linalg.norm(normal, axis=1) > 0)
    wall_row = has & ((y < ds) | (b - y < ds))
    assert wall_row.sum() >= 2
    np.testing.assert_allclose(normal[wall_row, 1], 0.0, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(normal[wall_row], axis=1), 1.0, rtol=1e-12)
    back = fluid & (x < x[fluid].min() + 2 * ds)
    assert back.sum() > 0 and not np.any(has & back)
    assert np.all(normal[has & (x > -ds), 0] > 0.9)  # the flat front's normals point downstream


@pytest.mark.slow
def test_resolved_meniscus_keeps_the_leading_edge_near_the_column(tmp_path):
    """Without the surface force the free front is drawn out into a tongue whose lead over the
    column length grows with time; with it the lead stays a fraction of the channel height."""
    from sph.channel.simulation import run_channel

    leads = {}
    for mode in ("none", "csf"):
        out = tmp_path / f"{mode}.h5"
        run_channel(_tiny(mode), out, init=False)
        with h5py.File(out, "r") as f:
            leads[mode] = f["trace/x_edge_m"][()] - f["trace/x_volume_m"][()]
            if mode == "csf":
                assert f.attrs["meniscus_surface_tension_N_m"] < 0.0728
                assert f.attrs["meniscus_capillary_number"] <= 0.02 * (1 + 1e-12)
                assert f.attrs["detached_particles_max"] == 0
    b = 300e-6
    late = {m: v[len(v) // 2:] for m, v in leads.items()}
    assert late["csf"].max() < 0.5 * late["none"].max()
    assert late["csf"].max() < 0.2 * b
