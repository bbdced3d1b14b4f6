"""Case files (TOML): what to simulate. Plain SI numbers throughout.

    scene = "droplet"            # droplet | poiseuille | hydrostatic
    dimension = 2                # 2 or 3
    spacing = 2.0e-5             # particle spacing ds [m]
    end_time = 0.02              # [s]

    [fluid]
    density = 998.0              # ρ0 [kg/m³]
    viscosity = 1.0e-3           # μ [Pa·s]
    surface_tension = 0.0728     # γ [N/m]  (or epsilon = ε [J; J/m in 2D] with the pair
                                 # potential; not both; optional)
    sound_speed = 5.0            # c0 [m/s] (optional: 10 × the scene's reference velocity)

    [output]
    snapshot_interval = 2e-3     # [s] between particle snapshots
    diagnostics_interval = 0.0   # [s] between diagnostic rows (optional; 0: every step)

    [solver]                     # optional
    precision = "f64"            # f64 | f32
    cfl = 0.25                   # C in Δt ≤ C h/c0
    diffusion_number = 0.0278    # C_ν in Δt ≤ C_ν h²/ν (default 0.25/9, the thesis' Eq. 2.69;
                                 # Morris et al. 1997: 0.125)
    h_ratio = 1.8                # h/ds
    gradient_correction = false  # scale the pressure gradient by the lattice normalisation C
                                 # (sph.viscosity.gradient_correction: 1.0068 at 1.8 ds, 1.0375
                                 # at 1.3 ds in 2D), exact for a linear pressure on the lattice
    surface_force = "csf"        # csf (γ as given) | pair_potential (the thesis' model: ε from
                                 # the calibration of sph.calibration, or epsilon as given)

    [droplet]                    # the table named after the scene: its keys (sph.scenes.*)
    shape = "box"
    size = 4.0e-4

Unknown keys, missing keys, wrong types and out-of-range values raise :class:`CaseError`
with the file and the offending key. Every number must be finite, and every quantity lies in
a physical range (:func:`sph.case_limits.check_range`) wide enough for any micro-flow, so that only a typo or
a hostile value is refused.
"""
import dataclasses
import math
try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib
from dataclasses import dataclass
from pathlib import Path

from .case_limits import (DIFFUSION_NUMBER, DIFFUSION_NUMBER_MAX, MAX_DENSITY, MAX_LENGTH, MAX_SOUND_SPEED,
                          MAX_SURFACE_TENSION, MAX_TIME, MAX_VISCOSITY, check_range)
from .errors import CaseError
from .materials import Fluid

#: the largest case file read: case files are a few hundred bytes (a device or a binary file
#: given by mistake is refused instead of read)
MAX_CASE_BYTES = 1 << 20


@dataclass(frozen=True)
class Output:
    snapshot_interval: float
    diagnostics_interval: float = 0.0


@dataclass(frozen=True)
class SolverOptions:
    precision: str = "f64"
    cfl: float = 0.25
    h_ratio: float = 1.8
    surface_force: str = "csf"
    diffusion_number: float = DIFFUSION_NUMBER
    gradient_correction: bool = False


@dataclass(frozen=True)
class Case:
    scene: str
    dimension: int
    spacing: float
    end_time: float
    fluid: Fluid
    output: Output
    solver: SolverOptions
    scene_params: object
    text: str = ""  # the case file as written, stored with the results


_TOP = {"scene", "dimension", "spacing", "end_time", "fluid", "output", "solver"}


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _build(cls, table, where: str):
    """Instantiate dataclass ``cls`` from TOML ``table`` with type checks."""
    if not isinstance(table, dict):
        raise CaseError(f"{where} must be a table")
    fields = {f.name: f for f in dataclasses.fields(cls) if f.name != "text"}
    unknown = sorted(set(table) - set(fields))
    if unknown:
        raise CaseError(f"{where}: unknown key {unknown[0]!r} (expected one of: {', '.join(fields)})")
    for name, f in fields.items():
        required = f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
        if required and name not in table:
            raise CaseError(f"{where}: missing key {name!r}")
    values = {}
    for name, value in table.items():
        kind = fields[name].type
        kind = kind if isinstance(kind, str) else getattr(kind, "__name__", str(kind))
        if "float" in kind:
            if not _is_number(value):
                raise CaseError(f"{where}: {name!r} must be a number, got {value!r}")
            if not math.isfinite(value):
                raise CaseError(f"{where}: {name!r} must be finite, got {value!r}")
            value = float(value)
        elif kind == "int":
            if not isinstance(value, int) or isinstance(value, bool):
                raise CaseError(f"{where}: {name!r} must be an integer, got {value!r}")
        elif kind == "str":
            if not isinstance(value, str):
                raise CaseError(f"{where}: {name!r} must be a string, got {value!r}")
        elif kind == "bool":
            if not isinstance(value, bool):
                raise CaseError(f"{where}: {name!r} must be true or false, got {value!r}")
        values[name] = value
    try:
        return cls(**values)
    except (TypeError, ValueError) as exc:
        raise CaseError(f"{where}: {exc}") from None


