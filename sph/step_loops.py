"""The loops of an SPH step (sph.solver: drift, density, CSF normals, wall BC, viscosity, the
scene's survey, forces, finish) each as a kernel of its own, to run and time one at a time
(pipelines/sph_channel_cost.py); a step runs them all in one launch."""
from collections.abc import Callable

import taichi as ti


def loop_kernels(solver) -> list[tuple[str, Callable[[], None]]]:
    """The loops of ``solver``'s step (sph.solver.Solver, initialised: they read the scene's
    stages) that its case has, named and in step order, each a kernel on the present state: the
    drift and the kicks of Δt = 0, which leave the particles where they are."""

    @ti.kernel
    def drift():
        solver.integrator.drift_loop(0.0)

    @ti.kernel
    def density():
        solver.density_loop()

    @ti.kernel
    def normals():
        solver.csf.smooth_loop(solver.stages)

    @ti.kernel
    def walls():
        solver.walls.apply_loop()

    @ti.kernel
    def viscosity():
        solver.viscosity.update_loop()

    @ti.kernel
    def survey():
        solver.stages.survey()

    @ti.kernel
    def forces():
        solver.force_loop(0.0, False)

    @ti.kernel
    def finish():
        solver.finish_loop(0.0)

    present = {"CSF normals": solver.has_csf, "walls": solver.f.has_walls,
               "viscosity": not solver.viscosity.per_density}
    loops = [("drift", drift), ("density", density), ("CSF normals", normals), ("walls", walls),
             ("viscosity", viscosity), ("survey", survey), ("forces", forces), ("finish", finish)]
    return [(name, kernel) for name, kernel in loops if present.get(name, True)]
