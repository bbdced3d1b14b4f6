"""The channel scene's part of the step (sph.stages), so that a channel step is one launch:

* density loop: the bulk's tension (sph.channel.surface_pressure.BulkTension) and, with a resolved
  meniscus, the surface's deficit pressure (DeficitPressure);
* normal smoothing: the meniscus turned square to the walls (sph.channel.wetting);
* survey, one serial loop over the particles after the viscosity pass: each fluid particle's
  share of the inlet's sums (sph.channel.inlet) and of the front's slabs (sph.channel.front); each wall
  particle's free slip, in the buffer (sph.channel.inlet) and at the contact line of the step before
  (sph.channel.contact); then the front's cut and the inlet pressure;
* finish loop: the inlet's push and the wall guard (sph.channel.contact) added to each fluid
  particle's acceleration, and its share of the leading edge;
* close: the front and the contact line, and per step the record ``t, front, buffer mass,
  dry`` (:data:`FRONT`, :data:`BUFFER_MASS`: columns of sph.solver.Solver.records). A launch
  stops after the step whose front reaches ``x_stop``.

What acts on a particle acts in the order of a step made of one launch per stage: the same
results up to round-off.
"""
import math

import taichi as ti

from ..errors import SolverError
from ..particles import ParticleType
from ..stages import SceneStages

#: columns of a step's record (sph.solver.Solver.records; column 0 is t)
FRONT, BUFFER_MASS, DRY = 1, 2, 3


@ti.data_oriented
class ChannelStages(SceneStages):
    accelerates = True
    record_slots = 3

    def __init__(self, fields, grid, inlet, edge, guard, slip=None, wetting=None, deficit=None,
                 bulk_tension=None, x_stop: float = math.inf, dry_cause: str = ""):
        self.f = fields
        self.grid = grid
        self.inlet, self.edge, self.guard, self.slip = inlet, edge, guard, slip
        self.wetting, self.deficit, self.bulk_tension = wetting, deficit, bulk_tension
        # which are there (compile-time; Taichi's scope has no ``is``)
        self.has = {"slip": slip is not None, "wetting": wetting is not None,
                    "deficit": deficit is not None, "bulk_tension": bulk_tension is not None}
        self.x_stop = min(float(x_stop), 1e300)
        self.dry_cause = dry_cause  # why the buffer can run dry, for the error

    @ti.func
    def pressure(self, i, rho, s, p):
        if ti.static(self.has["bulk_tension"]):
            p = self.bulk_tension.pressure(rho, s, p)
        if ti.static(self.has["deficit"]):
            p = self.deficit.pressure(i, rho, s, p)
        return p

    @ti.func
    def normal(self, i, n):
        if ti.static(self.has["wetting"]):
            n = self.wetting.turn(i, n)
        return n

    @ti.func
    def survey(self):
        if self.f.stepping[None] > 0:  # a launch that stopped keeps the state of its last step
            self.inlet.begin()
            self.guard.begin()
            if ti.static(self.has["slip"]):
                self.slip.begin()
        contact_line = self.edge.contact_line()
        ti.loop_config(serialize=self.f.serial)
        for i in range(self.f.stepping[None]):
            if self.f.kind[i] == ParticleType.FLUID:
                self.inlet.measure(i)
                self.edge.count(i)
            elif self.grid.n_neighbours[i] > 0:  # the walls the fluid reads (sph.walls)
                self.inlet.free_slip(i)
                if ti.static(self.has["slip"]):
                    self.slip.apply(i, contact_line)
        if self.f.stepping[None] > 0:
            self.edge.cut()
            self.inlet.resolve()

    @ti.func
    def accelerate(self, i, a):
        a = self.guard.push(i, self.inlet.push(i, a))
        self.edge.reach(i)
        return a

    @ti.func
    def close(self, host: ti.template(), base):
        self.edge.finish()
        host[base] = self.edge.front()
        host[base + 1] = self.inlet.buffer_mass()
        host[base + 2] = self.inlet.dry()

    @ti.func
    def stop(self):
        return self.edge.front() >= self.x_stop or self.inlet.dry() > 0.0

    def check(self, record) -> None:
        if record[DRY] > 0:
            raise SolverError("the inlet buffer ran dry" + (f": {self.dry_cause}" if self.dry_cause else ""))
