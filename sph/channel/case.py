"""Case files of the microchannel filling scene (``scene = "channel"``), three fidelities.

    scene = "channel"
    model = "sph2d"              # lumped | sph2d | sph3d
    spacing = "15um"             # particle spacing ds (sph2d, sph3d)
    end_position = "4mm"         # stop when the front reaches this, or/and
    end_time = "80ms"            # stop at this time (at least one of the two)
    start_position = "0.2mm"     # optional: channel prefilled to x0, moving at the lumped U(x0)
                                 # (at rest with inlet = "experiment")
                                 # (default 0 with a tube; 15 % of the end without: U(0) = ∞)

    [channel]
    height = "300um"             # b
    width = "1mm"                # w
    length = "5mm"               # channel length (≥ end_position)
    pressure = "300Pa"           # ΔP: the experiment's inlet gauge pressure
    tube = ["2cm:250um"]         # inlet tube segments LENGTH:RADIUS ([] for none)
    inlet = "experiment"         # optional: the tube's and port's inertia and kinetic energy in the
                                 #   inlet pressure, the liquid at rest until the drive is applied at
                                 #   t = 0 (sph.channel.inlet); default "quasi-steady"

    [fluid]
    model = "newtonian"          # or "power-law"
    viscosity = "1mPa*s"         # Newtonian η   | power law: K = 0.1 (Pa·sⁿ, a number), n = 0.6
    zero_shear_viscosity = "20mPa*s"  # power law, n < 1, optional: the plateau η0 of μ = min(η0, K γ̇ⁿ⁻¹)
                                 #   (sets the low shear-rate clip of [solver] to (η0/K)^(1/(n−1)))
    density = 998.0              # ρ0 [kg/m³] (a number, or e.g. "998kg/m^3")
    surface_tension = "72.8mN/m" # γ and θ: the capillary pressure p_c = 2γ cos θ (1/b + 1/w)
    contact_angle = "30deg"      # (both or neither; optional)

    [output]                     # optional
    front = "leading-edge"       # what /trace/x_m holds: "leading-edge" (thesis) or "volume"
    trace_interval = "0s"        # between front samples in /trace (0: every step)
    snapshot_interval = "10ms"   # between particle snapshots (sph2d, sph3d)
    frame_rate = "2000fps"       # the fluid's positions at this rate, the frames `sph render` draws

    [solver]                     # optional (sph2d, sph3d)
    precision = "f64"            # f64 | f32
    cfl = 0.25                   # acoustic Courant number
    diffusion_number = 0.125     # C_ν in the viscous limit Δt ≤ C_ν h²/ν (default 0.25/9: sph.case_limits)
    h_ratio = 1.8                # h/ds
    gradient_correction = false  # the pressure gradient scaled by its lattice normalisation (sph.case)
    sound_speed = "3m/s"         # c0; default max(10 v_max, sqrt(100 p_max/ρ0)) from the lumped curve
    surface_force = "csf"        # the meniscus' shape: "csf" (default with γ and θ) keeps it with a
                                 #   surface force (sph.channel.scene); "none": a bare free surface
    shear_rate_min = "5/s"       # power law: μ = K γ̇ⁿ⁻¹ with γ̇ clipped to [min, max];
    shear_rate_max = "1e5/s"     #   defaults 0.05× and 100× the lumped γ̇_a range

Lengths, pressures, times, γ, θ and η take unit strings (frontrheo.units; bare numbers are
refused for them, as in frontrheo's setup files). Unknown and missing keys, wrong units and
impossible geometry raise :class:`~sph.errors.CaseError` with the file and the key. The parsed
case is a :class:`~sph.channel.schema.ChannelCase`.
"""
from __future__ import annotations

import logging
import math

from frontrheo.errors import FrontrheoError
from frontrheo.theory import Tube
from frontrheo.units import parse_quantity

from ..case_limits import (DIFFUSION_NUMBER_MAX, MAX_DENSITY, MAX_LENGTH, MAX_SOUND_SPEED,
                           MAX_SURFACE_TENSION, MAX_TIME, MAX_VISCOSITY, check_range)
from ..errors import CaseError
from .schema import ChannelCase, ChannelFluid, ChannelGeometry, ChannelOutput, ChannelSolver

log = logging.getLogger(__name__)

