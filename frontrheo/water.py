"""Water's viscosity and density against temperature: the built-in fluid of frontrheo.

Used where the user gives a temperature but not the fluid's own numbers: water's
temperature coefficient of viscosity for the uncertainty budget (docs/physics.md
"Uncertainty budget"), and water's density for inertia and entrance losses when no
``--density`` is given (docs/physics.md "Inertia and entrance").

* viscosity, Vogel equation η = A exp(B/(T − C)), A = 2.939e-5 Pa·s, B = 507.88 K,
  C = 149.3 K (Viswanath & Natarajan, *Data Book on the Viscosity of Liquids*, 1989):
  1.003 mPa·s at 20 °C, 0.891 at 25 °C, within 0.5 % of the IAPWS values over 0–100 °C;
  its coefficient d ln η/dT = −B/(T − C)² is −2.45 %/K at 20 °C.
* density, Tanaka et al., *Metrologia* 38, 301–309 (2001), air-free water at 101.325 kPa:
  998.21 kg/m³ at 20 °C (within 1e-5 relative over 0–40 °C).
"""
from __future__ import annotations

import numpy as np

#: the temperature assumed where none is given [K] (20 °C)
DEFAULT_TEMPERATURE = 293.15

#: the temperatures [K] the viscosity law is stated for (0–100 °C)
VISCOSITY_RANGE = (273.15, 373.15)

_A, _B, _C = 2.939e-5, 507.88, 149.3  # Vogel: Pa·s, K, K
_TANAKA = (-3.983035, 301.797, 522528.9, 69.34881, 999.974950)  # °C, °C, °C², °C, kg/m³


def viscosity(temperature: float = DEFAULT_TEMPERATURE) -> float:
    """η of water [Pa·s] at ``temperature`` [K] (Vogel equation, module docstring)."""
    return float(_A * np.exp(_B / (temperature - _C)))


def viscosity_temperature_coefficient(temperature: float = DEFAULT_TEMPERATURE) -> float:
    """d ln η/dT of water [1/K] at ``temperature`` [K]: −B/(T − C)² (−0.0245 at 20 °C)."""
    return float(-_B / (temperature - _C) ** 2)


def density(temperature: float = DEFAULT_TEMPERATURE) -> float:
    """ρ of air-free water at one atmosphere [kg/m³] at ``temperature`` [K] (Tanaka et al. 2001)."""
    a1, a2, a3, a4, a5 = _TANAKA
    t = temperature - 273.15
    return float(a5 * (1.0 - (t + a1) ** 2 * (t + a2) / (a3 * (t + a4))))
