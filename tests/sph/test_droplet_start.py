"""A droplet started from an earlier run's last snapshot and set oscillating by a mode-2
velocity field (sph.scenes.droplet: start_from, mode2_velocity): the fluid takes the file's
positions, recentred; its velocity is the potential flow u = (V/R)(x, −y) (2D) or
(V/R)(−x/2, −y/2, z) (3D), divergence-free, with speed V at the poles; bad files are errors."""
import h5py
import numpy as np
import pytest

from sph.case import CaseError, parse_case
from sph.materials import Fluid
from sph.particles import ParticleType
from sph.scenes.droplet import Droplet, DropletParams

DS = 2e-5


def fake_run(path, x, dim=2, spacing=DS, scene="droplet"):
    """The parts of a run.h5 (sph.output) that a start reads: attributes, kinds, snapshots."""
    with h5py.File(path, "w") as f:
        f.attrs.update(scene=scene, dimension=dim, spacing_m=spacing)
        f["particles/kind"] = np.full(len(x), int(ParticleType.FLUID), np.int32)
        f["snapshots/000000/x_m"] = np.zeros_like(x, dtype=np.float32)
        f["snapshots/000001/x_m"] = x.astype(np.float32)
    return path


def scene(path, dim=2, velocity=0.0):
    return Droplet(DropletParams(size=4e-4, shape="ball", start_from=str(path), mode2_velocity=velocity),
                   dim, DS, Fluid(density=998.0, viscosity=1e-3, surface_tension=0.0728), 1.8)


@pytest.mark.parametrize("dim", [2, 3])
def test_start_takes_the_last_snapshot_recentred_with_the_mode2_flow(tmp_path, dim):
    rng = np.random.default_rng(1)
    x = rng.uniform(-1e-4, 1e-4, (400, dim)) + 3e-5
    s = scene(fake_run(tmp_path / "relaxed.h5", x, dim), dim, velocity=0.2)
    p = s.particles()
    centred = x.astype(np.float32).astype(float) - x.astype(np.float32).astype(float).mean(axis=0)
    np.testing.assert_allclose(p.x, centred, atol=1e-12)
    r = s.equivalent_radius(p.n)
    axes = np.array([1.0, -1.0] if dim == 2 else [-0.5, -0.5, 1.0])
    np.testing.assert_allclose(p.v, p.x * axes * 0.2 / r, rtol=1e-12)
    grad = np.linalg.lstsq(p.x, p.v, rcond=None)[0]  # v = x·G for the linear field
    assert abs(np.trace(grad)) < 1e-9 * np.abs(grad).max()  # ∇·u = 0
    pole = np.zeros(dim)
    pole[0 if dim == 2 else 2] = r
    assert np.isclose(np.dot(pole * axes * 0.2 / r, pole / r), 0.2)  # the normal speed at the pole is V


def test_bad_start_files_are_errors(tmp_path):
    x = np.zeros((10, 2))
    with pytest.raises(CaseError, match="no such file"):
        parse_case({"scene": "droplet", "dimension": 2, "spacing": DS, "end_time": 1e-4,
                    "fluid": {"density": 998.0, "viscosity": 1e-3}, "output": {"snapshot_interval": 1e-4},
                    "droplet": {"size": 4e-4, "start_from": str(tmp_path / "missing.h5")}})
    with pytest.raises(ValueError, match="not a 3D droplet run"):
        scene(fake_run(tmp_path / "a.h5", x, dim=2), dim=3).particles()
    with pytest.raises(ValueError, match="spacing"):
        scene(fake_run(tmp_path / "b.h5", x, spacing=1.5e-5)).particles()
    with pytest.raises(ValueError, match="not a 2D droplet run"):
        scene(fake_run(tmp_path / "c.h5", x, scene="channel")).particles()
    with pytest.raises(ValueError, match="size .* must be at least"):
        scene(fake_run(tmp_path / "e.h5", np.array([[0.0, 0.0], [1e-3, 0.0]]))).particles()
    (tmp_path / "d.h5").write_bytes(b"not hdf5")
    with pytest.raises(ValueError, match="cannot read"):
        scene(tmp_path / "d.h5").particles()
    with pytest.raises(ValueError, match="mode2_velocity, not mode2_amplitude"):
        DropletParams(size=4e-4, shape="ball", start_from=str(tmp_path / "a.h5"), mode2_amplitude=0.1)
