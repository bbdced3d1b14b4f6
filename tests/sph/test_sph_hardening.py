"""Case files against misuse: every quantity range-checked with the key and the value in the
message, and a run's particles, memory and snapshots estimated (sph.resources) before anything
large is allocated."""
import math

import pytest

from sph import resources
from sph.case import CaseError, load_case, parse_case
from sph.resources import check_resources

from sph_cases import CASES, example_case


def _channel(**top):
    import tomllib

    data = tomllib.loads((CASES / "channel" / "water_300um.toml").read_text())
    for key, value in top.items():
        section, _, leaf = key.rpartition("__")
        (data[section] if section else data)[leaf] = value
    return data


@pytest.mark.parametrize("name, change, message", [
    ("droplet2d.toml", dict(dimension=2.0), "'dimension' must be 2 or 3, got 2.0"),
    ("droplet2d.toml", dict(dimension=True), "'dimension' must be 2 or 3, got True"),
    ("droplet2d.toml", dict(scene=["droplet"]), "unknown scene ['droplet']"),
    ("droplet2d.toml", dict(end_time=math.inf), "end_time = inf s is outside the range (0, 1000] s"),
    ("droplet2d.toml", dict(end_time=1e9), "end_time = 1e+09 s is outside"),
    ("droplet2d.toml", dict(spacing=-1e-5), "spacing = -1e-05 m is outside"),
    ("droplet2d.toml", dict(fluid__density=1e9), "density = 1e+09 kg/m³ is outside"),
    ("droplet2d.toml", dict(fluid__viscosity=math.nan), "'viscosity' must be finite, got nan"),
    ("droplet2d.toml", dict(fluid__surface_tension=1e3), "surface_tension = 1000 N/m is outside"),
    ("droplet2d.toml", dict(fluid__sound_speed=0.0), "sound_speed = 0 m/s is outside"),
    ("droplet2d.toml", dict(output__snapshot_interval=math.inf), "'snapshot_interval' must be finite"),
    ("droplet2d.toml", dict(output__diagnostics_interval=-1.0), "diagnostics_interval = -1 s is outside"),
    ("droplet2d.toml", dict(droplet__size=math.inf), "[droplet]: 'size' must be finite"),
    ("poiseuille2d.toml", dict(poiseuille__body_force=math.nan), "'body_force' must be finite"),
    ("hydrostatic2d.toml", dict(solver={"gradient_correction": 1}), "'gradient_correction' must be true or false"),
])
def test_case_quantities_are_range_checked(name, change, message):
    with pytest.raises(CaseError, match=message.replace("(", r"\(").replace(")", r"\)")
                       .replace("[", r"\[").replace("]", r"\]").replace("+", r"\+")):
        parse_case(example_case(name, **change), "c.toml")


@pytest.mark.parametrize("change, message", [
    (dict(channel__tube=5), "tube must be a list of LENGTH:RADIUS strings"),
    (dict(channel__tube=[5]), "tube 5 must be LENGTH:RADIUS"),
    (dict(channel__tube=["2cm:250um", "1e9m:1mm"]), "length = 1e+09 m is outside"),
    (dict(channel__length="10m"), "length = 10 m is outside"),
    (dict(channel__pressure="1e9Pa"), "pressure = 1e+09 Pa is outside"),
    (dict(fluid__viscosity="1e9Pa*s"), "viscosity = 1e+09 Pa·s is outside"),
    (dict(fluid__density=math.inf), "density = inf kg/m³ is outside"),
    (dict(fluid__density="10**10**10 kg/m^3"), "a number and a unit"),  # pint would never finish
    (dict(solver={"shear_rate_max": "1/s**(9**9**9)"}), "a number and a unit"),
    (dict(fluid__contact_angle="1000deg"), "contact_angle = 1000 deg is outside the range [0, 180] deg"),
    (dict(end_time="1e9s"), "end_time = 1e+09 s is outside"),
    (dict(output={"snapshot_interval": "0s"}), "snapshot_interval = 0 s is outside"),
    (dict(solver={"cfl": 0}), "cfl must be in (0, 1]"),
    (dict(solver={"h_ratio": 0}), "h_ratio in (1, 2.5]"),
    (dict(solver={"gradient_correction": "yes"}), "gradient_correction must be true or false, got 'yes'"),
    (dict(solver={"sound_speed": "1e9m/s"}), "sound_speed = 1e+09 m/s is outside"),
    (dict(solver={"shear_rate_min": "10/s", "shear_rate_max": "1/s"}), "must be below shear_rate_max"),
])
def test_channel_quantities_are_range_checked(change, message):
    with pytest.raises(CaseError, match=message.replace("(", r"\(").replace(")", r"\)")
                       .replace("[", r"\[").replace("]", r"\]").replace("+", r"\+")):
        parse_case(_channel(**change), "c.toml")


