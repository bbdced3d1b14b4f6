"""One fluid in one channel at several pressures, fitted together (docs/physics.md "Across
pressures").

Within one recording only drive/η enters x(t) (docs/physics.md "Capillary drive"), so an
unknown capillary pressure p_c and the viscosity cannot be told apart; and a recording spans
only ×1.1–1.6 in shear rate, too little for K and n of a power law. Recordings of the same
fluid and channel at several inlet pressures ΔP_i share η (or K, n) and p_c while each has
its own start: fitting them together,

    x_i(t) = front(t; ΔP_i + p_c, K, n, x0_i)   for every recording i,

separates p_c from η (the drives differ by the known ΔP_i − ΔP_j) and spans the shear rates
of all of them. The front carries the liquid's inertia and the entrance losses
(:mod:`frontrheo.inertia`, at the setups' density, water's without one), or is that of
:mod:`frontrheo.theory` with ``front_model = "quasi-steady"``. The
uncertainties are the fit's standard errors and, as in :mod:`frontrheo.uncertainty`, the
shared inputs' tolerances propagated by re-fitting with each moved by ±u: the channel, the
tubes, the pressure gauge (its tolerance taken as one relative error common to all
recordings, the same gauge) and the temperature (with the tolerance of the fluid's d ln η/dT).
K is quoted at 1 s⁻¹ and, better determined, as the stress at a reference shear rate inside the measured range.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Callable, Sequence

import lmfit
import numpy as np

from . import water
from .config import Setup
from .errors import SetupError
from .fitting import (add_start, failure_reason, fit_newtonian_front, fit_quality, front_model, minimise,
                      standard_error, stress_at_reference, x_weights)
from .inertia import Inertia
from .inertia_check import density_of
from .jsonable import jsonable
from .kinematics import FrontTrace
from .theory import Channel, Tube

FLUIDS = ("newtonian", "power-law")


@dataclass(frozen=True)
class GroupFit:
    """The shared parameters of a pressure series (SI: η [Pa·s] or K [Pa·sⁿ] and n; p_c
    [Pa]; θ [rad] where γ is given), their statistical standard errors (``stderr``) and the
    systematic ones of the shared inputs (``systematic``); the fit's R² over all points and
    per recording; the wall shear rates covered [1/s]; the stress at the reference shear
    rate ``params["gamma_ref"]``; ``curves[i](t)`` the fitted x_i(t)."""

    fluid: str
    pressures: tuple[float, ...]
    params: dict[str, float]
    stderr: dict[str, float]
    systematic: dict[str, float]
    r_squared: float
    r_squared_each: tuple[float, ...]
    shear_rates: tuple[float, float]
    starts: tuple[float, ...]  # each recording's x0 [m] at its first tracked time
    curves: tuple[Callable, ...] = field(repr=False, compare=False)
    failed: str | None = None
    notes: tuple[str, ...] = ()

    def uncertainty(self, name: str) -> float:
        """Combined standard uncertainty of ``name``: statistical and systematic in quadrature."""
        return float(np.hypot(self.stderr.get(name, 0.0), self.systematic.get(name, 0.0)))

    def summary(self) -> dict:
        """JSON keys with units (NaN → None): each shared parameter with ``_stderr``,
        ``_u_systematic`` and ``_u`` (combined) beside it."""
        out: dict = {"fluid": self.fluid, "pressures_Pa": list(self.pressures), "r_squared": self.r_squared,
                     "r_squared_each": list(self.r_squared_each), "gamma_w_min_1_s": self.shear_rates[0],
                     "gamma_w_max_1_s": self.shear_rates[1], "failed": self.failed, "notes": list(self.notes)}
        for key, (name, tail, k) in _KEYS.items():
            if key in self.params:
                out[f"{name}{tail}"] = self.params[key] * k
                if key != "gamma_ref":
                    out.update({f"{name}_stderr{tail}": self.stderr.get(key, np.nan) * k,
                                f"{name}_u_systematic{tail}": self.systematic.get(key, np.nan) * k,
                                f"{name}_u{tail}": self.uncertainty(key) * k})
        return jsonable(out)


#: parameter -> (JSON name, unit suffix, factor from SI)
_KEYS = {"eta": ("eta", "_Pa_s", 1.0), "K": ("K", "_Pa_sn", 1.0), "n": ("n", "", 1.0), "p_c": ("p_c", "_Pa", 1.0),
         "theta": ("contact_angle", "_deg", 180 / np.pi), "gamma_ref": ("gamma_ref", "_1_s", 1.0),
         "tau_ref": ("tau_ref", "_Pa", 1.0), "eta_ref": ("eta_ref", "_Pa_s", 1.0)}


def fit_pressure_series(recordings: Sequence[tuple[FrontTrace, Setup]], fluid: str = "newtonian",
                        capillary: str = "fit", scale_u: float = 0.0, scale_u_each: Sequence[float] | None = None,
                        origins: Sequence[float] | None = None, wall_scaled: Sequence[bool] | None = None) -> GroupFit:
    """Fit the recordings (trace, setup) of one fluid and channel at several pressures
    together (module docstring). ``capillary`` is ``"fit"`` (p_c shared and fitted; at least
    two distinct pressures) or ``"given"`` (p_c from the setups' γ and θ). ``scale_u`` is the
    relative standard uncertainty of the recordings' image scale common to all (one
    microscope), ``scale_u_each`` each recording's own (the scatter of its walls: it moves
    the drives' differences, hence p_c), about ``origins``, the position [m] each trace's x
    is scaled from (the frame's edge; default each setup's inlet offset). ``wall_scaled``
    tells which recordings' scale was read off the walls (default none): their x moves with
    the walls' distance (w, or b of a slice) when its tolerance is propagated, as in a
    recording's own budget."""
    if fluid not in FLUIDS:
        raise SetupError(f"fluid must be one of {', '.join(FLUIDS)}, got {fluid!r}")
    if capillary not in ("fit", "given"):
        raise SetupError(f"capillary must be 'fit' or 'given', got {capillary!r}")
    setups = [s for _, s in recordings]
    _check_series(setups, capillary)
    result = _fit(recordings, fluid, capillary)
    if result.failed:
        return result
    origins = [s.edge_offset for s in setups] if origins is None else list(origins)
    each = [0.0] * len(recordings) if scale_u_each is None else list(scale_u_each)
    walls = [False] * len(recordings) if wall_scaled is None else list(wall_scaled)
    result = replace(result, systematic=_systematic(recordings, fluid, capillary, result, scale_u, each, origins,
                                                    walls))
    combined = {k: result.uncertainty(k) for k in result.params}
    return replace(result, failed=undetermined(result.params, combined, result.pressures, "combined uncertainty"))


