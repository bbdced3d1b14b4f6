"""Lumped theory of a liquid front filling a rectangular microchannel through a tube.

Pure functions of SI floats (or numpy arrays). Equations are those of
``docs/physics.md`` (sections "Rectangular channel and tube resistances",
"Front dynamics", "Power-law fluid", "Washburn"), not the thesis' printed forms.

Conventions
-----------
* ``x`` is the front position measured from the channel inlet, ``U = dx/dt`` the mean
  velocity of the liquid column in the channel, ``Q = w b U``.
* ``drive`` is the total driving pressure ``ΔP + p_c`` (inlet gauge pressure plus the
  signed capillary pressure of :func:`capillary_pressure`).
* A fluid is a power law ``τ = K γ̇ⁿ``; a Newtonian fluid is ``K = η, n = 1``.
* Channel flow of a power-law fluid is the slit law at the flow rate Q/φ(α, n), with
  φ(α, n) = Q_rect/Q_slit the exact factor of power-law flow in a rectangular duct at the
  same pressure gradient (:func:`flow_factor`, tabulated from a 2-D solve by
  :mod:`frontrheo.duct`; docs/physics.md "Power-law flow in a rectangular duct"). At n = 1,
  φ is the Newtonian side-wall factor f(α) of :func:`aspect_factor` (thesis Eq. 2.39).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .duct import flow_factor_ratio
from .errors import SetupError


@dataclass(frozen=True)
class Channel:
    """Straight rectangular channel: ``height`` b and ``width`` w in m (b ≤ w is not
    required; α is always the smaller over the larger side). ``side_walls`` False is a 2-D
    slice of it (sph2d): a channel without side walls, whose flow is the slit's (f = 1, its
    entrance that of plates) while its tubes still carry Q = w b U (docs/physics.md "The
    channel scene")."""

    height: float
    width: float
    side_walls: bool = True

    def __post_init__(self):
        for name in ("height", "width"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise SetupError(f"channel {name} must be positive, got {value!r} m")
        if not isinstance(self.side_walls, bool):  # "false" would be truthy: the walls' f(α) kept
            raise SetupError(f"side_walls must be true or false, got {self.side_walls!r}")

    @property
    def alpha(self) -> float:
        """Aspect ratio α = min(b, w)/max(b, w) ≤ 1."""
        return min(self.height, self.width) / max(self.height, self.width)

    @property
    def f(self) -> float:
        """Aspect-ratio factor f(α) of :func:`aspect_factor` (Newtonian, φ at n = 1); 1 without side walls."""
        return aspect_factor(self.alpha) if self.side_walls else 1.0

    def flow_factor(self, n: float) -> float:
        """Power-law duct factor φ(α, n) of :func:`flow_factor`; 1 without side walls."""
        return flow_factor(self.alpha, n) if self.side_walls else 1.0


@dataclass(frozen=True)
class Tube:
    """One inlet tube segment: ``length`` L and inner ``radius`` r in m."""

    length: float
    radius: float

    def __post_init__(self):
        if not (np.isfinite(self.length) and self.length >= 0):
            raise SetupError(f"tube length must be ≥ 0, got {self.length!r} m")
        if not (np.isfinite(self.radius) and self.radius > 0):
            raise SetupError(f"tube radius must be positive, got {self.radius!r} m")


def aspect_factor(alpha: float, terms: int = 50) -> float:
    """Exact aspect-ratio factor of laminar flow in a rectangular duct.

    f(α) = 1 − (192 α / π⁵) Σ_{k odd} tanh(kπ/(2α)) / k⁵   (docs/physics.md)

    f(0.15) = 0.90546, f(0.30) = 0.81094, f(1) = 0.42173. The thesis' 1 − 0.63 α is within
    0.01 % for α ≤ 0.3 and 12 % off for a square duct.
    """
    if not 0 < alpha <= 1:
        raise SetupError(f"aspect ratio must be in (0, 1], got {alpha!r}")
    k = np.arange(1, 2 * terms, 2, dtype=float)
    return float(1.0 - 192.0 * alpha / np.pi**5 * np.sum(np.tanh(k * np.pi / (2 * alpha)) / k**5))


def flow_factor(alpha: float, n: float) -> float:
    """φ(α, n) = Q_rect/Q_slit of a power-law fluid of flow index n in a rectangular duct of
    aspect ratio α, against the slit of the same height at the same pressure gradient.

    f(α) exactly at n = 1; otherwise f(α) ψ(α, n) with ψ = φ/f interpolated from the 2-D
    solve's table (:func:`frontrheo.duct.flow_factor_ratio`, n in 0.1 … 4, any α; a flow
    index outside the table is refused). φ(0.15, 0.6) = 0.8697, φ(0.3, 0.6) = 0.7401 where
    f = 0.9055 and 0.8109: a shear-thinning fluid feels the side walls more.
    """
    f = aspect_factor(alpha)
    return f if n == 1 else f * flow_factor_ratio(alpha, n)


def channel_resistance(eta: float, x, channel: Channel):
    """Hydraulic resistance of a channel length ``x``: R_ch = 12 η x / (w b³ f(α)) [Pa·s/m³]."""
    return 12.0 * eta * np.asarray(x, float) / (channel.width * channel.height**3 * channel.f)


def tube_resistance(eta: float, tubes: Sequence[Tube]) -> float:
    """Hydraulic resistance of the tube segments: R_tube = Σ 8 η L_i / (π r_i⁴) [Pa·s/m³]."""
    return float(sum(8.0 * eta * t.length / (np.pi * t.radius**4) for t in tubes))


def capillary_pressure(surface_tension: float, contact_angle: float, channel: Channel) -> float:
    """Signed capillary pressure of the meniscus, p_c = 2 γ cos θ (1/b + 1/w) [Pa].

    Positive for a wetting liquid (θ < 90°): it adds to the inlet pressure. Water in a
    150 µm × 1 mm channel: +956 Pa at θ = 30°, −378 Pa at θ = 110°.
    """
    return 2.0 * surface_tension * np.cos(contact_angle) * (1.0 / channel.height + 1.0 / channel.width)


def resistance_coefficients(n: float, channel: Channel, tubes: Sequence[Tube]) -> tuple[float, float]:
    """(c_t, c_ch) such that the total pressure drop is K Uⁿ (c_t + c_ch x).

    Channel (the slit at Q/φ):        ΔP_ch = (K x / φⁿ) ((2n+1)/n · U)ⁿ (2/b)ⁿ⁺¹,  φ = φ(α, n)
    Tube i, U_i = Q/(π r_i²):         ΔP_i  = (2 K L_i / r_i) ((3n+1)/n · U_i / r_i)ⁿ
    Both scale with Qⁿ at the same Q, so the front ODE keeps a closed form for any n.
    For n = 1: c_ch = 12/(b² f), c_t = 8 w b Σ L_i/(π r_i⁴) (docs/physics.md "Front dynamics").
    """
    if not n > 0:
        raise SetupError(f"flow index n must be positive, got {n!r}")
    b, w = channel.height, channel.width
    c_ch = ((2 * n + 1) / n) ** n * (2.0 / b) ** (n + 1) / channel.flow_factor(n) ** n
    c_t = sum(
        (2.0 * t.length / t.radius) * ((3 * n + 1) / n * w * b / (np.pi * t.radius**3)) ** n
        for t in tubes
    )
    return float(c_t), float(c_ch)


def pressure_drops(U, x, K: float, n: float, channel: Channel, tubes: Sequence[Tube]):
    """Pressure drops (tube, channel) in Pa at column velocity ``U`` (m/s) and front ``x`` (m)."""
    c_t, c_ch = resistance_coefficients(n, channel, tubes)
    scale = K * np.abs(np.asarray(U, float)) ** n
    return scale * c_t, scale * c_ch * np.asarray(x, float)


def front_velocity(x, drive: float, K: float, n: float, channel: Channel, tubes: Sequence[Tube]):
    """Front velocity dx/dt = (drive / (K (c_t + c_ch x)))^(1/n) at position ``x`` [m/s]."""
    _check_drive(drive)
    return column_velocity(x, drive, K, n, resistance_coefficients(n, channel, tubes))


def column_velocity(x, drive: float, K: float, n: float, coefficients: tuple[float, float]):
    """dx/dt [m/s] at ``x`` of the column whose drop is K Uⁿ (c_t + c_ch x), ``coefficients``
    (c_t, c_ch) (:func:`resistance_coefficients`, or a 2-D slice's)."""
    c_t, c_ch = coefficients
    return (drive / (K * (c_t + c_ch * np.asarray(x, float)))) ** (1.0 / n)


def front_position(t, drive: float, K: float, n: float, channel: Channel,
                   tubes: Sequence[Tube] = (), x0: float = 0.0, t0: float = 0.0):
    """Closed-form front position x(t) [m] of a power-law (or Newtonian, n = 1) fluid.

    Integrating (c_t + c_ch x)^(1/n) dx = (drive/K)^(1/n) dt with p = 1 + 1/n:

        x(t) = ([ (c_t + c_ch x0)ᵖ + p c_ch (drive/K)^(1/n) (t − t0) ]^(1/p) − c_t) / c_ch

    For n = 1 this is docs/physics.md's x(t) = [−A + sqrt((A + B x0)² + 2 B drive (t − t0)/(η b w))]/B
    (the corrected thesis Eq. 2.37); without a tube and x0 = 0 it is
    x = [((n+1)/n) C t]^(n/(n+1)), C = φ(α, n) n/(2n+1) (b/2)^(1+1/n) (drive/K)^(1/n).
    Times before the front could have left x = 0 give 0.
    """
    _check_drive(drive)
    return column_position(t, drive, K, n, resistance_coefficients(n, channel, tubes), x0, t0)


def column_position(t, drive: float, K: float, n: float, coefficients: tuple[float, float],
                    x0: float = 0.0, t0: float = 0.0):
    """:func:`front_position` of the column with the ``coefficients`` (c_t, c_ch)."""
    c_t, c_ch = coefficients
    p = 1.0 + 1.0 / n
    start = np.float64(max(c_t + c_ch * x0, 0.0))  # a start behind the inlet (x0 < −L_eq) is clamped to it
    # numpy floats, not Python's: a fit's trial (K, n) far out of range gives an infinite or
    # NaN x (which the fit steps back from), where Python's power raises OverflowError
    with np.errstate(over="ignore", invalid="ignore"):
        base = start**p + p * c_ch * np.float64(drive / K) ** (1.0 / n) * (np.asarray(t, float) - t0)
        return (np.maximum(base, c_t**p) ** (1.0 / p) - c_t) / c_ch


def front_time(x, drive: float, K: float, n: float, channel: Channel,
               tubes: Sequence[Tube] = (), x0: float = 0.0, t0: float = 0.0):
    """Inverse of :func:`front_position`: the time [s] at which the front reaches ``x``."""
    _check_drive(drive)
    return column_time(x, drive, K, n, resistance_coefficients(n, channel, tubes), x0, t0)


def column_time(x, drive: float, K: float, n: float, coefficients: tuple[float, float],
                x0: float = 0.0, t0: float = 0.0):
    """:func:`front_time` of the column with the ``coefficients`` (c_t, c_ch)."""
    c_t, c_ch = coefficients
    p = 1.0 + 1.0 / n
    lhs = (c_t + c_ch * np.asarray(x, float)) ** p - (c_t + c_ch * x0) ** p
    return t0 + lhs / (p * c_ch * (drive / K) ** (1.0 / n))


def integrate_front(t_eval, drive: float, K: float, n: float, channel: Channel,
                    tubes: Sequence[Tube] = (), x0: float = 0.0, t0: float = 0.0):
    """Numerical solution of the front ODE, for checking :func:`front_position` and for
    drives that vary in time: ``drive`` may be a callable ``drive(t)`` [Pa].

    Solves dx/dt = front_velocity(x) with scipy's LSODA, starting at (t0, x0).
    """
    drive_at = drive if callable(drive) else (lambda _t: drive)

    def rhs(t, y):
        return [front_velocity(max(y[0], 0.0), drive_at(t), K, n, channel, tubes)]

    t_eval = np.asarray(t_eval, float)
    from scipy.integrate import solve_ivp  # imported here: analyze needs only the closed forms

    sol = solve_ivp(rhs, (t0, float(t_eval.max())), [x0], t_eval=t_eval, method="LSODA",
                    rtol=1e-10, atol=1e-14)
    if not sol.success:
        raise RuntimeError(f"front ODE integration failed: {sol.message}")
    return sol.y[0]


def equivalent_tube_length(channel: Channel, tubes: Sequence[Tube], n: float = 1.0) -> float:
    """L_eq = c_t/c_ch [m]: the channel length with the tube's pressure drop, at flow index n
    (independent of K; A/B at n = 1).

    x² + 2 L_eq x = f b² drive t/(6 η) (n = 1, x0 = 0). The tube dominates (constant velocity)
    while x ≪ L_eq; the channel dominates (x ∝ t^½ for n = 1) when x ≫ L_eq.
    """
    c_t, c_ch = resistance_coefficients(n, channel, tubes)
    return c_t / c_ch


def washburn_channel(t, surface_tension: float, contact_angle: float, channel: Channel, eta: float):
    """Capillary filling of the rectangular channel with no imposed pressure or tube [m].

    x² = f(α) b² p_c t / (6 η) = f(α) (1 + α) γ b cos θ t / (3 η): the parallel-plate law
    x² = γ b cos θ t / (3 η) of docs/physics.md with the side-wall factor f(α) and the side
    walls' share (1 + α) of the capillary pressure (α = b/w).
    """
    drive = capillary_pressure(surface_tension, contact_angle, channel)
    return front_position(t, drive, eta, 1.0, channel)


def _check_drive(drive: float) -> None:
    if not drive > 0:
        raise SetupError(
            f"driving pressure ΔP + p_c must be positive, got {drive:.4g} Pa "
            "(the meniscus would hold the liquid back)")
