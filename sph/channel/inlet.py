"""Pressure inlet of the channel scene: a buffer of fluid upstream of the channel inlet
(x < 0) driven by a body force that integrates to the inlet pressure.

The buffer has the channel's cross-section and free-slip walls (no viscous drop in it);
its back face (x = x_back < 0) is a free surface at zero gauge pressure. Every step, with
U = Σ_buffer m v_x / Σ_buffer m and the column length x = (M_fluid − M_buf)/(ρ0 A) (at least
ds), the inlet pressure is the drive less what the liquid spends upstream of x = 0, where
the scene has no particles. Two inlets (``[channel] inlet``, the ``balance`` given):

* ``quasi-steady`` (the default): p_in = ΔP + p_c − ΔP_tube(U), the tube's lumped viscous
  drop (frontrheo.theory.pressure_drops, Q = w b U); the buffer starts moving at the lumped
  U(x0), so the run carries the channel column's inertia only;
* ``experiment``: the terms of frontrheo.inertia's balance that lie upstream of the channel,
  p_in = ΔP + p_c − K Uⁿ c_up − ½ρ E_up U|U| − ρ M_up dU/dt: the tubes' viscous drop with their
  end corrections and the channel's entrance correction (c_up = c_t* + c_ch ΔL_ch), the
  kinetic energy and entrance losses of the liquid drawn from rest into the tubes and from the
  port into the channel (E_up = E − K(∞)_ch: all of E but the channel's development, which the
  particles resolve), and the inertia of the tubes' referred columns and of the added masses
  (M_up = M(0)); the liquid starts at rest and the drive is applied at t = 0. The buffer is
  then a piston with the mass of what lies upstream, ρ M_up A, driven by the upstream drive
  less the force F the channel's liquid exerts on it: dU/dt = a_up = (drive − K Uⁿ c_up − ½ρ
  E_up U|U| + F/A)/(ρ M_up), F the sum of the SPH forces on the buffer's particles (of the
  step before: the pressure and viscous stress at x = 0, exactly as the particles feel them),
  so p_in = −F/A, the channel's pressure at x = 0. Not a closed form of the lumped model (a
  feedforward a(x, U) of frontrheo.inertia's acceleration would make the column follow the
  model's channel instead of its own: a difference δp between the two channels' drops would
  move the column's drive budget by (M_up/x) δp, sixteen times δp in the inertial case at x =
  1 mm);

Each buffer particle gets the acceleration

    a_in = p_in A / M_buf + a_ff     (A = b in 2D, per unit depth; b w in 3D; M_buf = Σ_buffer m),

so the total body force on the buffer is p_in A plus what moves the buffer's own mass: the
buffer's momentum balance gives p(x = 0) = p_in − (M_buf/A)(dU/dt − a_ff). The buffer is a
device, and its inertia is not the experiment's (a pressure reservoir has none): a_ff
supplies it (``feedforward``): the piston's a_up for the experiment's inlet (then the buffer's
momentum balance is the piston's, up to the change of F over a step); the quasi-steady
column's acceleration −c_ch U(x)²/(n (c_t + c_ch x)) at its current length, from the lumped
model's closed form, for the quasi-steady one (a residue of second order). A feedback on the
measured dU/dt instead makes the buffer ring where nothing damps it (no tube): in a
decelerating shear-thinning run, ±50 % swings of U and a flow 5–15 % faster than with the
feedforward. The walls exert no axial force on the buffer (free slip,
pressure normal to the walls), so nothing else enters. This replaces the thesis' reservoir
with a height-dependent body force (Eq. 5.2, f_h), which hid the imposed pressure: here ΔP in
the case file is the experiment's ΔP.

The buffer holds all the liquid the run will push into the channel (its length is the
filled length plus a margin), so it never runs dry and no particle is created. The
pressure at x = 0 is probed as the mean SPH pressure of the fluid particles within one
spacing of the inlet plane, and reported next to p_in in the diagnostics, with the drops
p_in leaves out (viscous, kinetic, inertia: they and p_in add up to the drive).

It all runs inside the step's kernel (sph.stages): the sums over the buffer in the channel's
survey loop, after the density loop; p_in and a_in from them on the device, in the closed
forms of sph.channel.lumped (``InletBalance``); the push in the finish loop, before each
particle's kick.
"""

import math

import taichi as ti


# state slots: 0 Σm (buffer), 1 Σ m v_x (buffer), 2 min x (fluid), 3 Σ p (probe), 4 n (probe),
# 5 U, 6 p_in, 7 a_in, 8 Σ p_in since the last read, 9 steps in it, 10 Σ probe means, 11 steps
# with a probe, 12 dry (the buffer had no mass), 13 viscous drop, 14 kinetic drop, 15 inertia
# drop, 16 column length x, 17 a_ff, 18 Σ m a_x of the buffer's particles (this step's SPH
# forces, summed in the push), 19 the same of the step before (F)
_SLOTS = 20


