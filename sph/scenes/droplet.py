"""Free droplet (thesis §4.3.1 and §4.3.3): a square/cube relaxing to a circle/sphere under the
pair-potential cohesion, a circle/sphere released with a mode-2 shape perturbation, or a drop
taken from an earlier run (a relaxed one) and set oscillating by a mode-2 velocity field.

Keys ([droplet] table):
    shape = "box" | "ball"       square/cube of edge ``size``, or circle/sphere of diameter ``size``
    size = 1e-3                  [m]
    mode2_amplitude = 0.0        a in R(θ) = R0 (1 + a cos 2θ) (2D) or R0 (1 + a P2(cos θ)) (3D),
                                 θ measured from the x axis (2D) or the z axis (3D); "ball" only
    start_from = ""              a droplet run.h5 (path from the working directory): the fluid
                                 starts at its last snapshot's positions, recentred, at rest
                                 (``size`` then sets only the box and the velocity scale,
                                 and must reach as far as the drop does from its centre)
    mode2_velocity = 0.0         [m/s] V of the mode-2 potential flow given at t = 0, the surface
                                 velocity at the poles: u = (V/R)(x, −y) (2D) or
                                 (V/R)(−x/2, −y/2, z) (3D), R the equivalent radius; a
                                 deformation of amplitude a oscillating at ω needs V ≈ a R ω
    jitter = 0.0                 each lattice particle displaced by a uniform random offset in
                                 [−jitter, jitter]·ds along every axis (0 ≤ jitter < 0.5): the
                                 same drop relaxes into another packing for every ``seed``
    seed = 0                     the jitter's random seed

Diagnostics (one row per call):
    radius_m                equivalent radius R = (V/π)^½ or (3V/4π)^⅓ of the fluid volume N m/ρ0
    interior_pressure_Pa    mechanical pressure ⟨ρ_i Σ_j r_ij·F_ij / (2 d m_i)⟩ over particles
                            within R/2 of the centre of mass, F_ij every conservative pair force
                            (SPH pressure, pair potential, anti-clumping; sph.solver)
    interior_sph_pressure_Pa   ⟨p_i⟩ over the same particles (the EOS pressure alone: it carries
                            the bulk cohesion −P_coh as well as the Laplace pressure)
    surface_tension_N_per_m Laplace (thesis §4.2): γ = R ΔP (2D), γ = R ΔP / 2 (3D), ΔP the
                            interior pressure (the ambient pressure is zero): the mechanical
                            one under the pair potential, whose bulk cohesion the EOS pressure
                            carries; the EOS pressure under the CSF, which acts only in the
                            surface layer
    deformation             (I_xx − I_yy)/(I_xx + I_yy) (2D) or (I_zz − (I_xx+I_yy)/2)/tr I (3D),
                            I the second moment of mass about the centre; ∝ a for mode 2
"""
import math
from dataclasses import dataclass, replace
from typing import ClassVar
from functools import cached_property
from pathlib import Path

import numpy as np
import taichi as ti

from ..particles import ParticleType, lattice, make_particles
from .base import Domain, Scene, capillary_velocity


@dataclass(frozen=True)
class DropletParams:
    #: the unit of each dimensional key, for the run file's attribute names (sph.scenes.base.scene_attributes)
    UNITS: ClassVar[dict[str, str]] = {"size": "m", "mode2_velocity": "m_per_s"}

    size: float
    shape: str = "box"
    mode2_amplitude: float = 0.0
    start_from: str = ""
    mode2_velocity: float = 0.0
    jitter: float = 0.0
    seed: int = 0

    def __post_init__(self):
        if self.shape not in ("box", "ball"):
            raise ValueError(f"shape must be 'box' or 'ball', got {self.shape!r}")
        if not self.size > 0:
            raise ValueError("size must be positive")
        if self.mode2_amplitude and self.shape != "ball":
            raise ValueError("mode2_amplitude needs shape = 'ball'")
        if not -0.5 < self.mode2_amplitude < 0.5:
            raise ValueError("mode2_amplitude must be within (-0.5, 0.5)")
        if self.start_from and self.mode2_amplitude:
            raise ValueError("start_from takes the drop's shape from the file: give mode2_velocity, "
                             "not mode2_amplitude")
        if self.start_from and not Path(self.start_from).is_file():
            raise ValueError(f"start_from: no such file: {self.start_from}")
        if not 0.0 <= self.jitter < 0.5:
            raise ValueError("jitter must be within [0, 0.5) (a fraction of the spacing)")
        if self.jitter and self.start_from:
            raise ValueError("jitter displaces the lattice; a start_from drop has none")
        if self.seed < 0:
            raise ValueError("seed must be non-negative")