MODELS = ("lumped", "sph2d", "sph3d")
FRONTS = ("leading-edge", "volume")
INLETS = ("quasi-steady", "experiment")
SURFACE_FORCES = ("csf", "none")
#: bounds of the channel quantities beyond those of sph.case_limits (SI)
MAX_PRESSURE = 1e7  # Pa
MAX_TUBE_LENGTH = 100.0  # m
MAX_SHEAR_RATE = 1e9  # 1/s
MAX_FRAME_RATE = 1e6  # fps: a high-speed camera's


_TOP = {"scene", "model", "spacing", "end_time", "end_position", "start_position", "channel", "fluid",
        "output", "solver"}


def _q(table: dict, key: str, kind: str, where: str, required: bool = True):
    if key not in table:
        if required:
            raise CaseError(f"{where}: missing key {key!r}")
        return None
    try:
        return parse_quantity(table[key], kind)
    except (FrontrheoError, ValueError) as exc:
        raise CaseError(f"{where}: {key!r}: {exc}") from None


def _dimensioned(table: dict, key: str, kind: str, si_unit: str, where: str, required: bool = False):
    """A number (in ``si_unit``) or a quantity of ``kind`` (frontrheo.units' strict grammar:
    a number and a unit, never arithmetic)."""
    if key not in table:
        if required:
            raise CaseError(f"{where}: missing key {key!r}")
        return None
    v = table[key]
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return float(v)
    return _q(table, key, kind, where)


def _number(table: dict, key: str, where: str, required: bool = True):
    if key not in table:
        if required:
            raise CaseError(f"{where}: missing key {key!r}")
        return None
    v = table[key]
    if not isinstance(v, (int, float)) or isinstance(v, bool):
        raise CaseError(f"{where}: {key!r} must be a number, got {v!r}")
    return float(v)


def _table(data: dict, key: str, allowed: set, source: str, required: bool = True) -> dict:
    if key not in data:
        if required:
            raise CaseError(f"{source}: missing table [{key}]")
        return {}
    t = data[key]
    if not isinstance(t, dict):
        raise CaseError(f"{source}: [{key}] must be a table")
    unknown = sorted(set(t) - allowed)
    if unknown:
        raise CaseError(f"{source}: [{key}]: unknown key {unknown[0]!r} (expected one of: {', '.join(sorted(allowed))})")
    return t


def parse_channel_case(data: dict, source: str = "case", text: str = "") -> ChannelCase:
    """The channel case of the TOML ``data`` read from ``source``, its tables parsed and
    checked in the order of the file's documentation, then checked for feasibility."""
    unknown = sorted(set(data) - _TOP)
    if unknown:
        raise CaseError(f"{source}: unknown key {unknown[0]!r}")
    model, spacing, end_time, end_position = _run_keys(data, source)
    geometry = _geometry(data, source)
    fluid = _fluid(data, source)
    output = _output(data, source)
    solver = _solver(data, source, fluid)
    start = _q(data, "start_position", "length", source, required=False)
    case = ChannelCase(model, spacing, end_time, end_position, geometry, fluid, output, solver, text,
                       start_position=start)
    _check_feasible(case, source)
    return case


def _run_keys(data: dict, source: str) -> tuple:
    """The top-level keys: the model, the spacing and where the run ends."""
    model = data.get("model")
    if model is None:
        raise CaseError(f"{source}: missing key 'model' (one of: {', '.join(MODELS)})")
    if model not in MODELS:
        raise CaseError(f"{source}: unknown model {model!r} (one of: {', '.join(MODELS)})")
    spacing = _q(data, "spacing", "length", source, required=model != "lumped")
    end_time = _q(data, "end_time", "time", source, required=False)
    end_position = _q(data, "end_position", "length", source, required=False)
    if end_time is None and end_position is None:
        raise CaseError(f"{source}: missing key 'end_time' or 'end_position' (give at least one)")
    if spacing is not None:
        check_range(source, "spacing", spacing, 0.0, MAX_LENGTH, "m", above=True)
    if end_time is not None:
        check_range(source, "end_time", end_time, 0.0, MAX_TIME, "s", above=True)
    return model, spacing, end_time, end_position