def undetermined(values: dict[str, float], errors: dict[str, float], pressures: Sequence[float],
                 what: str = "standard error") -> str | None:
    """Why the shared parameters are not determined by the series, or None: η (K) whose
    ``what`` (``errors``) is as large as itself, n's larger than n, or p_c's larger than the
    smallest drive ΔP_i + p_c (a recording's drive then not known to within itself)."""
    reasons = []
    for key, label in (("eta", "η"), ("K", "K"), ("n", "n")):
        if key in values and not errors.get(key, 0.0) < abs(values[key]):
            unit = {"eta": " Pa·s", "K": " Pa·sⁿ"}.get(key, "")
            reasons.append(f"{label} = {values[key]:.4g} ± {errors.get(key, np.nan):.2g}{unit}")
    drive = min(abs(p + values["p_c"]) for p in pressures)
    if not errors.get("p_c", 0.0) < drive:
        reasons.append(f"p_c = {values['p_c']:.4g} ± {errors['p_c']:.2g} Pa, beyond the smallest drive "
                       f"ΔP + p_c = {drive:.4g} Pa")
    if not reasons:
        return None
    return (f"not determined ({what}s): {'; '.join(reasons)}: the traces do not tell the shared parameters apart "
            "at the pressures given (check each recording's pressure)")


def _check_series(setups: Sequence[Setup], capillary: str) -> None:
    if len(setups) < 2:
        raise SetupError(f"a pressure series needs at least two recordings, got {len(setups)}")
    first = setups[0]
    for s in setups[1:]:
        same = (s.height == first.height and s.width == first.width and s.tubes == first.tubes
                and s.density == first.density and s.front_model == first.front_model
                and s.surface_tension == first.surface_tension
                and s.contact_angle == first.contact_angle)
        if not same:
            raise SetupError("the recordings of a pressure series must share the channel, the tubes, the density "
                             "and the surface tension and contact angle (one fluid, one channel)")
    if any(s.pressure is None for s in setups):
        raise SetupError("every recording of a pressure series needs its inlet pressure")
    if capillary == "fit" and len({s.pressure for s in setups}) < 2:
        raise SetupError("fitting p_c needs recordings at two or more different pressures")


