"""Jittered droplet lattices (sph.scenes.droplet: jitter, seed): the drop that
pipelines/sph_surface_tension.py relaxes in several packings. Each particle moves by at most
jitter·ds along every axis, the same seed gives the same drop, another seed another one, and
the particle count (so the equivalent radius) is that of the lattice cut."""
import numpy as np
import pytest

from sph.case import CaseError, parse_case
from sph.materials import Fluid
from sph.scenes.droplet import Droplet, DropletParams

DS = 2e-5


def drop(dim, **keys):
    return Droplet(DropletParams(size=10 * DS, **keys), dim, DS,
                   Fluid(density=998.0, viscosity=1e-3, surface_tension=0.0728), 1.8).particles()


@pytest.mark.parametrize("dim", [2, 3])
def test_jitter_moves_each_particle_within_its_bound_and_follows_the_seed(dim):
    cut = drop(dim)
    a, b, c = drop(dim, jitter=0.1, seed=1), drop(dim, jitter=0.1, seed=1), drop(dim, jitter=0.1, seed=2)
    assert a.n == cut.n == c.n
    offset = (a.x - cut.x) / DS
    assert np.abs(offset).max() <= 0.1 and np.abs(offset).max() > 0.09
    assert abs(offset.mean()) < 0.01  # uniform about the lattice site
    np.testing.assert_array_equal(a.x, b.x)
    assert not np.allclose(a.x, c.x)


def test_bad_jitter_is_an_error():
    base = {"scene": "droplet", "dimension": 2, "spacing": DS, "end_time": 1e-4,
            "fluid": {"density": 998.0, "viscosity": 1e-3}, "output": {"snapshot_interval": 1e-4}}
    with pytest.raises(CaseError, match="jitter must be within"):
        parse_case({**base, "droplet": {"size": 4e-4, "jitter": 0.5}})
    with pytest.raises(CaseError, match="seed must be non-negative"):
        parse_case({**base, "droplet": {"size": 4e-4, "jitter": 0.1, "seed": -1}})
    with pytest.raises(CaseError, match="'seed' must be an integer"):
        parse_case({**base, "droplet": {"size": 4e-4, "seed": 1.5}})