def mode2_radius(direction: np.ndarray, r0: float, a: float, dim: int) -> np.ndarray:
    """R(θ) of the perturbed ball along unit vectors ``direction``."""
    if dim == 2:
        cos2 = direction[:, 0] ** 2 - direction[:, 1] ** 2  # cos 2θ
        return r0 * (1.0 + a * cos2)
    c = direction[:, 2]
    return r0 * (1.0 + a * 0.5 * (3.0 * c**2 - 1.0))


class Droplet(Scene):
    name = "droplet"
    Params = DropletParams
    free_surface = True

    def particles(self):
        fluid = self._positions()
        v = self.params.mode2_velocity
        if not v:
            return fluid
        r = self.equivalent_radius(fluid.n)
        axes = [1.0, -1.0] if self.dim == 2 else [-0.5, -0.5, 1.0]
        return replace(fluid, v=fluid.x * (v / r) * np.asarray(axes))

    def _positions(self):
        p = self.params
        if p.start_from:
            return make_particles(self._relaxed.copy(), ParticleType.FLUID, self.mass)
        fluid = self._lattice_cut()
        if not p.jitter:
            return fluid
        offset = np.random.default_rng(p.seed).uniform(-p.jitter, p.jitter, fluid.x.shape)
        return replace(fluid, x=fluid.x + offset * self.spacing)

    def _lattice_cut(self):
        p, ds, d = self.params, self.spacing, self.dim
        half = 0.5 * p.size
        if p.shape == "box":
            return self.fluid_block([-half] * d, [half] * d)
        a = p.mode2_amplitude
        # volume-preserving to O(a²): ⟨cos² 2θ⟩ = 1/2 (2D), ⟨P2²⟩ = 1/5 (3D)
        r0 = half / math.sqrt(1 + a * a / 2) if d == 2 else half / (1 + 3 * a * a / 5) ** (1 / 3)
        reach = r0 * (1 + abs(a)) + ds
        x = lattice([-reach] * d, [reach] * d, ds)
        x -= x.mean(axis=0)  # centre the lattice on the origin
        r = np.linalg.norm(x, axis=1)
        direction = x / np.maximum(r, 1e-300)[:, None]
        keep = r <= mode2_radius(direction, r0, a, d)
        return make_particles(x[keep], ParticleType.FLUID, self.mass)

    @cached_property
    def _relaxed(self) -> np.ndarray:
        """The fluid positions of the ``start_from`` run's last snapshot, centred on the origin
        (read once: the solver, the calibration lookup and the run writer all ask)."""
        import h5py

        path = self.params.start_from
        try:
            with h5py.File(path, "r") as f:
                a = f.attrs
                if a.get("scene") != "droplet" or int(a["dimension"]) != self.dim:
                    raise ValueError(f"start_from: {path} is not a {self.dim}D droplet run")
                if not math.isclose(float(a["spacing_m"]), self.spacing, rel_tol=1e-9):
                    raise ValueError(f"start_from: {path} has spacing {float(a['spacing_m']):.4g} m, "
                                     f"this case {self.spacing:.4g} m")
                last = sorted(f["snapshots"])[-1]
                x = f["snapshots"][last]["x_m"][()].astype(float)
                x = x[f["particles/kind"][()] == ParticleType.FLUID]
        except (OSError, KeyError) as exc:
            raise ValueError(f"start_from: cannot read a droplet snapshot from {path} ({exc})") from None
        if not len(x):
            raise ValueError(f"start_from: {path} holds no fluid")
        x = x - x.mean(axis=0)
        reach = float(np.abs(x).max())
        if reach > self.params.size:
            raise ValueError(f"start_from: the drop of {path} reaches {reach:.4g} m from its centre; "
                             f"size ({self.params.size:.4g} m) must be at least that")
        return x

    def equivalent_radius(self, n_fluid: int) -> float:
        volume = n_fluid * self.mass / self.fluid.density
        return math.sqrt(volume / math.pi) if self.dim == 2 else (3 * volume / (4 * math.pi)) ** (1 / 3)

    def calibration_radius(self):
        return self.equivalent_radius(self._positions().n)

    def domain(self):
        reach = 2.0 * self.params.size
        lo, hi = (-reach,) * self.dim, (reach,) * self.dim
        return Domain(lo, hi, (False,) * self.dim, lo, hi)

    def reference_velocity(self, surface_tension):
        return max(capillary_velocity(surface_tension, self.fluid.density, 0.5 * self.params.size),
                   1e-6)

    def attach(self, solver):
        self.probe = DropletProbe(solver)
        self.radius = self.equivalent_radius(solver.n_fluid)

    def diagnostics(self, solver):
        centre, inertia = self.probe.moments()
        p_in, p_sph = self.probe.interior_pressure(centre, 0.5 * self.radius)
        laplace = p_in if solver.has_pair else p_sph
        trace = np.trace(inertia)
        if self.dim == 2:
            deformation = (inertia[0, 0] - inertia[1, 1]) / trace
            gamma = self.radius * laplace
        else:
            deformation = (inertia[2, 2] - 0.5 * (inertia[0, 0] + inertia[1, 1])) / trace
            gamma = 0.5 * self.radius * laplace
        return {"radius_m": self.radius, "interior_pressure_Pa": p_in, "interior_sph_pressure_Pa": p_sph,
                "surface_tension_N_per_m": gamma, "deformation": float(deformation)}