@dataclass(frozen=True)
class _Series:
    """The model of a pressure series: every recording's front x_i(t) in the shared channel
    and tubes from the shared parameters (η in mPa·s, or ln K and n; p_c in Pa) and its own
    start x0_i."""

    recordings: Sequence[tuple[FrontTrace, Setup]]
    pressures: np.ndarray
    fluid: str
    inertia: Inertia | None
    channel: Channel
    tubes: Sequence[Tube]

    def fluid_of(self, p: lmfit.Parameters) -> tuple[float, float]:
        """(K, n) of the parameters (K = η, n = 1 for a Newtonian fluid)."""
        return (p["eta_mPa_s"].value * 1e-3, 1.0) if self.fluid == "newtonian" else (float(np.exp(p["logK"].value)),
                                                                                   p["n"].value)

    def member(self, i: int, p: lmfit.Parameters) -> Callable:
        """x_i(t) of recording ``i`` at the parameters ``p``."""
        tr = self.recordings[i][0]
        model = front_model(self.pressures[i] + p["pc_Pa"].value, self.channel, self.tubes, self.inertia,
                            float(tr.t[0]), None if self.inertia is None else "moving", self.fluid_of)
        q = lmfit.Parameters()
        q.add("x0_mm", value=p[f"x0_{i}_mm"].value)
        for name in p:
            if not name.startswith("x0_"):
                q.add(name, value=p[name].value)
        return lambda tt: model(q, tt)

    def residual(self, p: lmfit.Parameters) -> np.ndarray:
        """The weighted residuals of all recordings, one after the other."""
        return np.concatenate([(self.member(i, p)(tr.t) - tr.x) * x_weights(tr)
                               for i, (tr, _) in enumerate(self.recordings)])


def _fit(recordings, fluid: str, capillary: str, guess: GroupFit | None = None) -> GroupFit:
    """One fit of the series (module docstring), started from ``guess`` (the series' fit
    before an input was moved) or from the recordings' own fits (:func:`_first_guess`)."""
    first = recordings[0][1]
    inertia = None if first.front_model == "quasi-steady" else Inertia(density_of(first)[0])
    pressures = np.array([s.pressure for _, s in recordings], float)
    series = _Series(recordings, pressures, fluid, inertia, first.channel, first.tubes)
    out = minimise(series.residual, _parameters(series, capillary, guess))
    best = out.params
    curves = tuple(series.member(i, best) for i in range(len(recordings)))
    xs = np.concatenate([tr.x for tr, _ in recordings])
    models = np.concatenate([c(tr.t) for c, (tr, _) in zip(curves, recordings)])
    r2, _ = fit_quality(xs, models)
    r2_each = tuple(fit_quality(tr.x, c(tr.t))[0] for c, (tr, _) in zip(curves, recordings))
    values, errors = _shared_estimates(out, series, capillary)
    starts = tuple(best[f"x0_{i}_mm"].value * 1e-3 for i in range(len(recordings)))
    lo, hi = _shear_rate_range(curves, recordings, series.fluid_of(best)[1], series.channel.height)
    values["gamma_ref"], errors["gamma_ref"] = float(np.sqrt(lo * hi)), 0.0
    tau_ref, tau_err = _stress_at(out, fluid, values["gamma_ref"])
    values.update(tau_ref=tau_ref, eta_ref=tau_ref / values["gamma_ref"])
    errors.update(tau_ref=tau_err, eta_ref=tau_err / values["gamma_ref"])
    _add_contact_angle(values, errors, first)
    labels = {"eta_mPa_s": "η [mPa·s]", "logK": "ln K", "n": "n", "pc_Pa": "p_c [Pa]",
              **{f"x0_{i}_q": f"x0 of recording {i + 1} [mm]" for i in range(len(recordings))}}
    notes = [f"wall shear rates {lo:.4g}–{hi:.4g} 1/s (×{hi / lo:.2f}) over {len(recordings)} recordings"]
    if capillary == "given":
        notes.append(f"p_c = {values['p_c']:.4g} Pa from the setups' γ and θ, not fitted")
    failed = failure_reason(out, labels) or undetermined(values, errors, pressures)
    return GroupFit(fluid, tuple(float(p) for p in pressures), values, errors, {}, r2, r2_each, (lo, hi), starts,
                    curves, failed, tuple(notes))