@ti.data_oriented
class PressureInlet:
    """Body-force pressure inlet on the fluid at x < 0 of ``fields``.

    drive : ΔP + p_c [Pa];  K, n : the fluid's power law (n = 1: K = η);  balance : the
    upstream terms (sph.channel.lumped.InletBalance; the quasi-steady inlet's has no mass
    and no kinetic energy);  area : A [m, or m² in 3D];  spacing : ds [m] (probe half-width,
    least column);  fluid_mass : M_fluid;  density : ρ0 [kg/m³];  feedforward : supply the
    buffer's inertia with the column's acceleration a_ff (module docstring)
    """

    def __init__(self, fields, drive: float, K: float, n: float, balance, area: float,
                 spacing: float, fluid_mass: float, density: float, feedforward: bool = True):
        self.f = fields
        self.drive = float(drive)
        self.K, self.n = float(K), float(n)
        self.experiment = bool(balance.experiment)
        self.c_up, self.c_ch = float(balance.c_up), float(balance.c_ch)
        self.mass_up, self.kinetic_up = float(balance.mass_up), float(balance.kinetic_up)
        self.area = float(area)
        self.spacing = float(spacing)
        self.fluid_mass = float(fluid_mass)
        self.density = float(density)
        self.per_length = float(density) * self.area
        self.feedforward = bool(feedforward)
        self.state = ti.field(float, _SLOTS)

    @ti.func
    def begin(self):
        for k in ti.static(range(5)):
            self.state[k] = 0.0
        self.state[2] = 1e300
        self.state[19] = self.state[18]
        self.state[18] = 0.0

    @ti.func
    def measure(self, i):
        """Fluid particle i's share of the buffer's sums and the probe (after the drift and the
        density loop)."""
        x = self.f.x[i][0]
        if x < 0.0:
            m = self.f.mass_of(i)
            self.state[0] += m
            self.state[1] += m * self.f.v[i][0]
        ti.atomic_min(self.state[2], x)
        if ti.abs(x) < self.spacing:
            self.state[3] += self.f.p[i]
            self.state[4] += 1.0

    @ti.func
    def resolve(self):
        """U, x, the upstream drops, p_in = drive − drops and a_in = p_in A/M_buf + a_ff from the sums."""
        mass = self.state[0]
        u = 0.0
        if mass > 0.0:
            u = self.state[1] / mass
        else:
            self.state[12] = 1.0
        x = ti.max((self.fluid_mass - mass) / self.per_length, self.spacing)
        viscous = self.c_up * self.K * ti.pow(ti.abs(u), self.n) * (1.0 if u >= 0.0 else -1.0)  # K Uⁿ c_up, signed
        kinetic, inertia, a_ff = 0.0, 0.0, 0.0
        if ti.static(self.experiment):  # the piston of the upstream mass
            kinetic = 0.5 * self.density * self.kinetic_up * u * ti.abs(u)
            a_ff = (self.drive - viscous - kinetic + self.state[19] / self.area) / (self.density * self.mass_up)
            inertia = self.density * self.mass_up * a_ff
        else:
            resistance = self.c_up + self.c_ch * x
            U = ti.pow(self.drive / (self.K * resistance), 1.0 / self.n)
            a_ff = -self.c_ch * U * U / (self.n * resistance)
        p_in = self.drive - viscous - kinetic - inertia
        a_in = 0.0
        if mass > 0.0:
            a_in = p_in * self.area / mass
            if ti.static(self.feedforward):
                a_in += a_ff
        self.state[5] = u
        self.state[6] = p_in
        self.state[7] = a_in
        self.state[8] += p_in
        self.state[9] += 1.0
        if self.state[4] > 0.0:
            self.state[10] += self.state[3] / self.state[4]
            self.state[11] += 1.0
        self.state[13], self.state[14], self.state[15] = viscous, kinetic, inertia
        self.state[16], self.state[17] = x, a_ff

    @ti.func
    def push(self, i, a):
        """a of fluid particle i with the inlet's a_in added where it is in the buffer (whose SPH
        forces m a_x it sums)."""
        if self.f.x[i][0] < 0.0:
            self.state[18] += self.f.mass_of(i) * a[0]
            a[0] += self.state[7]
        return a

    @ti.func
    def free_slip(self, i):
        """Free slip on the buffer walls: wall particle i's no-slip ghost velocity −β v̂
        (sph.walls, fixed walls) gets its axial component replaced by +v̂_x."""
        if self.f.x[i][0] < 0.0:
            self.f.v_seen[i][0] = -self.f.v_seen[i][0] / self.f.ghost_factor[i]

    @ti.func
    def buffer_mass(self):
        return self.state[0]

    @ti.func
    def dry(self):
        return self.state[12]

    def read(self) -> dict:
        """The inlet's state after the last step (U, p_in, the drops it leaves out, x, a_in,
        a_ff), and the means of p_in and of the probe since the last read (which restarts them)."""
        from ..fields import read_small

        s = read_small(self.state)
        self.state[8], self.state[9], self.state[10], self.state[11] = 0.0, 0.0, 0.0, 0.0
        return {"mass": s[0], "u": s[5], "x_back": s[2], "p_in": s[6], "a_in": s[7],
                "viscous": s[13], "kinetic": s[14], "inertia": s[15], "column": s[16], "a_ff": s[17],
                "p_probe": s[3] / s[4] if s[4] > 0 else math.nan,
                "p_in_mean": s[8] / s[9] if s[9] else math.nan,
                "p_probe_mean": s[10] / s[11] if s[11] else math.nan}
