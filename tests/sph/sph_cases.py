"""The example case files, for the sph tests."""
try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib
from pathlib import Path

CASES = Path(__file__).resolve().parents[2] / "sph" / "cases"


def example_case(name: str, **overrides) -> dict:
    """An example case file as a dict, with ``section.key`` overrides (``end_time=...``,
    ``fluid__viscosity=...``)."""
    data = tomllib.loads((CASES / name).read_text())
    for key, value in overrides.items():
        section, _, leaf = key.rpartition("__")
        (data[section] if section else data)[leaf] = value
    return data