def _first_guess(series: _Series, capillary: str) -> tuple[float, float, list[float]]:
    """First guesses of η (K of a power law), p_c and each recording's start x0 [m], from
    each recording's own Newtonian front fit at the setups' p_c: where p_c is fitted, the
    line ΔP_i = η m_i − p_c through their mobilities m_i = (ΔP_i + p_c)/η_i."""
    p_c0 = series.recordings[0][1].capillary_pressure
    singles = [fit_newtonian_front(tr, p + p_c0 if p + p_c0 > 0 else p, series.channel, series.tubes, series.inertia)
               for (tr, _), p in zip(series.recordings, series.pressures)]
    mobility = np.array([(p + p_c0) / f.params["eta"] for p, f in zip(series.pressures, singles)])
    if capillary == "fit" and np.ptp(mobility) > 0:
        eta0, icpt = np.polyfit(mobility, series.pressures, 1)
        pc_start = -icpt
    else:
        eta0, pc_start = float(np.mean([f.params["eta"] for f in singles])), p_c0
    if not eta0 > 0:
        eta0 = float(np.mean([f.params["eta"] for f in singles]))
    return eta0, pc_start, [f.params["x0"] for f in singles]


def _parameters(series: _Series, capillary: str, guess: GroupFit | None) -> lmfit.Parameters:
    """The fit's parameters at their first values (``guess``'s, or :func:`_first_guess`):
    the fluid's, p_c (fixed unless fitted; above −min ΔP_i, so that every drive stays
    positive) and each recording's start."""
    if guess is not None:
        eta0, pc_start, x0s = guess.params.get("eta", guess.params.get("K")), guess.params["p_c"], guess.starts
    else:
        eta0, pc_start, x0s = _first_guess(series, capillary)
    params = lmfit.Parameters()
    if series.fluid == "newtonian":
        params.add("eta_mPa_s", value=eta0 * 1e3, min=eta0 * 1e-3 * 1e3)
    else:
        params.add("logK", value=np.log(guess.params["K"] if guess is not None else eta0))
        params.add("n", value=guess.params["n"] if guess is not None else 1.0, min=0.1, max=3.0)
    params.add("pc_Pa", value=pc_start, min=-float(series.pressures.min()) * (1 - 1e-6), vary=capillary == "fit")
    for i, x0 in enumerate(x0s):
        add_start(params, f"x0_{i}", x0, np.ptp(series.recordings[i][0].x))
    return params


def _shared_estimates(out: lmfit.minimizer.MinimizerResult, series: _Series,
                      capillary: str) -> tuple[dict[str, float], dict[str, float]]:
    """The shared parameters p_c and η (or K, n) [SI] and their standard errors."""
    best = out.params
    K, n = series.fluid_of(best)
    values = {"p_c": best["pc_Pa"].value}
    errors = {"p_c": standard_error(out, "pc_Pa") if capillary == "fit" else 0.0}
    if series.fluid == "newtonian":
        values["eta"], errors["eta"] = K, standard_error(out, "eta_mPa_s") * 1e-3
    else:
        values.update(K=K, n=n)
        errors.update(K=K * standard_error(out, "logK"), n=standard_error(out, "n"))
    return values, errors


def _shear_rate_range(curves: Sequence[Callable], recordings, n: float, height: float) -> tuple[float, float]:
    """The lowest and highest wall shear rate [1/s] of the fitted fronts in a channel of
    ``height``, at each recording's first and last tracked time."""
    gammas = []
    for c, (tr, _) in zip(curves, recordings):
        u = np.abs(np.gradient(c(tr.t), tr.t))
        gammas.extend((2 * n + 1) / (3 * n) * 6 * u[[0, -1]] / height)
    return float(min(gammas)), float(max(gammas))


def _add_contact_angle(values: dict[str, float], errors: dict[str, float], setup: Setup) -> None:
    """θ [rad] and its standard error from the fitted p_c, where the surface tension is given
    and p_c lies within its range (p_c = 2 γ cos θ (1/b + 1/w))."""
    if setup.surface_tension is None:
        return
    scale = 2 * setup.surface_tension * (1 / setup.height + 1 / setup.width)
    cos = values["p_c"] / scale
    if abs(cos) < 1:
        values["theta"] = float(np.arccos(cos))
        errors["theta"] = errors["p_c"] / (scale * np.sqrt(1 - cos**2))


