"""The fluid of a case (SI units)."""
from dataclasses import dataclass


@dataclass(frozen=True)
class Fluid:
    """density ρ0 [kg/m³], dynamic viscosity μ [Pa·s]; surface tension γ [N/m] (turned into
    ε by the calibration of sph.calibration) or the pair-potential depth ε directly
    [J; J/m in 2D] — at most one of the two; sound_speed c0 [m/s] overrides the scene's
    10 × reference-velocity rule."""

    density: float
    viscosity: float
    surface_tension: float | None = None
    epsilon: float | None = None
    sound_speed: float | None = None

    @property
    def kinematic_viscosity(self) -> float:
        return self.viscosity / self.density
