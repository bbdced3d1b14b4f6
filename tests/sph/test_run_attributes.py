"""The generic scenes' run.h5 attributes carry their units in their names, as the channel's do."""
import math

import pytest

from sph.case import parse_case
from sph.materials import Fluid
from sph.scenes.base import scene_attributes
from sph.scenes.droplet import DropletParams
from sph.scenes.poiseuille import PoiseuilleParams
from sph.simulation import Simulation

from sph_cases import example_case


@pytest.mark.parametrize("dim, eps", [(2, "fluid_epsilon_J_per_m"), (3, "fluid_epsilon_J")])
def test_fluid_attributes_name_their_units(dim, eps):
    attrs = Fluid(998.0, 1e-3, epsilon=2e-7).attributes(dim)
    assert attrs["fluid_density_kg_m3"] == 998.0 and attrs["fluid_viscosity_Pa_s"] == 1e-3
    assert attrs[eps] == 2e-7 and math.isnan(attrs["fluid_surface_tension_N_m"])
    assert math.isnan(attrs["fluid_sound_speed_m_per_s"]) and len(attrs) == 5


def test_scene_attributes_name_their_units():
    assert scene_attributes(PoiseuilleParams(1e-3, 1e-4, 2e-3)) == {
        "scene_gap_m": 1e-3, "scene_body_force_m_per_s2": 1e-4, "scene_length_m": 2e-3}
    drop = scene_attributes(DropletParams(1e-3, mode2_velocity=0.01))
    assert drop["scene_size_m"] == 1e-3 and drop["scene_mode2_velocity_m_per_s"] == 0.01
    assert drop["scene_shape"] == "box" and drop["scene_mode2_amplitude"] == 0.0  # a name, a ratio


@pytest.mark.parametrize("name", ["droplet2d.toml", "poiseuille2d.toml"])
def test_a_generic_runs_parameters_have_no_unitless_dimensional_names(name):
    data = example_case(name)
    data["spacing"] = 1e-4 if name.startswith("poiseuille") else data["spacing"]
    params = Simulation(parse_case(data)).parameters
    unitless = {"fluid_density", "fluid_viscosity", "fluid_surface_tension", "fluid_sound_speed", "fluid_epsilon",
                "epsilon", "scene_size", "scene_gap", "scene_body_force", "scene_length", "scene_mode2_velocity"}
    assert not unitless & set(params)
    assert params["fluid_density_kg_m3"] > 0 and "epsilon_J_per_m" in params
