"""The fluid of a case (SI units)."""
import math
from dataclasses import asdict, dataclass
from typing import ClassVar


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

    #: each field's unit, for the run file's attribute names (ε's: J in 3D, J/m in 2D)
    UNITS: ClassVar[dict[str, str]] = {"density": "kg_m3", "viscosity": "Pa_s", "surface_tension": "N_m",
                                       "sound_speed": "m_per_s"}

    def attributes(self, dim: int) -> dict[str, float]:
        """The fluid as run.h5 attributes, ``fluid_<key>_<unit>`` (NaN where not given)."""
        units = {**self.UNITS, "epsilon": epsilon_unit(dim)}
        return {f"fluid_{k}_{units[k]}": math.nan if v is None else v for k, v in asdict(self).items()}

    @property
    def kinematic_viscosity(self) -> float:
        return self.viscosity / self.density


def epsilon_unit(dim: int) -> str:
    """The unit of the pair-potential depth ε in an attribute name: J, or J/m in 2D (per unit depth)."""
    return "J" if dim == 3 else "J_per_m"