def test_a_file_that_is_not_a_case_is_refused(tmp_path):
    binary = tmp_path / "binary.toml"
    binary.write_bytes(b"scene = \"droplet\"\n\xff\xfe\x00")
    with pytest.raises(CaseError, match="not UTF-8 text"):
        load_case(binary)
    huge = tmp_path / "huge.toml"
    huge.write_bytes(b"#" * (2 << 20))
    with pytest.raises(CaseError, match="larger than 1 MiB"):
        load_case(huge)
    with pytest.raises(CaseError, match="cannot read case file"):
        load_case(tmp_path)


def test_too_many_particles_are_refused_with_the_estimate(tmp_path):
    case = parse_case(example_case("droplet3d.toml", spacing=1e-7), "drop.toml")
    with pytest.raises(CaseError, match=r"drop.toml: spacing 1e-07 m: up to 8.85e\+11 particles, needing .* TiB "
                                        r"of memory .*; building them alone would take"):
        check_resources(case, "drop.toml", tmp_path / "run.h5")
    channel = parse_case(_channel(model="sph3d", spacing="1um"), "water.toml")
    with pytest.raises(CaseError, match="water.toml: spacing 1e-06 m: up to .* particles"):
        check_resources(channel, "water.toml", tmp_path / "run.h5")


def test_the_box_bound_does_not_refuse_a_small_drop_in_a_large_box(tmp_path, monkeypatch):
    """The drop's box holds 4^d times its particles: where only the box's bound is too large,
    the particles are counted, and the exact count decides."""
    case = parse_case(example_case("droplet2d.toml"), "drop.toml")  # 20 x 20 particles in an 80 x 80 box
    bound = check_resources(case, "drop.toml", tmp_path / "run.h5")
    assert not bound.exact and bound.particles == 80 * 80
    monkeypatch.setattr(resources, "MAX_PARTICLES", 1000)
    exact = check_resources(case, "drop.toml", tmp_path / "run.h5")
    assert exact.exact and exact.particles == 400
    monkeypatch.setattr(resources, "MAX_PARTICLES", 399)
    with pytest.raises(CaseError, match="spacing 2e-05 m: 400 particles, needing .*: more than the 399 particles"):
        check_resources(case, "drop.toml", tmp_path / "run.h5")


def test_the_memory_estimate_and_the_machine(tmp_path, monkeypatch):
    # the neighbour list dominates: 529 words in 3D at h = 1.8 ds (sph.solver.max_neighbours)
    assert 2.4e3 < resources.bytes_per_particle(3, 1.8, "f64") < 2.8e3
    assert 700 < resources.bytes_per_particle(2, 1.8, "f64") < 900
    case = parse_case(example_case("poiseuille2d.toml"), "flow.toml")  # its box is nearly all particles
    need = check_resources(case, "flow.toml", tmp_path / "run.h5").memory
    monkeypatch.setattr(resources, "available_memory", lambda: 0.5 * need / resources.MEMORY_SHARE)
    with pytest.raises(CaseError, match="flow.toml: spacing 2.5e-05 m: 528 particles, needing 419 KiB of memory "
                                        ".*: more memory than the .* this machine has available"):
        check_resources(case, "flow.toml", tmp_path / "run.h5")


def test_too_many_snapshots_are_refused(tmp_path):
    case = parse_case(example_case("droplet2d.toml", output__snapshot_interval=1e-9), "drop.toml")
    with pytest.raises(CaseError, match=r"about 3e\+06 particle snapshots .* more than the 100000"):
        check_resources(case, "drop.toml", tmp_path / "run.h5")
