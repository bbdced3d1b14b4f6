"""Global fits of the front and the flow curve, with lmfit.

* :func:`fit_newtonian_front` — η from the closed-form x(t) (docs/physics.md "Front dynamics").
* :func:`fit_power_law_front` — K, n from the power-law front, tube included
  (:func:`frontrheo.theory.front_position`).
* :func:`fit_flow_curve` — K, n from the segments' τ_w against γ̇_a.
* :func:`fit_front_exponent` — the free exponent x = A (t − t0)^m of thesis §5.3, with
  n = m/(1 − m) when the tube is negligible (docs/physics.md "Power-law fluid").

The thesis writes the closed form with both t0 and x0; they are one degree of freedom
together (any point of the same curve), so t0 is fixed at the first tracked time and x0
is fitted. Fit quality is R² and the MSE [m²] of x against the fitted model, as in thesis
Tables 6.2–6.3. A fit that did not converge, has a parameter at one of its bounds (the best
model lies outside the range allowed) or has undefined standard errors (the data do not
determine every parameter) says why in ``FitResult.failed``; its values are not estimates.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Callable, Sequence

import lmfit
import numpy as np

from .inertia import Inertia, integrate, startup_time
from .kinematics import FrontTrace
from .rheology import newtonian_viscosity
from .theory import Channel, Tube, equivalent_tube_length, front_position, front_time

#: flow-index bounds of the power-law front fit (inside frontrheo.duct's table, 0.1 … 4)
N_BOUNDS = (0.1, 3.0)
#: a flow curve whose shear rates span less than this factor gets a note: its K is extrapolated
MIN_SHEAR_RATE_SPAN = 1.5


@dataclass(frozen=True)
class FitResult:
    """Best-fit parameters (SI) with standard errors and the fit's quality.

    ``r_squared`` and ``mse`` (in the data's units squared, m² for x(t)) compare the data
    with the fitted model; ``curve`` evaluates the model at new abscissae. ``failed`` is
    None for a usable fit, otherwise the reason it is not one (see the module docstring);
    ``notes`` are caveats that leave the fit usable.
    """

    name: str
    params: dict[str, float]
    stderr: dict[str, float]
    r_squared: float
    mse: float
    n_points: int
    curve: Callable[[np.ndarray], np.ndarray] = field(repr=False, compare=False)
    failed: str | None = None
    notes: tuple[str, ...] = ()


def fit_quality(y, model) -> tuple[float, float]:
    """(R², MSE) of data ``y`` against ``model``: R² = 1 − Σ(y − model)²/Σ(y − ȳ)²,
    MSE = mean (y − model)² in the data's units squared (thesis Tables 5.1–6.3)."""
    resid = y - model
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - float(np.sum(resid**2)) / ss_tot if ss_tot > 0 else np.nan
    return r2, float(np.mean(resid**2))


def minimise(residual: Callable, params: lmfit.Parameters) -> lmfit.minimizer.MinimizerResult:
    """The least-squares fit every fit of frontrheo makes (lmfit's Levenberg–Marquardt):
    ``residual(p)`` with its non-finite entries (a model pushed out of its domain by a trial
    step) replaced by a penalty 1e6 times the largest residual at the start (at least 1e6),
    so that the fit steps back instead of aborting or settling there (weighted residuals
    of an exact simulated trace reach 1e7 and more)."""
    penalty = []

    def penalised(p):
        r = np.asarray(residual(p), float)
        finite = np.isfinite(r)
        if not penalty:
            penalty.append(1e6 * max(float(np.max(np.abs(r[finite]), initial=0.0)), 1.0))
        return np.where(finite, r, penalty[0])

    return lmfit.minimize(penalised, params)


#: a reduced χ² below this means residuals far below the stated errors: data the model passes through
EXACT_REDCHI = 1e-6


def standard_error(out: lmfit.minimizer.MinimizerResult, name: str) -> float:
    """The standard error of parameter ``name``: NaN where it is undefined (no degree of
    freedom left, or no covariance), 0 where lmfit gave none because the model passes
    through every point (exact data, such as a lumped trace); inflated for serially
    correlated residuals (:func:`error_inflation`)."""
    if out.nfree <= 0:
        return np.nan
    p = out.params[name]
    if p.stderr is None:
        return 0.0 if out.redchi < EXACT_REDCHI else np.nan
    return float(p.stderr) * error_inflation(out)


def error_inflation(out: lmfit.minimizer.MinimizerResult) -> float:
    """√((1 + ρ₁)/(1 − ρ₁)), ρ₁ the lag-1 autocorrelation of the residuals (in their order:
    time, or position along the channel), clipped to [0, 0.98]: the factor by which serially
    correlated errors (a tracker's sub-pixel bias that drifts along the channel, a model that
    misses a trend) widen a least-squares standard error, after an AR(1) model of them. lmfit's
    errors assume independent residuals; a front's residuals rarely are."""
    r = np.asarray(out.residual, float)
    if r.size < 3 or not np.any(r):
        return 1.0
    rho = float(np.clip(np.sum(r[:-1] * r[1:]) / np.sum(r * r), 0.0, 0.98))
    return float(np.sqrt((1 + rho) / (1 - rho)))


def failure_reason(out: lmfit.minimizer.MinimizerResult, labels: dict[str, str]) -> str | None:
    """Why the fit ``out`` is not usable, or None; ``labels`` name the fitted parameters for
    the message.

    A parameter counts as at a bound within 1e-6 of the bounded range (of the bound's own
    size for a one-sided bound): lmfit maps bounded parameters through sin or sqrt, so an
    optimum beyond a bound ends on it, with an error bar that means nothing. A standard error
    that is undefined (:func:`standard_error`: no degrees of freedom left, or no covariance from data
    the model does not pass through exactly) fails the fit too.
    """
    if not out.success:
        return f"the fit did not converge: {out.message}"
    for name, p in out.params.items():
        if not p.vary:
            continue
        for side, bound in (("lower", p.min), ("upper", p.max)):
            if not np.isfinite(bound):
                continue
            scale = p.max - p.min if np.isfinite(p.max - p.min) else abs(bound)
            if abs(p.value - bound) <= 1e-6 * scale:
                return f"{labels[name]} = {p.value:.4g} is at its {side} bound {bound:.4g}"
    bad = [labels[name] for name, p in out.params.items()
           if p.vary and not np.isfinite(standard_error(out, name))]
    if bad:
        return f"undefined standard errors for {', '.join(bad)}: the data do not determine the fit"
    return None


def x_weights(trace: FrontTrace) -> np.ndarray:
    return 1.0 / np.maximum(trace.x_err, 1e-3 * np.median(trace.x_err) + 1e-12)


def fit_newtonian_front(trace: FrontTrace, drive: float, channel: Channel, tubes: Sequence[Tube] = (),
                        inertia: Inertia | None = None, guess: FitResult | None = None) -> FitResult:
    """Fit η [Pa·s] and the start of the Newtonian front to the trace (t0 = first time).

    Quasi-steady (``inertia`` None): the closed form, with x0 at t0 fitted. With ``inertia``
    the front of :func:`frontrheo.inertia.integrate`, started either on its slow manifold at
    (t0, x0) or from rest at the inlet at t0 − Δt, whichever fits better (:func:`_inertial_start`).
    ``guess`` (an earlier fit of the same kind) seeds the parameters and the start.
    """
    x, t = trace.x, trace.t
    if guess is not None:
        eta0 = guess.params["eta"]
    else:
        v_mean = (x[-1] - x[0]) / (t[-1] - t[0])
        eta0 = float(newtonian_viscosity(v_mean, 0.5 * (x[0] + x[-1]), drive, channel, tubes))
    params = lmfit.Parameters()
    # fitted in mPa·s and mm so that the parameters are of order one
    params.add("eta_mPa_s", value=eta0 * 1e3, min=eta0 * 1e3 * 1e-3)
    labels = {"eta_mPa_s": "η [mPa·s]"}
    return _front_fit("newtonian front", trace, drive, channel, tubes, inertia, guess, params, labels,
                      lambda p: (p["eta_mPa_s"].value * 1e-3, 1.0), {"eta": ("eta_mPa_s", 1e-3)})


def fit_power_law_front(trace: FrontTrace, drive: float, channel: Channel,
                        tubes: Sequence[Tube] = (), K0: float | None = None, n0: float = 1.0,
                        inertia: Inertia | None = None, guess: FitResult | None = None) -> FitResult:
    """Fit K [Pa·sⁿ], n and the start of the power-law front (tube included), t0 = first time;
    n within :data:`N_BOUNDS`. ``inertia`` and ``guess`` as in :func:`fit_newtonian_front`."""
    x, t = trace.x, trace.t
    if guess is not None:
        K0, n0 = guess.params["K"], guess.params["n"]
    elif K0 is None:
        v_mean = (x[-1] - x[0]) / (t[-1] - t[0])
        K0 = float(newtonian_viscosity(v_mean, 0.5 * (x[0] + x[-1]), drive, channel, tubes))
    params = lmfit.Parameters()
    params.add("logK", value=np.log(K0))
    params.add("n", value=n0, min=N_BOUNDS[0], max=N_BOUNDS[1])
    labels = {"logK": "ln K", "n": "n"}
    result = _front_fit("power-law front", trace, drive, channel, tubes, inertia, guess, params, labels,
                        lambda p: (float(np.exp(p["logK"].value)), p["n"].value), {"n": ("n", 1.0)})
    K = float(np.exp(result.params.pop("logK")))
    K_err = K * result.stderr.pop("logK")
    return replace(result, params={"K": K, **result.params}, stderr={"K": K_err, **result.stderr})


#: how an inertial front starts: already moving on its slow manifold at the first tracked
#: point, or from rest at the inlet (the drive applied with the liquid standing there)
STARTS = ("moving", "rest")


def _front_fit(name: str, trace: FrontTrace, drive: float, channel: Channel, tubes: Sequence[Tube],
               inertia: Inertia | None, guess: FitResult | None, params: lmfit.Parameters,
               labels: dict[str, str], fluid: Callable, reported: dict[str, tuple[str, float]]) -> FitResult:
    """The front fit shared by the Newtonian and power-law fits: ``params`` hold the fluid's
    parameters, ``fluid(p)`` gives (K, n) from them, ``reported`` maps result names to a
    parameter and its factor to SI. The start (x0 at t0, or Δt before t0 from rest) is added
    here; with inertia both starts are fitted and the better one (lower χ²) kept."""
    t, x, w = trace.t, trace.x, x_weights(trace)
    t0 = float(t[0])
    if inertia is None:
        starts = [None]
    elif guess is not None:
        starts = ["rest" if "t_start" in guess.params else "moving"]
    else:
        starts = list(STARTS)
    best_out = None
    for start in starts:
        p = params.copy()
        if start == "rest":
            dt_guess = guess.params["t0"] - guess.params["t_start"] if guess is not None and "t_start" in guess.params \
                else _rest_lead(trace, drive, channel, tubes, inertia, fluid(p))
            p.add("lead_ms", value=dt_guess * 1e3, min=0.0)
            labels_s = {**labels, "lead_ms": "t0 − t_start [ms]"}
        else:
            x0 = guess.params["x0"] if guess is not None and "x0" in guess.params else x[0]
            add_start(p, "x0", x0, np.ptp(x))
            labels_s = {**labels, "x0_q": "x0 [mm]"}
        model = front_model(drive, channel, tubes, inertia, t0, start, fluid)
        out = minimise(lambda q: (model(q, t) - x) * w, p)
        if best_out is None or out.chisqr < best_out[0].chisqr:
            best_out = (out, start, labels_s, model)
    out, start, labels_s, model = best_out
    best = out.params

    def curve(tt=None):
        return model(best, t if tt is None else np.asarray(tt, float))

    values = {k: best[pn].value * f for k, (pn, f) in reported.items()}
    errors = {k: standard_error(out, pn) * f for k, (pn, f) in reported.items()}
    if "logK" in best:
        values["logK"], errors["logK"] = best["logK"].value, standard_error(out, "logK")
        n, xc = best["n"].value, curve()
        u = np.abs(np.gradient(xc, t)) if np.all(np.isfinite(xc)) else np.zeros(1)  # a failed fit's: none
        gamma = (2 * n + 1) / (3 * n) * 6.0 * u[u > 0] / channel.height  # the window's wall shear rates
        values["gamma_ref"] = float(np.exp(np.mean(np.log(gamma)))) if gamma.size else np.nan
        errors["gamma_ref"] = 0.0
        values["tau_ref"], errors["tau_ref"] = stress_at_reference(out, values["gamma_ref"])
    if start == "rest":
        values.update(t0=t0, t_start=t0 - best["lead_ms"].value * 1e-3, x0=float(curve(np.array([t0]))[0]))
        errors.update(t0=0.0, t_start=standard_error(out, "lead_ms") * 1e-3, x0=np.nan)
    else:
        values.update(x0=best["x0_mm"].value * 1e-3, t0=t0)
        errors.update(x0=standard_error(out, "x0_mm") * 1e-3, t0=0.0)
    notes = ()
    if inertia is not None:
        notes = ((f"with inertia and entrance losses (ρ = {inertia.density:.4g} kg/m³); the front started "
                  + ("from rest at the inlet at t = {:.4g} ms".format(values["t_start"] * 1e3) if start == "rest"
                     else "on its way (on its slow manifold at the first tracked point)")),)
        name += " (inertia and entrance)"
    return FitResult(name, values, errors, *fit_quality(x, curve()), len(x), curve,
                     failure_reason(out, labels_s), notes)


def add_start(params: lmfit.Parameters, name: str, x0: float, span: float) -> None:
    """Add the fitted start position ``name``_mm [mm], first guess ``x0`` [m], to ``params``
    as 1 + (x0 − guess)/``span`` (the varied ``name``_q, near 1): MINPACK's finite-difference
    step is relative to a parameter's value, so a start fitted as itself near 0 (a simulated
    front at rest at the inlet, x = 1e-17 m) gets no step, no derivative and no covariance."""
    span = span if span > 0 else 1e-3
    params.add(f"{name}_q", value=1.0)
    params.add(f"{name}_mm", expr=f"{float(x0) * 1e3!r} + ({name}_q - 1) * {float(span) * 1e3!r}")


def front_model(drive: float, channel: Channel, tubes: Sequence[Tube], inertia: Inertia | None, t0: float,
           start: str | None, fluid: Callable) -> Callable:
    """x(p, t) of the front fits (see :func:`_front_fit`)."""
    if inertia is None:
        return lambda p, tt: front_position(tt, drive, *fluid(p), channel, tubes, p["x0_mm"].value * 1e-3, t0)
    def solved(p, tt):
        begin, x0, u0 = (t0 - p["lead_ms"].value * 1e-3, 0.0, 0.0) if start == "rest" else (t0, p["x0_mm"].value * 1e-3, None)
        try:
            return integrate(tt, drive, *fluid(p), channel, tubes, inertia, begin, x0, u0)[0]
        except (RuntimeError, ValueError):  # a trial step the ODE cannot follow: the fit steps back
            return np.full(np.shape(tt), np.nan)

    return solved


def _rest_lead(trace: FrontTrace, drive: float, channel: Channel, tubes: Sequence[Tube], inertia: Inertia,
               fluid: tuple[float, float]) -> float:
    """A first guess of how long before the first tracked time a front from rest at the inlet
    started: the quasi-steady time from the inlet to x[0], plus the start-up time."""
    K, n = fluid
    lead = float(front_time(trace.x[0], drive, K, n, channel, tubes))
    return max(lead, 0.0) + startup_time(inertia.density, K, channel, tubes)


def fit_flow_curve(gamma_a, tau, gamma_rel_err=None, tau_rel_err=None) -> FitResult:
    """Fit a power law τ_w = K γ̇_wⁿ with γ̇_w = γ̇_a (2n+1)/(3n) to the segments.

    Residuals are in ln τ, weighted by the effective variance of both coordinates,
    σ² = σ_τ,rel² + n² σ_γ,rel². ``mse`` is in Pa². ``params["shear_rate_span"]`` is the
    factor max/min γ̇_a of the data (given, not fitted); under :data:`MIN_SHEAR_RATE_SPAN` a
    note says that K, the stress at 1 s⁻¹, is an extrapolation.
    """
    gamma_a = np.asarray(gamma_a, float)
    tau = np.asarray(tau, float)
    rg = np.zeros_like(tau) if gamma_rel_err is None else np.asarray(gamma_rel_err, float)
    rt = np.zeros_like(tau) if tau_rel_err is None else np.asarray(tau_rel_err, float)
    if len(tau) < 3:
        raise ValueError(f"a flow curve needs at least 3 segments, got {len(tau)}")
    slope, intercept = np.polyfit(np.log(gamma_a), np.log(tau), 1)
    params = lmfit.Parameters()
    params.add("n", value=float(np.clip(slope, 0.1, 2.0)), min=0.05, max=3.0)
    params.add("logK", value=float(intercept))

    def model(p, g):
        n = p["n"].value
        return np.exp(p["logK"].value) * ((2 * n + 1) / (3 * n) * g) ** n

    def residual(p):
        sigma = np.sqrt(rt**2 + (p["n"].value * rg) ** 2)
        sigma = np.where(sigma > 0, sigma, 1.0)
        return (np.log(model(p, gamma_a)) - np.log(tau)) / sigma

    out = minimise(residual, params)
    best = out.params

    def curve(g=None):
        return model(best, gamma_a if g is None else np.asarray(g, float))

    K = float(np.exp(best["logK"].value))
    n = best["n"].value
    gamma_ref = float(np.exp(np.mean(np.log((2 * n + 1) / (3 * n) * gamma_a))))
    tau_ref, tau_ref_err = stress_at_reference(out, gamma_ref)
    lo, hi = float(gamma_a.min()), float(gamma_a.max())
    notes = ()
    if hi / lo < MIN_SHEAR_RATE_SPAN:
        notes = (f"the shear rates span only ×{hi / lo:.2f} ({lo:.3g}–{hi:.3g} 1/s, under ×{MIN_SHEAR_RATE_SPAN:g}): "
                 "n rests on a short stretch of the flow curve and K, the stress at 1 1/s, is an extrapolation",)
    return FitResult("flow curve", {"K": K, "n": n, "shear_rate_span": hi / lo, "gamma_ref": gamma_ref,
                                    "tau_ref": tau_ref},
                     {"K": K * standard_error(out, "logK"), "n": standard_error(out, "n"),
                      "shear_rate_span": 0.0, "gamma_ref": 0.0, "tau_ref": tau_ref_err},
                     *fit_quality(tau, curve()), len(tau), curve,
                     failure_reason(out, {"n": "n", "logK": "ln K"}), notes)


def stress_at_reference(out: lmfit.minimizer.MinimizerResult, gamma_ref: float) -> tuple[float, float]:
    """(τ, its standard error) [Pa] at the shear rate ``gamma_ref`` of a fit in ln K and n:
    τ_ref = K γ̇_refⁿ, var ln τ_ref = var ln K + (ln γ̇_ref)² var n + 2 ln γ̇_ref cov(ln K, n).
    Inside the measured range it is far better determined than K, the stress at 1 1/s."""
    lg = np.log(gamma_ref)
    tau = float(np.exp(out.params["logK"].value + out.params["n"].value * lg))
    if out.covar is None or "logK" not in out.var_names or "n" not in out.var_names:
        return tau, 0.0 if standard_error(out, "logK") == 0 else np.nan  # exact data, or no covariance
    i, j = out.var_names.index("logK"), out.var_names.index("n")
    c = out.covar * error_inflation(out) ** 2
    var = c[i, i] + lg**2 * c[j, j] + 2 * lg * c[i, j]
    return tau, float(tau * np.sqrt(max(var, 0.0)))


def fit_front_exponent(trace: FrontTrace, channel: Channel, tubes: Sequence[Tube] = ()) -> FitResult:
    """Fit x = A (t − t0)^m (thesis §5.3) and report n = m/(1 − m).

    n = m/(1 − m) holds for a power-law fluid when the tube is negligible; the result's
    ``tube_share`` parameter is L_eq/(L_eq + x_mean), the tube's share of the resistance
    at the mean position (≪ 1 for the n estimate to mean anything).
    """
    t, x, w = trace.t, trace.x, x_weights(trace)
    span = t[-1] - t[0]
    params = lmfit.Parameters()
    params.add("dt0", value=0.2 * span, min=1e-9 * span)  # t0 = t[0] − dt0 < first time
    params.add("m", value=0.5, min=0.05, max=1.5)
    params.add("logA", value=0.0)
    s0 = (t - t[0] + 0.2 * span)
    slope, icpt = np.polyfit(np.log(s0), np.log(np.maximum(x, 1e-9)), 1)
    params["m"].value = float(np.clip(slope, 0.06, 1.4))
    params["logA"].value = float(icpt)

    def model(p, tt):
        s = np.maximum(tt - t[0] + p["dt0"].value, 0.0)
        return np.exp(p["logA"].value) * s ** p["m"].value

    out = minimise(lambda p: (model(p, t) - x) * w, params)
    best = out.params

    def curve(tt=None):
        return model(best, t if tt is None else np.asarray(tt, float))

    m, m_err = best["m"].value, standard_error(out, "m")
    n = m / (1.0 - m) if m < 1 else np.inf
    n_err = m_err / (1.0 - m) ** 2 if m < 1 else np.nan
    l_eq = equivalent_tube_length(channel, tubes)
    share = l_eq / (l_eq + float(np.mean(x)))
    return FitResult("front exponent",
                     {"A": float(np.exp(best["logA"].value)), "m": m, "t0": t[0] - best["dt0"].value,
                      "n": n, "tube_share": share},
                     {"A": float(np.exp(best["logA"].value)) * standard_error(out, "logA"), "m": m_err,
                      "t0": standard_error(out, "dt0"), "n": n_err, "tube_share": 0.0},
                     *fit_quality(x, curve()), len(x), curve,
                     failure_reason(out, {"dt0": "t[0] − t0 [s]", "m": "m", "logA": "ln A"}))
