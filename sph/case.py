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
    h_ratio = 1.8                # h/ds
    surface_force = "csf"        # csf (γ as given) | pair_potential (the thesis' model: ε from
                                 # the calibration of sph.calibration, or epsilon as given)

    [droplet]                    # the table named after the scene: its keys (sph.scenes.*)
    shape = "box"
    size = 4.0e-4

Unknown keys, missing keys, wrong types and out-of-range values raise :class:`CaseError`
with the file and the offending key.
"""
import dataclasses
try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib
from dataclasses import dataclass
from pathlib import Path

from .materials import Fluid


class CaseError(ValueError):
    """A case file that cannot be run as written."""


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
            value = float(value)
        elif kind == "int":
            if not isinstance(value, int) or isinstance(value, bool):
                raise CaseError(f"{where}: {name!r} must be an integer, got {value!r}")
        elif kind == "str":
            if not isinstance(value, str):
                raise CaseError(f"{where}: {name!r} must be a string, got {value!r}")
        values[name] = value
    try:
        return cls(**values)
    except (TypeError, ValueError) as exc:
        raise CaseError(f"{where}: {exc}") from None


def parse_case(data: dict, source: str = "case", text: str = "") -> Case:
    from .scenes import SCENES

    scene = data.get("scene")
    if scene is None:
        raise CaseError(f"{source}: missing key 'scene' (one of: {', '.join(SCENES)})")
    if scene not in SCENES:
        raise CaseError(f"{source}: unknown scene {scene!r} (one of: {', '.join(SCENES)})")
    if scene == "channel":  # three fidelities, unit strings: its own keys (sph.channel_case)
        from .channel_case import parse_channel_case

        return parse_channel_case(data, source, text)
    unknown = sorted(set(data) - _TOP - {scene})
    if unknown:
        raise CaseError(f"{source}: unknown key {unknown[0]!r}")
    for key in ("dimension", "spacing", "end_time", "fluid", "output"):
        if key not in data:
            raise CaseError(f"{source}: missing key {key!r}")
    dim = data["dimension"]
    if dim not in (2, 3) or isinstance(dim, bool):
        raise CaseError(f"{source}: 'dimension' must be 2 or 3, got {dim!r}")
    for key in ("spacing", "end_time"):
        if not _is_number(data[key]) or not data[key] > 0:
            raise CaseError(f"{source}: {key!r} must be a positive number, got {data[key]!r}")
    fluid = _build(Fluid, data["fluid"], f"{source}: [fluid]")
    if not (fluid.density > 0 and fluid.viscosity >= 0):
        raise CaseError(f"{source}: [fluid] density must be > 0 and viscosity ≥ 0")
    if fluid.surface_tension is not None and fluid.epsilon is not None:
        raise CaseError(f"{source}: [fluid] give surface_tension or epsilon, not both")
    if (fluid.surface_tension or 0) < 0 or (fluid.epsilon or 0) < 0:
        raise CaseError(f"{source}: [fluid] surface_tension and epsilon must be ≥ 0")
    if fluid.sound_speed is not None and not fluid.sound_speed > 0:
        raise CaseError(f"{source}: [fluid] sound_speed must be > 0")
    output = _build(Output, data["output"], f"{source}: [output]")
    if not output.snapshot_interval > 0 or output.diagnostics_interval < 0:
        raise CaseError(f"{source}: [output] snapshot_interval must be > 0, diagnostics_interval ≥ 0")
    solver = _build(SolverOptions, data.get("solver", {}), f"{source}: [solver]")
    if solver.precision not in ("f64", "f32"):
        raise CaseError(f"{source}: [solver] precision must be 'f64' or 'f32'")
    if not (0 < solver.cfl <= 1 and 1.0 < solver.h_ratio <= 2.5):
        raise CaseError(f"{source}: [solver] cfl must be in (0, 1], h_ratio in (1, 2.5]")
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
        text = path.read_text()
    except FileNotFoundError:
        raise CaseError(f"case file not found: {path}") from None
    except OSError as exc:
        raise CaseError(f"cannot read case file {path}: {exc.strerror}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise CaseError(f"{path}: not valid TOML: {exc}") from None
    return parse_case(data, str(path), text)
