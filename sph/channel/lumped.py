"""The lumped front model of the channel scene (docs/physics.md "Front dynamics", "Power-law
fluid"), for a real channel (side-wall factor f(α)) or a 2-D slice (f = 1).

frontrheo.theory's model (its column_position, column_time and column_velocity) with this
scene's coefficients. The total drop at column velocity U and front x is K Uⁿ (c_t + c_ch x)
(frontrheo.theory.resistance_coefficients); a vertical slice along the channel is an
infinitely wide channel, whose c_ch is the real one times f(α) (the tube term keeps the real
Q = w b U). Then, from x0 = 0 at t = 0 with p = 1 + 1/n,

    x(t) = ([c_tᵖ + p c_ch (drive/K)^(1/n) t]^(1/p) − c_t) / c_ch,
    U(x) = (drive / (K (c_t + c_ch x)))^(1/n).

The experiment's inlet (sph.channel.inlet) follows frontrheo.inertia's balance instead, for
the channel the scene simulates (a slice: the channel without side walls), from rest:
:func:`experiment`, :func:`inlet_balance` (its terms upstream of the channel) and
:func:`inertial_front`.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from frontrheo import inertia
from frontrheo.theory import (Channel, column_position, column_time, column_velocity, pressure_drops,
                              resistance_coefficients)


def simulated(channel: Channel, slice_: bool) -> Channel:
    """The channel the scene simulates: a slice is the channel without side walls."""
    return replace(channel, side_walls=False) if slice_ else channel


def coefficients(n: float, channel: Channel, tubes, slice_: bool = False) -> tuple[float, float]:
    c_t, c_ch = resistance_coefficients(n, channel, tubes)
    return c_t, c_ch * (channel.flow_factor(n) ** n if slice_ else 1.0)


def front(t, drive: float, K: float, n: float, channel: Channel, tubes=(), slice_: bool = False):
    """x(t) [m] from x = 0 at t = 0."""
    return column_position(t, drive, K, n, coefficients(n, channel, tubes, slice_))


def front_time(x, drive: float, K: float, n: float, channel: Channel, tubes=(), slice_: bool = False):
    return column_time(x, drive, K, n, coefficients(n, channel, tubes, slice_))


def velocity(x, drive: float, K: float, n: float, channel: Channel, tubes=(), slice_: bool = False):
    with np.errstate(divide="ignore"):
        return column_velocity(x, drive, K, n, coefficients(n, channel, tubes, slice_))


def acceleration(x, drive: float, K: float, n: float, channel: Channel, tubes=(), slice_: bool = False):
    """dU/dt = U dU/dx [m/s²] of the quasi-steady column at x: −c_ch U²/(n (c_t + c_ch x))."""
    c_t, c_ch = coefficients(n, channel, tubes, slice_)
    resistance = c_t + c_ch * np.asarray(x, float)
    u = (drive / (K * resistance)) ** (1.0 / n)  # velocity(), without computing c_t, c_ch again
    return -c_ch * u * u / (n * resistance)


def experiment(n: float, channel: Channel, tubes, slice_: bool, density: float) -> inertia.Lumped:
    """The coefficients of frontrheo.inertia's balance for the simulated channel."""
    return inertia.lumped(n, simulated(channel, slice_), tubes, inertia.Inertia(density))


@dataclass(frozen=True)
class InletBalance:
    """What the inlet spends upstream of the channel (sph.channel.inlet): K Uⁿ c_up + ½ρ
    E_up U² + ρ M_up dU/dt, with the scene's channel coefficient c_ch."""

    experiment: bool
    c_up: float  # [m^-n]
    c_ch: float  # [m^-(n+1)]
    mass_up: float = 0.0  # [m]
    kinetic_up: float = 0.0


def inlet_balance(inlet: str, n: float, channel: Channel, tubes, slice_: bool, density: float) -> InletBalance:
    """The inlet's terms: ``"quasi-steady"``, the tube's viscous drop (c_t, with the scene's
    c_ch); ``"experiment"``, frontrheo.inertia's balance less what the particles resolve in the
    channel (its column's inertia, viscous drop and development loss K(∞)_ch ½ρU²): c_up =
    c_t* + c_ch ΔL_ch, M_up = M(0), E_up = E − K(∞)_ch."""
    if inlet == "quasi-steady":
        return InletBalance(False, *coefficients(n, channel, tubes, slice_))
    coef = experiment(n, channel, tubes, slice_, density)
    development = inertia.channel_entrance(inertia.entrance_alpha(simulated(channel, slice_))) - 1.0
    return InletBalance(True, coef.c_t + coef.c_ch * coef.dl_ch, coef.c_ch, coef.mass, coef.kinetic - development)


def inertial_front(t, drive: float, K: float, n: float, channel: Channel, tubes, slice_: bool, density: float,
                   x0: float = 0.0):
    """x(t) [m] of frontrheo.inertia's balance for the simulated channel from rest at x0 at t = 0
    (the experiment's inlet)."""
    return inertia.integrate(t, drive, K, n, simulated(channel, slice_), tubes, inertia.Inertia(density), 0.0,
                             x0, 0.0)[0]


def tube_drop(U: float, K: float, n: float, channel: Channel, tubes) -> float:
    """The tube's lumped drop [Pa] at column velocity U (signed like U)."""
    if not tubes:
        return 0.0
    return float(np.sign(U) * pressure_drops(abs(U), 0.0, K, n, channel, tubes)[0])


def inertial_peak(drive: float, K: float, n: float, channel: Channel, tubes, slice_: bool,
                  density: float, column: float, x_end: float) -> tuple[float, float]:
    """(peak U [m/s], x at the peak [m]) of a column of initial length ``column`` [m]
    started at rest: ρ (column + x) dU/dt = drive − K Uⁿ (c_t + c_ch x). An estimate for
    the sound speed and the shear-rate range of a run without a tube (whose lumped U is
    infinite at x = 0); with a tube the lumped U(0), the peak of the quasi-steady column and
    a bound of the column started at rest."""
    c_t, c_ch = coefficients(n, channel, tubes, slice_)
    if c_t > 0:
        return float(velocity(0.0, drive, K, n, channel, tubes, slice_)), 0.0
    x, U, t = 0.0, 0.0, 0.0
    u_peak, x_peak = 0.0, 0.0
    tau = density * column / max(drive, 1e-300)
    dt = 1e-4 * np.sqrt(tau * column)  # ~1e-4 of the time to accelerate over the column
    for _ in range(200000):
        acc = (drive - K * abs(U) ** n * (c_t + c_ch * x)) / (density * (column + x))
        U += acc * dt
        x += U * dt
        t += dt
        if U > u_peak:
            u_peak, x_peak = U, x
        elif acc < 0 and U < 0.9 * u_peak or x > x_end:
            break
    return float(u_peak), float(x_peak)