def _geometry(data: dict, source: str) -> ChannelGeometry:
    """[channel]: the channel's cross-section and length, the pressure and the inlet tubes."""
    where = f"{source}: [channel]"
    ch = _table(data, "channel", {"height", "width", "length", "pressure", "tube", "inlet"}, source)
    tubes = _tubes(ch.get("tube", []), where)
    inlet = ch.get("inlet", "quasi-steady")
    if inlet not in INLETS:
        raise CaseError(f"{where}: inlet must be one of {', '.join(INLETS)}, got {inlet!r}")
    geometry = ChannelGeometry(_q(ch, "height", "length", where), _q(ch, "width", "length", where),
                               _q(ch, "length", "length", where), _q(ch, "pressure", "pressure", where), tubes,
                               inlet)
    for name in ("height", "width", "length"):
        check_range(where, name, getattr(geometry, name), 0.0, MAX_LENGTH, "m", above=True)
    check_range(where, "pressure", geometry.pressure, -MAX_PRESSURE, MAX_PRESSURE, "Pa")
    if geometry.height > geometry.width:
        raise CaseError(f"{where}: height {geometry.height:g} m exceeds width {geometry.width:g} m "
                        "(the channel lies flat: b ≤ w)")
    return geometry


def _tubes(tube_spec, where: str) -> tuple[Tube, ...]:
    """The inlet tubes of ``tube = ["LENGTH:RADIUS", ...]`` (one string: one tube)."""
    if isinstance(tube_spec, str):
        tube_spec = [tube_spec]
    if not isinstance(tube_spec, list):
        raise CaseError(f"{where}: tube must be a list of LENGTH:RADIUS strings, e.g. [\"2cm:250um\"], "
                        f"got {tube_spec!r}")
    tubes = []
    for spec in tube_spec:
        parts = spec.split(":") if isinstance(spec, str) else []
        if len(parts) != 2:
            raise CaseError(f"{where}: tube {spec!r} must be LENGTH:RADIUS, e.g. \"2cm:250um\"")
        try:
            tubes.append(Tube(parse_quantity(parts[0], "length"), parse_quantity(parts[1], "length")))
        except (FrontrheoError, ValueError) as exc:
            raise CaseError(f"{where}: tube {spec!r}: {exc}") from None
        check_range(where, f"tube {spec!r} length", tubes[-1].length, 0.0, MAX_TUBE_LENGTH, "m")
        check_range(where, f"tube {spec!r} radius", tubes[-1].radius, 0.0, MAX_LENGTH, "m", above=True)
    return tuple(tubes)


def _fluid(data: dict, source: str) -> ChannelFluid:
    """[fluid]: the rheology (Newtonian η or power law K, n, with its optional plateau η0),
    the density and the optional wetting pair γ, θ."""
    where = f"{source}: [fluid]"
    fl = _table(data, "fluid", {"model", "viscosity", "K", "n", "density", "surface_tension",
                                "contact_angle", "zero_shear_viscosity"}, source)
    fmodel = fl.get("model", "newtonian")
    if fmodel == "newtonian":
        if "K" in fl or "n" in fl:
            raise CaseError(f"{where}: a Newtonian fluid takes 'viscosity', not K and n")
        K, n = _q(fl, "viscosity", "viscosity", where), 1.0
    elif fmodel == "power-law":
        if "viscosity" in fl:
            raise CaseError(f"{where}: a power-law fluid takes K and n, not 'viscosity'")
        K, n = _number(fl, "K", where), _number(fl, "n", where)
    else:
        raise CaseError(f"{where}: model must be 'newtonian' or 'power-law', got {fmodel!r}")
    check_range(where, "viscosity" if fmodel == "newtonian" else "K", K, 0.0, MAX_VISCOSITY,
                "Pa·s" if fmodel == "newtonian" else "Pa·sⁿ", above=True)
    check_range(where, "n", n, 0.1, 2.0, "")
    density = _dimensioned(fl, "density", "density", "kg/m³", where, required=True)
    check_range(where, "density", density, 0.0, MAX_DENSITY, "kg/m³", above=True)
    gamma = _q(fl, "surface_tension", "surface_tension", where, required=False)
    theta = _q(fl, "contact_angle", "angle", where, required=False)
    if (gamma is None) != (theta is None):
        raise CaseError(f"{where}: give surface_tension and contact_angle together, or neither")
    if gamma is not None:
        check_range(where, "surface_tension", gamma, 0.0, MAX_SURFACE_TENSION, "N/m")
        if not 0 <= theta <= math.pi:
            raise CaseError(f"{where}: contact_angle = {math.degrees(theta):g} deg is outside the range [0, 180] deg")
    eta0 = _q(fl, "zero_shear_viscosity", "viscosity", where, required=False)
    if eta0 is not None:
        if not (fmodel == "power-law" and n < 1):
            raise CaseError(f"{where}: zero_shear_viscosity is the plateau of a shear-thinning power law (n < 1)")
        check_range(where, "zero_shear_viscosity", eta0, 0.0, MAX_VISCOSITY, "Pa·s", above=True)
    return ChannelFluid(fmodel, K, n, density, gamma, theta, eta0)