def _stress_at(out: lmfit.minimizer.MinimizerResult, fluid: str, gamma: float) -> tuple[float, float]:
    """(K γ̇ⁿ, its standard error) [Pa] at ``gamma`` from the fit's covariance."""
    if fluid == "newtonian":
        p = out.params
        return p["eta_mPa_s"].value * 1e-3 * gamma, standard_error(out, "eta_mPa_s") * 1e-3 * gamma
    return stress_at_reference(out, gamma)


#: the shared parameters whose systematic uncertainty is propagated
_SHARED = ("eta", "K", "n", "p_c", "theta", "tau_ref", "eta_ref")


def _systematic(recordings, fluid: str, capillary: str, base: GroupFit, scale_u: float, scale_u_each: list[float],
                origins: list[float], wall_scaled: list[bool]) -> dict[str, float]:
    """The shared inputs' contributions in quadrature (module docstring): each moved by ±u
    and the series fitted again from ``base``; moving the walls' distance (w, or b of a
    slice) also stretches the x of the recordings scaled by it (``wall_scaled``) about their
    ``origins``, the two fully correlated as in :mod:`frontrheo.uncertainty`."""
    first = recordings[0][1]
    tol = first.tolerances

    def setups(change: Callable[[Setup, float], Setup]) -> Callable[[float], list]:
        return lambda d: [(tr, change(s, d)) for tr, s in recordings]

    def stretched(factors: Sequence[float]) -> list:
        return [(FrontTrace(tr.frame, tr.t, o + (tr.x - o) * f, tr.x_err * f), s)
                for (tr, s), o, f in zip(recordings, origins, factors)]

    def dimension(key: str) -> Callable[[float], list]:
        def move(d):
            scaled = [walls and (key == "width") == s.side_walls for walls, (_, s) in zip(wall_scaled, recordings)]
            moved = stretched([1 + d / getattr(s, key) if w else 1.0 for w, (_, s) in zip(scaled, recordings)])
            return [(tr, replace(s, **{key: getattr(s, key) + d})) for tr, s in moved]
        return move

    moves: list[tuple[float, Callable[[float], list]]] = [(tol[key], dimension(key)) for key in ("height", "width")
                                                          if tol.get(key)]
    for i, t in enumerate(first.tubes):
        for what in ("length", "radius"):
            if tol.get(f"tube{i}_{what}"):
                moves.append((tol[f"tube{i}_{what}"], setups(lambda s, d, i=i, what=what: replace(
                    s, tubes=tuple(Tube(tt.length + d * (what == "length") * (j == i),
                                        tt.radius + d * (what == "radius") * (j == i)) for j, tt in enumerate(s.tubes))))))
    if tol.get("pressure"):  # one gauge: the first recording's relative tolerance for all
        rel = tol["pressure"] / first.pressure
        moves.append((rel, setups(lambda s, d: replace(s, pressure=s.pressure * (1 + d)))))
    if capillary == "given":
        for key in ("surface_tension", "contact_angle"):
            if tol.get(key):
                moves.append((tol[key], setups(lambda s, d, key=key: replace(s, **{key: getattr(s, key) + d}))))
    stretch = []  # x about each trace's origin stretched by a scale error: all traces, then each alone
    if scale_u:
        stretch.append([scale_u] * len(recordings))
    stretch.extend([u if j == i else 0.0 for j in range(len(recordings))] for i, u in enumerate(scale_u_each) if u)
    moves.extend((1.0, lambda d, e=e: stretched([1 + d * x for x in e])) for e in stretch)
    total = {k: 0.0 for k in _SHARED if k in base.params}
    for u, move in moves:
        ends = [_fit(move(d), fluid, capillary, guess=base).params for d in (u, -u)]
        for k in total:
            if k in ends[0] and k in ends[1]:
                total[k] += (0.5 * (ends[0][k] - ends[1][k])) ** 2
    if first.temperature is not None and tol.get("temperature"):
        c = first.viscosity_tc if first.viscosity_tc is not None else \
            water.viscosity_temperature_coefficient(first.temperature)
        u_c = tol.get("viscosity_tc", 0.0)  # the coefficient's own: δη = η δc δT (frontrheo.uncertainty)
        for k in ("eta", "K", "tau_ref", "eta_ref"):
            if k in total:
                total[k] += (c**2 + u_c**2) * (base.params[k] * tol["temperature"]) ** 2
    return {k: float(np.sqrt(v)) for k, v in total.items()}
