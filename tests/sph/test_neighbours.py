"""Cell-sorted neighbour lists against brute force, with and without periodic axes."""
import numpy as np
import pytest

from sph.fields import ParticleFields
from sph.neighbours import CellGrid
from sph.particles import ParticleType, make_particles


def _brute(x, support, length, periodic):
    r = x[:, None, :] - x[None, :, :]
    for a, p in enumerate(periodic):
        if p:
            r[..., a] -= length[a] * np.round(r[..., a] / length[a])
    d2 = np.sum(r**2, axis=-1)
    np.fill_diagonal(d2, np.inf)
    return [set(np.nonzero(row < support**2)[0]) for row in d2]


@pytest.mark.parametrize("dim, periodic", [(2, (False, False)), (2, (True, False)),
                                           (3, (False, False, False)), (3, (True, False, True))])
def test_lists_match_brute_force(dim, periodic):
    rng = np.random.default_rng(1)
    length = np.array([1.0, 0.8, 0.6][:dim])
    x = rng.uniform(0, 1, (600 if dim == 2 else 900, dim)) * length
    fields = ParticleFields(make_particles(x, ParticleType.FLUID, 1.0))
    support = 0.11
    grid = CellGrid(fields, [0.0] * dim, length, support, periodic, max_neighbours=200)
    grid.update()
    pid = fields.pid.to_numpy()
    counts = grid.n_neighbours.to_numpy()
    lists = grid.neighbours.to_numpy()
    expected = _brute(x, support, length, periodic)
    got = [set() for _ in range(len(x))]
    for k in range(len(x)):
        got[pid[k]] = {pid[j] for j in lists[k, :counts[k]]}
    assert got == expected
    # sorted by cell: the cell index is non-decreasing along memory
    cells = grid.cell_of.to_numpy()[grid.order.to_numpy()]
    assert np.all(np.diff(cells) >= 0)


def test_overflow_is_reported():
    x = np.random.default_rng(2).uniform(0, 0.05, (100, 2))
    fields = ParticleFields(make_particles(x, ParticleType.FLUID, 1.0))
    grid = CellGrid(fields, [0.0, 0.0], [1.0, 1.0], 0.2, (False, False), max_neighbours=10)
    with pytest.raises(OverflowError, match="neighbours"):
        grid.update()