def _output(data: dict, source: str) -> ChannelOutput:
    """[output]: what /trace/x_m holds and how often the trace, snapshots and frames come."""
    where = f"{source}: [output]"
    out = _table(data, "output", {"trace_interval", "snapshot_interval", "front", "frame_rate"}, source,
                 required=False)
    output = ChannelOutput(_q(out, "trace_interval", "time", where, required=False) or 0.0,
                           _q(out, "snapshot_interval", "time", where, required=False),
                           out.get("front", "leading-edge"), _q(out, "frame_rate", "frame_rate", where, required=False))
    if output.front not in FRONTS:
        raise CaseError(f"{where}: front must be one of {', '.join(FRONTS)}, got {output.front!r}")
    check_range(where, "trace_interval", output.trace_interval, 0.0, MAX_TIME, "s")
    if output.snapshot_interval is not None:
        check_range(where, "snapshot_interval", output.snapshot_interval, 0.0, MAX_TIME, "s", above=True)
    if output.frame_rate is not None:
        check_range(where, "frame_rate", output.frame_rate, 0.0, MAX_FRAME_RATE, "fps", above=True)
    return output


def _solver(data: dict, source: str, fluid: ChannelFluid) -> ChannelSolver:
    """[solver]: the numerics, defaulted where absent (the surface force to "csf" where the
    fluid has a surface tension)."""
    where = f"{source}: [solver]"
    so = _table(data, "solver", {"precision", "cfl", "h_ratio", "diffusion_number", "sound_speed",
                                 "shear_rate_min", "shear_rate_max", "surface_force", "gradient_correction"},
                source, required=False)
    defaults = ChannelSolver()
    cfl, h_ratio = _number(so, "cfl", where, False), _number(so, "h_ratio", where, False)
    diffusion = _number(so, "diffusion_number", where, False)
    solver = ChannelSolver(
        precision=so.get("precision", defaults.precision), cfl=defaults.cfl if cfl is None else cfl,
        h_ratio=defaults.h_ratio if h_ratio is None else h_ratio,
        diffusion_number=defaults.diffusion_number if diffusion is None else diffusion,
        sound_speed=_dimensioned(so, "sound_speed", "velocity", "m/s", where),
        shear_rate_min=_dimensioned(so, "shear_rate_min", "rate", "1/s", where),
        shear_rate_max=_dimensioned(so, "shear_rate_max", "rate", "1/s", where),
        surface_force=so.get("surface_force", "csf" if fluid.surface_tension else "none"),
        gradient_correction=so.get("gradient_correction", defaults.gradient_correction))
    if not isinstance(solver.gradient_correction, bool):
        raise CaseError(f"{where}: gradient_correction must be true or false, got {solver.gradient_correction!r}")
    if solver.precision not in ("f64", "f32"):
        raise CaseError(f"{where}: precision must be 'f64' or 'f32'")
    if not (0 < solver.cfl <= 1 and 1.0 < solver.h_ratio <= 2.5):
        raise CaseError(f"{where}: cfl must be in (0, 1], h_ratio in (1, 2.5]")
    check_range(where, "diffusion_number", solver.diffusion_number, 0.0, DIFFUSION_NUMBER_MAX, "", above=True)
    if solver.sound_speed is not None:
        check_range(where, "sound_speed", solver.sound_speed, 0.0, MAX_SOUND_SPEED, "m/s", above=True)
    _check_shear_rates(solver, fluid, source)
    if solver.surface_force not in SURFACE_FORCES:
        raise CaseError(f"{where}: surface_force must be one of {', '.join(SURFACE_FORCES)}, "
                        f"got {solver.surface_force!r}")
    if solver.surface_force == "csf" and not fluid.surface_tension:
        raise CaseError(f"{where}: surface_force = \"csf\" needs [fluid] surface_tension and contact_angle")
    return solver


