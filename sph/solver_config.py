"""What a solver run is set up with (sph.solver): the physical and numerical parameters of
:class:`SolverConfig`, and the neighbour lists' skin and width, which also size a run's
memory before any Taichi field exists (sph.resources)."""
import math
from dataclasses import dataclass

from .case_limits import DIFFUSION_NUMBER

#: Verlet-list skin, as a fraction of the kernel support (sph.neighbours)
SKIN = 0.1


@dataclass(frozen=True)
class SolverConfig:
    """Physical and numerical parameters of a run (SI units).

    spacing : particle spacing ds [m];  h = h_ratio · ds (thesis: 1.8), support 2h
    rho0, mu, c0 : reference density [kg/m³], dynamic viscosity [Pa·s], sound speed [m/s]
    epsilon : fluid–fluid pair-potential depth ε [J; J/m in 2D]; 0 switches it off
    sigma : pair-potential zero crossing σ [m] (see sph.pair_potential for the choice)
    surface_tension : γ [N/m] of the continuum surface force (sph.surface_force); 0: off
    csf_calibration : its (K, ℓ/ds) from sph.calibration.csf_constants
    gravity : body force per unit mass [m/s²], d components
    free_surface : clamp the EOS at p ≥ 0 (see sph.eos)
    lower, upper, periodic : the box of the neighbour grid, and which axes wrap
    region_lower, region_upper : the box the fluid must stay in (wall leak detection)
    cfl : acoustic Courant number C in Δt ≤ C h/c0
    diffusion_number : C_ν in the viscous limit Δt ≤ C_ν h²/ν (sph.integrator)
    gradient_correction : scale the pressure gradient by the lattice normalisation C of
        sph.viscosity.gradient_correction (exact for a linear pressure on the lattice)
    """

    dim: int
    spacing: float
    rho0: float
    mu: float
    c0: float
    gravity: tuple
    lower: tuple
    upper: tuple
    periodic: tuple
    region_lower: tuple
    region_upper: tuple
    epsilon: float = 0.0
    sigma: float = 0.0
    surface_tension: float = 0.0
    csf_calibration: tuple = (1.0, 0.0)
    free_surface: bool = False
    h_ratio: float = 1.8
    cfl: float = 0.25
    diffusion_number: float = DIFFUSION_NUMBER
    gradient_correction: bool = False

    @property
    def h(self) -> float:
        return self.h_ratio * self.spacing


def max_neighbours(h_ratio: float, dim: int) -> int:
    """Neighbour-list width: twice the lattice count within the support 2h (the list
    overflows only if the fluid is compressed to half its volume)."""
    reach = 2.0 * h_ratio
    volume = math.pi * reach**2 if dim == 2 else 4.0 / 3.0 * math.pi * reach**3
    return int(math.ceil(2.0 * volume)) + 8