def parse_case(data: dict, source: str = "case", text: str = "") -> Case:
    from .scenes.registry import SCENES

    scene = data.get("scene")
    if scene is None:
        raise CaseError(f"{source}: missing key 'scene' (one of: {', '.join(SCENES)})")
    if not isinstance(scene, str) or scene not in SCENES:
        raise CaseError(f"{source}: unknown scene {scene!r} (one of: {', '.join(SCENES)})")
    if scene == "channel":  # three fidelities, unit strings: its own keys (sph.channel.case)
        from .channel.case import parse_channel_case

        return parse_channel_case(data, source, text)
    unknown = sorted(set(data) - _TOP - {scene})
    if unknown:
        raise CaseError(f"{source}: unknown key {unknown[0]!r}")
    for key in ("dimension", "spacing", "end_time", "fluid", "output"):
        if key not in data:
            raise CaseError(f"{source}: missing key {key!r}")
    dim = data["dimension"]
    if type(dim) is not int or dim not in (2, 3):  # 2.0 and true are not dimensions
        raise CaseError(f"{source}: 'dimension' must be 2 or 3, got {dim!r}")
    for key in ("spacing", "end_time"):
        if not _is_number(data[key]):
            raise CaseError(f"{source}: {key!r} must be a number, got {data[key]!r}")
    check_range(source, "spacing", float(data["spacing"]), 0.0, MAX_LENGTH, "m", above=True)
    check_range(source, "end_time", float(data["end_time"]), 0.0, MAX_TIME, "s", above=True)
    where = f"{source}: [fluid]"
    fluid = _build(Fluid, data["fluid"], where)
    check_range(where, "density", fluid.density, 0.0, MAX_DENSITY, "kg/m³", above=True)
    check_range(where, "viscosity", fluid.viscosity, 0.0, MAX_VISCOSITY, "Pa·s")
    if fluid.surface_tension is not None and fluid.epsilon is not None:
        raise CaseError(f"{where} give surface_tension or epsilon, not both")
    if fluid.surface_tension is not None:
        check_range(where, "surface_tension", fluid.surface_tension, 0.0, MAX_SURFACE_TENSION, "N/m")
    if fluid.epsilon is not None:
        check_range(where, "epsilon", fluid.epsilon, 0.0, math.inf, "")
    if fluid.sound_speed is not None:
        check_range(where, "sound_speed", fluid.sound_speed, 0.0, MAX_SOUND_SPEED, "m/s", above=True)
    where = f"{source}: [output]"
    output = _build(Output, data["output"], where)
    check_range(where, "snapshot_interval", output.snapshot_interval, 0.0, MAX_TIME, "s", above=True)
    check_range(where, "diagnostics_interval", output.diagnostics_interval, 0.0, MAX_TIME, "s")
    solver = _build(SolverOptions, data.get("solver", {}), f"{source}: [solver]")
    if solver.precision not in ("f64", "f32"):
        raise CaseError(f"{source}: [solver] precision must be 'f64' or 'f32'")
    if not (0 < solver.cfl <= 1 and 1.0 < solver.h_ratio <= 2.5):
        raise CaseError(f"{source}: [solver] cfl must be in (0, 1], h_ratio in (1, 2.5]")
    check_range(f"{source}: [solver]", "diffusion_number", solver.diffusion_number, 0.0, DIFFUSION_NUMBER_MAX, "",
                above=True)
    if solver.surface_force not in ("csf", "pair_potential"):
        raise CaseError(f"{source}: [solver] surface_force must be 'csf' or 'pair_potential', "
                        f"got {solver.surface_force!r}")
    if fluid.epsilon is not None and solver.surface_force != "pair_potential":
        raise CaseError(f"{source}: [fluid] epsilon is the pair-potential depth: it needs "
                        "[solver] surface_force = 'pair_potential'")
    params = _build(SCENES[scene].Params, data.get(scene, {}), f"{source}: [{scene}]")
    return Case(scene, dim, float(data["spacing"]), float(data["end_time"]), fluid, output,
                solver, params, text)


def load_case(path) -> Case:
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            raw = fh.read(MAX_CASE_BYTES + 1)
    except FileNotFoundError:
        raise CaseError(f"case file not found: {path}") from None
    except OSError as exc:
        raise CaseError(f"cannot read case file {path}: {exc.strerror or exc}") from None
    if len(raw) > MAX_CASE_BYTES:
        raise CaseError(f"{path}: larger than {MAX_CASE_BYTES >> 20} MiB: not a case file")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise CaseError(f"{path}: not UTF-8 text: not a case file") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise CaseError(f"{path}: not valid TOML: {exc}") from None
    return parse_case(data, str(path), text)