def _check_shear_rates(solver: ChannelSolver, fluid: ChannelFluid, source: str) -> None:
    """The power law's shear-rate clip: each bound in range, the low one given once (as
    shear_rate_min or through the fluid's plateau η0), and below the high one."""
    where = f"{source}: [solver]"
    rates = (solver.shear_rate_min, solver.shear_rate_max)
    for key, rate in zip(("shear_rate_min", "shear_rate_max"), rates):
        if rate is not None:
            check_range(where, key, rate, 0.0, MAX_SHEAR_RATE, "1/s", above=True)
    if fluid.zero_shear_viscosity is not None:
        if rates[0] is not None:
            raise CaseError(f"{where}: shear_rate_min and [fluid] zero_shear_viscosity both set the viscosity's "
                            "plateau; give one")
        rates = (fluid.plateau_shear_rate, rates[1])
        if not rates[0] < MAX_SHEAR_RATE:
            raise CaseError(f"{source}: [fluid] zero_shear_viscosity = {fluid.zero_shear_viscosity:g} Pa·s: its "
                            f"plateau starts at {rates[0]:g} 1/s, beyond any flow")
    if None not in rates and not rates[0] < rates[1]:
        raise CaseError(f"{where}: shear_rate_min ({rates[0]:g} 1/s) must be below shear_rate_max ({rates[1]:g} 1/s)")


def _check_feasible(case: ChannelCase, source: str) -> None:
    g = case.geometry
    if case.end_position is not None and case.end_position > g.length:
        raise CaseError(f"{source}: end_position {case.end_position * 1e3:g} mm lies beyond the channel "
                        f"length {g.length * 1e3:g} mm")
    if case.end_time is not None and not case.end_time > 0:
        raise CaseError(f"{source}: end_time must be positive")
    if case.end_position is not None and not case.end_position > 0:
        raise CaseError(f"{source}: end_position must be positive")
    if case.start_position is not None and not (0 <= case.start_position < (case.end_position or g.length)):
        raise CaseError(f"{source}: start_position must be ≥ 0 and before the end position")
    from frontrheo.theory import capillary_pressure

    drive = g.pressure
    if case.fluid.surface_tension is not None:
        drive += capillary_pressure(case.fluid.surface_tension, case.fluid.contact_angle, g.channel)
    if not drive > 0:
        raise CaseError(f"{source}: ΔP + p_c = {drive:.4g} Pa ≤ 0: the liquid would not enter the channel")
    if case.model == "lumped":
        if g.inlet == "experiment":
            log.warning("%s: model = \"lumped\" is the quasi-steady front, started moving: inlet = \"experiment\" "
                        "(the liquid from rest, the tube's inertia) applies to sph2d and sph3d only", source)
        return
    ds = case.spacing
    cells = {"height": g.height / ds}
    if case.model == "sph3d":
        cells["width"] = g.width / ds
    for name, count in cells.items():
        if count < 4 - 1e-9:
            raise CaseError(f"{source}: spacing {ds * 1e6:g} µm leaves {count:.3g} particles across the channel "
                            f"{name} (need ≥ 4)")
        if abs(count - round(count)) > 1e-6:
            raise CaseError(f"{source}: the channel {name} ({getattr(g, name) * 1e6:g} µm) is not a whole number "
                            f"of spacings ({ds * 1e6:g} µm)")
    if all(round(count) % 2 for count in cells.values()):
        log.warning("%s: %s particles across the channel: an odd count puts a row of particles on its centre "
                    "line, where the symmetric fountain flow cannot turn them to either wall and pushes them "
                    "ahead of the front as a one-particle chain (the leading edge then jumps by 2-3 spacings); "
                    "an even count avoids it", source, " x ".join(f"{round(c)}" for c in cells.values()))
    if g.length / ds < 20:
        raise CaseError(f"{source}: the channel is only {g.length / ds:.3g} spacings long (need ≥ 20)")
