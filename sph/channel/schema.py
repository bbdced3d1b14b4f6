"""The channel case as parsed (sph.channel.case): its [channel], [fluid], [output] and
[solver] tables as frozen dataclasses in SI units, the flat run.h5 attributes they become
(:meth:`ChannelCase.attributes`), and what of them the SPH scene takes
(:class:`ChannelParams`, sph.channel.scene)."""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from frontrheo.theory import Channel, Tube

from ..case_limits import DIFFUSION_NUMBER

#: the run.h5 generator of each model (frontrheo.runfile)
GENERATORS = {"lumped": "lumped", "sph2d": "sph-2d", "sph3d": "sph-3d"}


@dataclass(frozen=True)
class ChannelGeometry:
    height: float
    width: float
    length: float
    pressure: float
    tubes: tuple[Tube, ...] = ()
    inlet: str = "quasi-steady"  # or "experiment" (sph.channel.inlet)

    @property
    def channel(self) -> Channel:
        return Channel(self.height, self.width)


@dataclass(frozen=True)
class ChannelFluid:
    """Newtonian (K = η, n = 1) or power law τ = K γ̇ⁿ; SI."""

    model: str
    K: float
    n: float
    density: float
    surface_tension: float | None = None
    contact_angle: float | None = None  # rad
    zero_shear_viscosity: float | None = None  # Pa·s: μ = min(η0, K γ̇ⁿ⁻¹)

    @property
    def plateau_shear_rate(self) -> float | None:
        """The shear rate (η0/K)^(1/(n−1)) [1/s] below which μ is the plateau η0 (None: none)."""
        if self.zero_shear_viscosity is None:
            return None
        return (self.zero_shear_viscosity / self.K) ** (1.0 / (self.n - 1.0))

    def contract(self) -> dict:
        """The run.h5 ``fluid`` object (frontrheo.runfile)."""
        d = ({"model": "newtonian", "viscosity_Pa_s": self.K} if self.model == "newtonian"
             else {"model": "power-law", "K_Pa_sn": self.K, "n": self.n})
        d["density_kg_m3"] = self.density
        if self.surface_tension is not None:
            d["surface_tension_N_m"] = self.surface_tension
            d["contact_angle_deg"] = math.degrees(self.contact_angle)
        return d


@dataclass(frozen=True)
class ChannelSolver:
    precision: str = "f64"
    cfl: float = 0.25
    h_ratio: float = 1.8
    diffusion_number: float = DIFFUSION_NUMBER
    sound_speed: float | None = None
    shear_rate_min: float | None = None
    shear_rate_max: float | None = None
    surface_force: str = "none"
    gradient_correction: bool = False


@dataclass(frozen=True)
class ChannelOutput:
    trace_interval: float = 0.0
    snapshot_interval: float | None = None
    front: str = "leading-edge"
    frame_rate: float | None = None  # fps of the particle frames (sph.output, sph.render)


@dataclass(frozen=True)
class ChannelParams:
    """The channel scene's parameters (sph.channel.scene.Channel.Params): the channel and its
    tubes, the liquid (its rheology, density and wetting), where the run starts and ends
    (start_position, end_position and end_time, SI, None where the case gives none), and the
    solver settings the scene's sound speed, viscosity clip and meniscus depend on."""

    geometry: ChannelGeometry
    fluid: ChannelFluid
    solver: ChannelSolver
    end_time: float | None = None
    end_position: float | None = None
    start_position: float | None = None

    @property
    def meniscus_resolved(self) -> bool:
        """Whether the particles carry a surface force that keeps the meniscus' shape
        (``surface_force = "csf"``); p_c joins the inlet pressure either way."""
        return self.solver.surface_force == "csf"


@dataclass(frozen=True)
class ChannelCase:
    model: str
    spacing: float | None
    end_time: float | None
    end_position: float | None
    geometry: ChannelGeometry
    fluid: ChannelFluid
    output: ChannelOutput
    solver: ChannelSolver
    text: str = ""
    scene: str = "channel"
    start_position: float | None = None

    @property
    def generator(self) -> str:
        return GENERATORS[self.model]

    @property
    def dimension(self) -> int:
        return 3 if self.model == "sph3d" else 2

    @property
    def scene_params(self) -> ChannelParams:
        """What the SPH scene (sph2d, sph3d) takes of the case."""
        return ChannelParams(self.geometry, self.fluid, self.solver, self.end_time, self.end_position,
                             self.start_position)

    def attributes(self) -> dict:
        """Every case parameter as flat run.h5 attributes (SI, units in the names)."""
        g, f, s, o = self.geometry, self.fluid, self.solver, self.output
        nan = math.nan
        return {
            "scene": "channel", "model": self.model,
            "case_spacing_m": self.spacing or nan, "case_end_time_s": self.end_time or nan,
            "case_end_position_m": self.end_position or nan,
            "case_start_position_m": nan if self.start_position is None else self.start_position,
            "case_height_m": g.height, "case_width_m": g.width, "case_length_m": g.length,
            "case_pressure_Pa": g.pressure, "case_inlet": g.inlet,
            "case_tube_length_m": [t.length for t in g.tubes] or [nan],
            "case_tube_radius_m": [t.radius for t in g.tubes] or [nan],
            "case_fluid_model": f.model, "case_fluid_K_Pa_sn": f.K, "case_fluid_n": f.n,
            "case_fluid_density_kg_m3": f.density,
            "case_fluid_surface_tension_N_m": nan if f.surface_tension is None else f.surface_tension,
            "case_fluid_contact_angle_deg": nan if f.contact_angle is None else math.degrees(f.contact_angle),
            "case_fluid_zero_shear_viscosity_Pa_s": nan if f.zero_shear_viscosity is None else f.zero_shear_viscosity,
            "case_trace_interval_s": o.trace_interval, "case_front": o.front,
            "case_snapshot_interval_s": nan if o.snapshot_interval is None else o.snapshot_interval,
            "case_frame_rate_fps": nan if o.frame_rate is None else o.frame_rate,
            **{f"case_solver_{k}": (nan if v is None else v) for k, v in asdict(s).items()},
        }