@ti.data_oriented
class DropletProbe:
    """Centre of mass, second moments and interior mechanical pressure of the fluid."""

    def __init__(self, solver):
        self.f = solver.f
        self.dim = solver.dim
        self.sums = ti.field(float, 1 + self.dim + self.dim * self.dim)
        self.interior = ti.field(float, 3)
        self.centre = ti.Vector.field(self.dim, float, ())

    @ti.kernel
    def _moments(self):
        for k in range(1 + self.dim + self.dim * self.dim):
            self.sums[k] = 0.0
        for i in range(self.f.n):
            if self.f.kind[i] == ParticleType.FLUID:
                m = self.f.mass[i]
                x = self.f.x[i]
                self.sums[0] += m
                for a in ti.static(range(self.dim)):
                    self.sums[1 + a] += m * x[a]
                    for b in ti.static(range(self.dim)):
                        self.sums[1 + self.dim + a * self.dim + b] += m * x[a] * x[b]

    def moments(self):
        """Centre of mass [m] and second moment about it [kg m², per metre in 2D]."""
        self._moments()
        s = self.sums.to_numpy()
        mass, first = s[0], s[1:1 + self.dim]
        centre = first / mass
        second = s[1 + self.dim:].reshape(self.dim, self.dim)
        return centre, second - mass * np.outer(centre, centre)

    @ti.kernel
    def _interior(self, radius: float):
        for k in range(3):
            self.interior[k] = 0.0
        for i in range(self.f.n):
            if self.f.kind[i] == ParticleType.FLUID:
                if (self.f.x[i] - self.centre[None]).norm() < radius:
                    self.interior[0] += self.f.rho[i] * self.f.virial[i] / (2.0 * self.dim * self.f.mass[i])
                    self.interior[1] += 1.0
                    self.interior[2] += self.f.p[i]

    def interior_pressure(self, centre, radius: float) -> float:
        """Mean mechanical pressure p + P_v [Pa] of the fluid within ``radius`` of ``centre``."""
        self.centre[None] = centre.tolist()
        self._interior(radius)
        total, count, p = self.interior.to_numpy()
        return (float(total / count), float(p / count)) if count else (float("nan"),) * 2
