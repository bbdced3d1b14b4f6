"""run.h5 contract: round trip, required keys, bad traces, the lumped generator."""
import json
from dataclasses import replace
import math

import h5py
import numpy as np
import pytest

from frontrheo.errors import RunFileError
from frontrheo.runfile import REQUIRED_ATTRS, Rendering, RunFile, lumped_run, read_run, write_run
from frontrheo.theory import Channel, Tube, aspect_factor

WATER = {"model": "newtonian", "viscosity_Pa_s": 1.0e-3, "density_kg_m3": 998.0,
         "surface_tension_N_m": 0.0728, "contact_angle_deg": 75.0}
TUBE = (Tube(0.01, 125e-6),)


@pytest.fixture
def run():
    return lumped_run(np.linspace(0.0, 0.1, 101), 150e-6, 1e-3, 500.0, TUBE, WATER)


def test_round_trip_keeps_every_field(tmp_path, run):
    rendered = RunFile(run.t_s, run.x_m, run.height_m, run.width_m, run.pressure_Pa, run.tube, run.fluid,
                       "sph-2d", "0.3", x_err_m=np.full(len(run.t_s), 1e-6), x0_m=1e-4, t0_s=0.002,
                       rendering=Rendering(fps=500.0, path="run.avi", t0_s=-0.02, inlet_offset_m=3e-4,
                                           px_per_m=1e5),
                       extra={"particle_spacing_m": 1e-5, "solver": {"c0": 10.0}}, front_model="inertia")
    back = read_run(write_run(tmp_path / "run.h5", rendered))
    np.testing.assert_array_equal(back.t_s, run.t_s)
    np.testing.assert_array_equal(back.x_m, run.x_m)
    np.testing.assert_array_equal(back.x_err_m, rendered.x_err_m)
    assert (back.height_m, back.width_m, back.pressure_Pa, back.tube) == (150e-6, 1e-3, 500.0, TUBE)
    assert back.fluid == WATER and (back.generator, back.version) == ("sph-2d", "0.3")
    assert (back.x0_m, back.t0_s, back.front_model) == (1e-4, 0.002, "inertia")
    assert back.rendering == Rendering(500.0, tmp_path / "run.avi", -0.02, 3e-4, 1e5)
    assert back.extra == {"particle_spacing_m": 1e-5, "solver": json.dumps({"c0": 10.0})}
    assert not list(tmp_path.glob(".*")), "no temporary file left behind"


def test_setup_and_trace(run):
    setup = run.setup()
    p_c = 2 * 0.0728 * math.cos(math.radians(75.0)) * (1 / 150e-6 + 1 / 1e-3)  # docs/physics.md
    assert setup.drive == pytest.approx(500.0 + p_c, rel=1e-12)
    assert (setup.height, setup.tubes, setup.fluid) == (150e-6, TUBE, "auto")
    trace = run.trace()
    assert len(trace) == 101 and np.all(trace.x_err == 0)
    assert run.K_n == (1.0e-3, 1.0)
    # a lumped run is quasi-steady; one that carries inertia is analysed with it, at its density
    assert (setup.front_model, setup.density) == ("quasi-steady", None)
    inertial = replace(run, front_model="inertia").setup()
    assert (inertial.front_model, inertial.density) == ("auto", 998.0)


def test_lumped_closed_form_is_physics_md_newtonian_front(run):
    """x(t) = [−A + sqrt(A² + 2 B (ΔP + p_c) t/(η b w))]/B with A = 8ΣL/(πr⁴), B = 12/(w b³ f)."""
    b, w, eta = 150e-6, 1e-3, 1e-3
    drive = run.setup().drive
    A = 8 * 0.01 / (math.pi * 125e-6**4)
    B = 12 / (w * b**3 * aspect_factor(b / w))
    x = (-A + np.sqrt(A**2 + 2 * B * drive * run.t_s / (eta * b * w))) / B
    np.testing.assert_allclose(run.x_m, x, rtol=1e-10, atol=1e-15)
    ode = lumped_run(run.t_s, b, w, 500.0, TUBE, WATER, method="ode")
    np.testing.assert_allclose(ode.x_m, x, rtol=1e-7, atol=1e-12)
    assert ode.generator == "lumped" and ode.extra["lumped_method"] == "ode"


def test_power_law_fluid_needs_K_and_n():
    with pytest.raises(RunFileError, match="K_Pa_sn"):
        lumped_run([0, 1], 3e-4, 1e-3, 500.0, (), {"model": "power-law", "n": 0.6})
    with pytest.raises(RunFileError, match="fluid model"):
        lumped_run([0, 1], 3e-4, 1e-3, 500.0, (), {"model": "bingham"})


@pytest.mark.parametrize("key", REQUIRED_ATTRS + ("/trace/t_s",))
def test_missing_key_is_named(tmp_path, run, key):
    path = write_run(tmp_path / "run.h5", run)
    with h5py.File(path, "a") as h5:
        if key.startswith("/"):
            del h5[key]
        else:
            del h5.attrs[key]
    with pytest.raises(RunFileError, match=f"missing {key}"):
        read_run(path)


