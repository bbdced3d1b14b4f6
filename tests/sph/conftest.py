"""Taichi for the sph tests: CPU, f64, initialised once per test module (entry point)."""
try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib
from pathlib import Path

import pytest

CASES = Path(__file__).resolve().parents[2] / "sph" / "cases"


@pytest.fixture(scope="module", autouse=True)
def ti_cpu():
    import taichi as ti

    ti.init(arch=ti.cpu, default_fp=ti.f64, log_level=ti.WARN, random_seed=0)
    yield ti


def example_case(name: str, **overrides) -> dict:
    """An example case file as a dict, with ``section.key`` overrides (``end_time=...``,
    ``fluid__viscosity=...``)."""
    data = tomllib.loads((CASES / name).read_text())
    for key, value in overrides.items():
        section, _, leaf = key.rpartition("__")
        (data[section] if section else data)[leaf] = value
    return data
