"""The front model with the liquid's inertia and the entrance losses (docs/physics.md
"Inertia and entrance").

The quasi-steady model of :mod:`frontrheo.theory` spends the whole drive on fully developed
viscous flow. A liquid of density ρ also spends it on accelerating the column, on the
kinetic energy it carries into each conduit, and on the extra dissipation where the flow
develops at each entrance. With U the channel velocity and Q = w b U, the lumped balance is

    drive = K Uⁿ [c_t* + c_ch (x + ΔL_ch)] + ρ M(x) dU/dt + ½ ρ E U²,

* c_t*, c_ch: the tube and channel coefficients of :func:`frontrheo.theory.resistance_coefficients`,
  each tube lengthened by its viscous end correction (Couette/Bagley-type, as an
  equivalent length: 3π r/8 per tube for its two ends, Sampson's orifice resistance, which
  Weissberg, Phys. Fluids 5, 1033 (1962), and Dagan, Weinbaum & Pfeffer, J. Fluid Mech. 115,
  505 (1982), show to be the end correction of a tube); the channel by
  ΔL_ch = 4 b/(3π) (half of Hasimoto's slit resistance 32 η q/(π b²), J. Phys. Soc. Jpn 13,
  633 (1958): one end);
* M(x) = Σ_i (L_i + 7 r_i/6) w b/(π r_i²) + x + 7 b/12: the liquid's mass per area, the
  tubes' columns referred to the channel's velocity, with the added mass of the liquid drawn
  in at each entrance (7 r/6, Szekely, Neumann & Chuang, J. Colloid Interface Sci. 35, 273
  (1971); the channel's with r = b/2);
* E = Σ_i k_t (w b/(π r_i²))² + k_ch(α): the kinetic energy and entrance losses
  (Hagenbach-type) of a liquid drawn from rest into each tube and, from the inlet port
  where the tube's jet is spent, into the channel: k = 1 + K(∞), the incremental pressure
  drop number of Shah & London (*Laminar Flow Forced Convection in Ducts*, 1978):
  K(∞) = 1.25 for a tube (Langhaar's 1.28, the Hagenbach coefficient m = k/2 = 1.13), and
  K(∞)(α) = 0.6796 + 1.2197 α + 3.3089 α² − 9.5921 α³ + 8.9089 α⁴ − 2.9959 α⁵ for the
  rectangular channel (0.68 between plates, 1.15 at α = 0.3).

The coefficients are those of a sharp-edged geometry the recording does not show (the inlet
port, the tube's ends); :data:`ENTRANCE_RELATIVE_U` is their standard uncertainty in the
uncertainty budget. With ρ = 0 and no end corrections the model is the quasi-steady one.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass, replace
from typing import Sequence

import numpy as np

from .theory import Channel, Tube, resistance_coefficients

#: 1 + K(∞) of a tube drawing from rest (Shah & London 1978)
TUBE_ENTRANCE = 2.25
#: the viscous end correction of a tube (both ends), in radii: 3π/8 (Sampson, Weissberg)
TUBE_END = 3.0 * np.pi / 8.0
#: the viscous end correction of the channel's entrance, in heights: 4/(3π) (Hasimoto)
CHANNEL_END = 4.0 / (3.0 * np.pi)
#: the added length of the liquid drawn in at an entrance, in radii (Szekely et al. 1971)
ADDED_LENGTH = 7.0 / 6.0
#: the relative standard uncertainty given to the entrance coefficients in the budget: the
#: geometry of the port and of the tube's ends is not seen (a judgement, docs/physics.md)
ENTRANCE_RELATIVE_U = 0.2


def channel_entrance(alpha: float) -> float:
    """k_ch = 1 + K(∞)(α) of a rectangular channel drawing from rest (Shah & London's fit)."""
    k_inf = np.polyval([-2.9959, 8.9089, -9.5921, 3.3089, 1.2197, 0.6796], alpha)
    return float(1.0 + k_inf)


def entrance_alpha(channel: Channel) -> float:
    """The aspect ratio of the channel's entrance coefficient: α, or 0 (plates) for a
    channel without side walls (a 2-D slice)."""
    return channel.alpha if channel.side_walls else 0.0


@dataclass(frozen=True)
class Inertia:
    """The liquid's density [kg/m³] and a factor on every entrance coefficient (1: the cited
    values; the uncertainty budget varies it by :data:`ENTRANCE_RELATIVE_U`)."""

    density: float
    entrance: float = 1.0

    def with_entrance(self, factor: float) -> "Inertia":
        return replace(self, entrance=factor)


@dataclass(frozen=True)
class Lumped:
    """The coefficients of the balance in the module docstring for one fluid index n."""

    c_t: float  # [m^-n], tubes with their end corrections
    c_ch: float  # [m^-(n+1)]
    dl_ch: float  # [m], the channel's end correction
    mass: float  # M(0) [m]
    kinetic: float  # E, dimensionless

    def viscous(self, x, U, K: float, n: float):
        """The viscous drop K Uⁿ [c_t* + c_ch (x + ΔL_ch)] [Pa]."""
        return K * np.abs(U) ** n * (self.c_t + self.c_ch * (np.asarray(x, float) + self.dl_ch))


def lumped(n: float, channel: Channel, tubes: Sequence[Tube], inertia: Inertia) -> Lumped:
    """The coefficients of the balance for flow index n (module docstring)."""
    e = inertia.entrance
    b, w = channel.height, channel.width
    lengthened = [Tube(t.length + e * TUBE_END * t.radius, t.radius) for t in tubes]
    c_t, c_ch = resistance_coefficients(n, channel, lengthened)
    area = [w * b / (np.pi * t.radius**2) for t in tubes]  # channel area over each tube's
    mass = sum(a * (t.length + e * ADDED_LENGTH * t.radius) for a, t in zip(area, tubes))
    mass += e * ADDED_LENGTH * 0.5 * min(b, w)
    kinetic = e * (TUBE_ENTRANCE * sum(a**2 for a in area) + channel_entrance(entrance_alpha(channel)))
    return Lumped(c_t, c_ch, e * CHANNEL_END * min(b, w), mass, kinetic)


def acceleration(x, U, drive: float, K: float, n: float, coef: Lumped, density: float):
    """dU/dt [m/s²] of the balance at (x, U)."""
    spent = coef.viscous(x, U, K, n) + 0.5 * density * coef.kinetic * U * np.abs(U)
    return (drive - spent) / (density * (coef.mass + np.asarray(x, float)))


#: the points of :func:`slow_velocity`, in units of its span from the first
SLOW_POINTS = np.linspace(0.0, 2.0, 9)
#: the least-squares cubic through samples at SLOW_POINTS: samples to its coefficients
#: (highest power first), and samples to its slope at each point
CUBIC = np.linalg.pinv(np.vander(SLOW_POINTS, 4))
CUBIC_SLOPE = np.stack([3 * SLOW_POINTS**2, 2 * SLOW_POINTS, np.ones(9), np.zeros(9)], axis=1) @ CUBIC


def slow_velocity(x: float, drive: float, K: float, n: float, coef: Lumped, density: float) -> float:
    """U [m/s] on the slow manifold at x: the velocity a front that started long ago has there,
    drive = viscous + ½ρEU² + ρ M U dU/dx. Solved on a few points around x, dU/dx from a
    cubic through them, six passes (each a Newton solve per point, from the previous pass).
    The cubic's least squares is one fixed projection (:data:`CUBIC`): the points lie on the
    same grid, in units of the span, wherever x is."""
    span = 0.05 * (coef.mass + x)
    lo = max(x - span, 0.0)
    xs = lo + span * SLOW_POINTS
    resistance = coef.c_t + coef.c_ch * (xs + coef.dl_ch)
    u = (drive / (K * resistance)) ** (1.0 / n)  # viscous only: a start
    slope = np.zeros_like(xs)
    mass = density * (coef.mass + xs)
    half_kinetic, kinetic = 0.5 * density * coef.kinetic, density * coef.kinetic
    for _ in range(6):
        inertial = mass * slope
        for _ in range(30):
            visc = K * np.abs(u) ** n * resistance  # Lumped.viscous
            f = visc + half_kinetic * u**2 + inertial * u - drive
            df = n * visc / u + kinetic * u + inertial
            step = f / np.where(df > 0, df, np.inf)
            u = np.maximum(u - step, 0.1 * u)
            if (np.abs(step) <= 1e-13 * u).all():
                break
        slope = CUBIC_SLOPE @ u / span
    a, b, c, d = (CUBIC @ u).tolist()
    at = (x - lo) / span
    return ((a * at + b) * at + c) * at + d


def integrate(t_eval, drive: float, K: float, n: float, channel: Channel, tubes: Sequence[Tube],
              inertia: Inertia, t0: float, x0: float = 0.0, U0: float | None = None):
    """x(t) [m] and U(t) [m/s] of the balance at the times ``t_eval`` from (t0, x0, U0);
    ``U0`` None starts on the slow manifold (:func:`slow_velocity`). Times before t0 give
    x0 and U0 (the liquid waits there), so a start from rest at the inlet is ``x0 = 0,
    U0 = 0`` at the moment the drive is applied.
    """
    coef = lumped(n, channel, tubes, inertia)
    rho = inertia.density
    if U0 is None:
        U0 = slow_velocity(x0, drive, K, n, coef, rho)
    t_eval = np.asarray(t_eval, float)
    x_out = np.full(t_eval.shape, float(x0))
    u_out = np.full(t_eval.shape, float(U0))
    later = t_eval > t0
    if not later.any():
        return x_out, u_out

    c_t, c_ch, dl_ch, mass, half_rho_e = coef.c_t, coef.c_ch, coef.dl_ch, coef.mass, 0.5 * rho * coef.kinetic

    def rhs(y, _t):  # acceleration() on Python floats: LSODA calls it ~100 times a solve
        x, u = y.tolist()
        x = max(x, 0.0)
        spent = K * abs(u) ** n * (c_t + c_ch * (x + dl_ch)) + half_rho_e * u * abs(u)
        return (u, (drive - spent) / (rho * (mass + x)))

    times = t_eval[later]
    order = np.argsort(times, kind="stable")
    from scipy.integrate import ODEintWarning, odeint  # imported here: a quasi-steady analysis needs none

    with warnings.catch_warnings():  # a failed integration raises below, with LSODA's message
        warnings.simplefilter("ignore", ODEintWarning)
        y, info = odeint(rhs, (x0, U0), np.concatenate([[t0], times[order]]), rtol=1e-9, atol=(1e-13, 1e-10),
                         h0=min(1e-6 * float(times.max() - t0), 1e-7), mxstep=100000, full_output=True)
    if info["message"] != "Integration successful.":
        raise RuntimeError(f"front ODE with inertia failed: {info['message']}")
    at = np.flatnonzero(later)[order]
    x_out[at], u_out[at] = y[1:, 0], y[1:, 1]
    return x_out, u_out


def channel_pressure(x, U, accel, drive: float, n: float, channel: Channel, tubes: Sequence[Tube],
                     inertia: Inertia):
    """The drop [Pa] over the developed flow in the filled channel, at positions ``x``,
    velocities ``U`` and accelerations ``accel``: what the drive leaves after the column's
    inertia and the kinetic energy, shared by the viscous resistances in proportion,
    (drive − ρ M dU/dt − ½ρEU²) c_ch x / (c_t* + c_ch (x + ΔL_ch)) (module docstring; the
    quasi-steady :func:`frontrheo.rheology.channel_pressure` at ρ = 0 without end corrections)."""
    coef = lumped(n, channel, tubes, inertia)
    x, U = np.asarray(x, float), np.asarray(U, float)
    rho = inertia.density
    viscous = drive - rho * (coef.mass + x) * np.asarray(accel, float) - 0.5 * rho * coef.kinetic * U**2
    return viscous * coef.c_ch * x / (coef.c_t + coef.c_ch * (x + coef.dl_ch))


@dataclass(frozen=True)
class DriveShares:
    """Where the drive goes along a front, as fractions of it at each time: ``inertia``
    (ρ M dU/dt, negative while the column slows), ``kinetic`` (½ρEU²), ``ends`` (the viscous
    end corrections) and ``developed`` (fully developed flow)."""

    inertia: np.ndarray
    kinetic: np.ndarray
    ends: np.ndarray
    developed: np.ndarray

    @property
    def lost(self) -> np.ndarray:
        """The share not spent on fully developed viscous flow: |inertia| + kinetic + ends."""
        return np.abs(self.inertia) + self.kinetic + self.ends


def drive_shares(x, U, accel, drive: float, K: float, n: float, channel: Channel, tubes: Sequence[Tube],
                 inertia: Inertia) -> DriveShares:
    """The shares of the drive along a front at positions ``x``, velocities ``U`` and
    accelerations ``accel`` (of the front itself: on a front of this model the shares add up
    to 1; on a quasi-steady one, 1 plus what the quasi-steady model leaves out)."""
    coef = lumped(n, channel, tubes, inertia)
    plain = lumped(n, channel, tubes, Inertia(inertia.density, 0.0))  # no end corrections
    x, U = np.asarray(x, float), np.asarray(U, float)
    rho = inertia.density
    developed = plain.viscous(x, U, K, n)
    ends = coef.viscous(x, U, K, n) - developed
    kinetic = 0.5 * rho * coef.kinetic * U**2
    return DriveShares(rho * (coef.mass + x) * np.asarray(accel, float) / drive, kinetic / drive, ends / drive,
                       developed / drive)


def reynolds(U, density: float, K: float, n: float, channel: Channel, tubes: Sequence[Tube]):
    """(Re of the channel, Re of each tube) at channel velocity ``U``: ρ U D/η_w with D the
    hydraulic diameter 2 b w/(b + w) (2b without side walls; the tube's 2r) and η_w = K γ̇_wⁿ⁻¹ at the wall shear
    rate of the slit, (2n+1)/(3n) 6U/b, or of the tube, (3n+1)/(4n) 4U_t/r (Metzner–Reed)."""
    b, w = channel.height, channel.width
    U = np.asarray(U, float)
    gamma = (2 * n + 1) / (3 * n) * 6 * U / min(b, w)
    d_h = 2 * b * w / (b + w) if channel.side_walls else 2 * min(b, w)  # a slice: the slit's
    re_ch = density * U * d_h / (K * gamma ** (n - 1))
    re_t = []
    for t in tubes:
        u_t = U * w * b / (np.pi * t.radius**2)
        g_t = (3 * n + 1) / (4 * n) * 4 * u_t / t.radius
        re_t.append(density * u_t * 2 * t.radius / (K * g_t ** (n - 1)))
    return re_ch, re_t


def startup_time(density: float, eta: float, channel: Channel, tubes: Sequence[Tube]) -> float:
    """ρ r²/(8η) [s], the viscous start-up time of the widest tube (ρ b² f/(12η), the
    channel's, without a tube): the time the flow needs to settle after the drive changes."""
    if tubes:
        return density * max(t.radius for t in tubes) ** 2 / (8.0 * eta)
    return density * min(channel.height, channel.width) ** 2 * channel.f / (12.0 * eta)
