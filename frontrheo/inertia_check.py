"""How much of the drive a front spends on inertia and entrance losses, and what that does
to the quasi-steady fit (docs/physics.md "Inertia and entrance").

They are estimated along the quasi-steady fit at the liquid's density (``--density``, or
water's); where they take more than :data:`SHARE_MODELLED` of the drive, the front fits
model them (:mod:`frontrheo.inertia`) and the quasi-steady fit is kept beside to say how
far off it would be; below it the quasi-steady model is exact to within that share.
Reported: the Reynolds numbers of the channel and the tubes at the fastest tracked point,
the start-up time ρr²/(8η) against the analysed window, and the shares of the drive.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import water
from .config import Setup
from .inertia import Inertia, drive_shares, reynolds, startup_time

#: above this share of the drive spent on inertia and entrance, the summary warns
SHARE_WARNING = 0.01
#: above this share (at most over the analysed window), the front fits model them
SHARE_MODELLED = 1e-3


def density_of(setup: Setup) -> tuple[float, str]:
    """The density [kg/m³] used, and where it comes from: given, or water's at the
    temperature given (20 °C without one)."""
    if setup.density is not None:
        return setup.density, "given"
    temperature = setup.temperature if setup.temperature is not None else water.DEFAULT_TEMPERATURE
    return water.density(temperature), f"water's at {temperature - 273.15:.4g} °C, the default"


@dataclass(frozen=True)
class InertiaCheck:
    """Inertia and entrance along one fitted front (see the module docstring); shares are
    fractions of the drive, averaged over the analysed window in time, or their maximum."""

    density: float
    density_source: str
    modelled: bool
    reynolds_channel: float
    reynolds_tube: float | None
    startup_time: float
    window: float
    share_mean: float
    share_max: float
    inertia_max: float
    kinetic_mean: float
    ends_mean: float
    quasi_steady_bias: float  # the quasi-steady fit's η (at the mean wall shear rate) over this one's, − 1
    quasi_steady_n_shift: float | None = None  # n of the quasi-steady fit − n (power law)

    def notes(self) -> list[str]:
        """What the summary says about inertia and entrance."""
        re_t = "" if self.reynolds_tube is None else f", {self.reynolds_tube:.3g} in the tube"
        head = (f"inertia and entrance: Re {self.reynolds_channel:.3g} in the channel{re_t} (fastest tracked point); "
                f"start-up time {self.startup_time * 1e3:.3g} ms against the {self.window * 1e3:.3g} ms analysed; "
                f"they take {self.share_mean:.2%} of the drive on average ({self.share_max:.2%} at most: inertia "
                f"{self.inertia_max:.2%}, kinetic energy {self.kinetic_mean:.2%}, end corrections {self.ends_mean:.2%})")
        if self.modelled:
            head += f", modelled (ρ = {self.density:.4g} kg/m³, {self.density_source})"
        else:
            head += (f", estimated at ρ = {self.density:.4g} kg/m³ ({self.density_source}): not modelled "
                     f"(the quasi-steady η (K) reads about {self.quasi_steady_bias:+.2%} off)")
        if self.share_mean <= SHARE_WARNING:
            return [head]
        if not self.modelled:  # the quasi-steady model asked for
            return [head, f"warning: inertia and entrance take more than {SHARE_WARNING:.0%} of the drive: the "
                          f"quasi-steady η (K) reported reads about {self.quasi_steady_bias:+.1%} off if the liquid "
                          "carries them (--front-model auto fits them), not in a video of an sph run with the "
                          "quasi-steady inlet, which leaves the tube's out (its sidecar asks for this model)"]
        shift = "" if self.quasi_steady_n_shift is None else f" and n by {self.quasi_steady_n_shift:+.3f}"
        return [head, f"warning: inertia and entrance take more than {SHARE_WARNING:.0%} of the drive: the "
                      f"quasi-steady fit would be off by {self.quasi_steady_bias:+.1%} in η (K){shift}"]

    def summary(self) -> dict:
        """summary.json keys (units in the names)."""
        return {"density_kg_m3": self.density, "density_source": self.density_source,
                "inertia_modelled": self.modelled, "reynolds_channel": self.reynolds_channel,
                "reynolds_tube": self.reynolds_tube, "startup_time_s": self.startup_time,
                "window_s": self.window, "inertia_entrance_share_mean": self.share_mean,
                "inertia_entrance_share_max": self.share_max, "inertia_share_max": self.inertia_max,
                "kinetic_share_mean": self.kinetic_mean, "end_correction_share_mean": self.ends_mean,
                "quasi_steady_bias": self.quasi_steady_bias, "quasi_steady_n_shift": self.quasi_steady_n_shift}


def check_inertia(setup: Setup, t, curve, K: float, n: float, quasi_steady: tuple[float, float] | None,
                  modelled: bool = False) -> InertiaCheck:
    """Inertia and entrance along the fitted front ``curve(t)`` of fluid (K, n) over the
    analysed times ``t``; ``modelled``: that fit models them. ``quasi_steady`` is (K, n) of
    the quasi-steady fit beside one with inertia, whose bias then compares the viscosities
    K γ̇ⁿ⁻¹ of the two fits at the mean wall shear rate; without it (``curve`` is the
    quasi-steady fit, or the one beside failed) the quasi-steady error is estimated from
    the shares: K/K_true ≈ 1/(1 − share) at the mean share."""
    rho, source = density_of(setup)
    ch, tubes, drive = setup.channel, setup.tubes, setup.drive
    tg = np.linspace(t[0], t[-1], 400)
    x = curve(tg)
    U = np.gradient(x, tg)
    shares = drive_shares(x, U, np.gradient(U, tg), drive, K, n, ch, tubes, Inertia(rho))
    lost = shares.lost
    re_ch, re_t = reynolds(U.max(), rho, K, n, ch, tubes)
    eta_w = K * ((2 * n + 1) / (3 * n) * 6 * U.max() / ch.height) ** (n - 1)  # the wall viscosity, fastest
    if quasi_steady is None:
        bias, n_shift = 1.0 / (1.0 - float(np.mean(lost))) - 1.0, None
    else:  # the two fits' viscosities at the window's mean wall shear rate
        gamma = (2 * n + 1) / (3 * n) * 6 * float(np.mean(U)) / ch.height
        (K_qs, n_qs) = quasi_steady
        bias = K_qs * gamma ** (n_qs - 1) / (K * gamma ** (n - 1)) - 1.0
        n_shift = None if n == 1.0 and n_qs == 1.0 else n_qs - n
    return InertiaCheck(rho, source, modelled or quasi_steady is not None, float(re_ch), max(re_t) if re_t else None,
                        startup_time(rho, eta_w, ch, tubes), float(t[-1] - t[0]), float(np.mean(lost)),
                        float(np.max(lost)), float(np.max(np.abs(shares.inertia))), float(np.mean(shares.kinetic)),
                        float(np.mean(shares.ends)), bias, n_shift)


def inertia_needed(setup: Setup, t, curve, K: float, n: float) -> Inertia | None:
    """The :class:`~frontrheo.inertia.Inertia` the front fits model, or None: estimated along
    the quasi-steady front ``curve(t)`` of fluid (K, n), inertia and entrance are modelled
    where they take more than :data:`SHARE_MODELLED` of the drive at some point of the window."""
    check = check_inertia(setup, t, curve, K, n, None)
    return Inertia(check.density) if check.share_max > SHARE_MODELLED else None
