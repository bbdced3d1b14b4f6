"""Taichi for the sph tests: CPU, f64, initialised once per test module (entry point)."""
import pytest


@pytest.fixture(scope="module", autouse=True)
def ti_cpu():
    import taichi as ti

    ti.init(arch=ti.cpu, default_fp=ti.f64, log_level=ti.WARN, random_seed=0)
    yield ti