def test_non_increasing_time_is_rejected(tmp_path, run):
    path = write_run(tmp_path / "run.h5", run)
    with h5py.File(path, "a") as h5:
        h5["trace/t_s"][5] = h5["trace/t_s"][4]
    with pytest.raises(RunFileError, match=r"not increasing: t\[5\]"):
        read_run(path)


def test_unreadable_and_malformed_files(tmp_path, run):
    (tmp_path / "junk.h5").write_bytes(b"not hdf5 at all")
    with pytest.raises(RunFileError, match="not a readable HDF5 file"):
        read_run(tmp_path / "junk.h5")
    with pytest.raises(RunFileError, match="no such run file"):
        read_run(tmp_path / "absent.h5")


@pytest.mark.parametrize("attribute, value, message", [
    ("tube", "[{length_m: 1}", "tube is not valid JSON"),
    ("video_path", "run.avi", "video_fps"),  # a video needs its frame rate
    ("height_m", -1.0, "height must be positive"),  # the channel geometry is checked
    ("front_model", "inertial", "front_model must be one of"),
])
def test_bad_attribute_is_rejected(tmp_path, run, attribute, value, message):
    path = write_run(tmp_path / "run.h5", run)
    with h5py.File(path, "a") as h5:
        h5.attrs[attribute] = value
    with pytest.raises(RunFileError, match=message):
        read_run(path)


def test_channel_aspect_ratio():
    assert Channel(150e-6, 1e-3).alpha == 0.15
    # a 2-D slice is the channel without side walls: the slit's flow, the same α
    slit = Channel(150e-6, 1e-3, side_walls=False)
    assert (slit.f, slit.flow_factor(0.6), slit.alpha) == (1.0, 1.0, 0.15)


@pytest.mark.parametrize("change, message", [
    (lambda x: x[::-1].copy(), "receding"), (lambda x: np.full_like(x, x[3]), "constant"),
    (lambda x: x - 0.5 * x.max(), "cannot be negative"),
    (lambda x: np.r_[0.0, np.abs(np.random.default_rng(1).normal(1e-3, 2e-4, x.size - 2)), 2e-3], "noise")])
def test_what_cannot_be_a_filling_is_refused(tmp_path, run, change, message):
    path = write_run(tmp_path / "run.h5", run)
    with h5py.File(path, "a") as h5:
        h5["trace/x_m"][...] = change(h5["trace/x_m"][()])
    with pytest.raises(RunFileError, match=message):
        read_run(path)


@pytest.mark.parametrize("fluid, message", [
    ({"model": "newtonian", "viscosity_Pa_s": 0.0}, "viscosity_Pa_s"),
    ({"model": "newtonian", "viscosity_Pa_s": -1e-3}, "viscosity_Pa_s"),
    ({"model": "power-law", "K_Pa_sn": 0.1, "n": 30.0}, "n = 30"),
    ({"model": "newtonian", "viscosity_Pa_s": "1e-3"}, "viscosity_Pa_s")])
def test_unphysical_fluids_are_refused(tmp_path, run, fluid, message):
    path = write_run(tmp_path / "run.h5", run)
    with h5py.File(path, "a") as h5:
        h5.attrs["fluid"] = json.dumps(fluid)
    with pytest.raises(RunFileError, match=message):
        read_run(path)


def test_degenerate_datasets_are_refused_before_they_are_read(tmp_path, run, monkeypatch):
    import frontrheo.runfile as runfile
    path = write_run(tmp_path / "run.h5", run)
    with h5py.File(path, "a") as h5:
        h5.create_dataset("video/frames", data=np.zeros(16, np.uint8))  # 1-D "frames"
        h5.attrs["video_fps"] = 500.0
    with pytest.raises(RunFileError, match="uint8 \\[frames, rows, cols\\]"):
        read_run(path)
    monkeypatch.setattr(runfile, "MAX_SAMPLES", 50)  # a huge declared trace, scaled down
    with pytest.raises(RunFileError, match="more than the 50"):
        read_run(write_run(tmp_path / "big.h5", run))
    monkeypatch.undo()
    with h5py.File(tmp_path / "text.h5", "w") as h5:
        runfile.write_contract(h5, run)
        del h5["trace/x_m"]
        h5["trace/x_m"] = np.array([b"a"] * len(run.t_s))
    with pytest.raises(RunFileError, match="array of numbers"):
        read_run(tmp_path / "text.h5")


def test_a_run_of_another_scene_is_named_as_such(tmp_path):
    """An sph run of a droplet or Poiseuille scene has no filling: sph render and compare say
    so, rather than list every key of the contract as missing."""
    path = tmp_path / "drop.h5"
    with h5py.File(path, "w") as h5:
        h5.attrs["scene"] = "droplet"
    with pytest.raises(RunFileError, match=r"drop.h5: a droplet run, not a channel filling: it has no front trace$"):
        read_run(path)
