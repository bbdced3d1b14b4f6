"""The uncertainty budget of an analysis: what the inputs' tolerances do to η, K, n, τ_w and
γ̇_w (docs/physics.md "Uncertainty budget").

A tolerance is one standard uncertainty u(q) (k = 1, GUM, JCGM 100:2008). The budget is
linearised (GUM §5.1): each input q is moved by ±u(q) (by ±0.1 % of its value where no
tolerance is given), the trace is fitted again (:func:`reanalyse`), and
the sensitivity ∂y/∂q is the central difference; the input contributes |∂y/∂q| u(q). The
combined standard uncertainty u_c adds the fit's statistical standard error and every
contribution in quadrature, and the 95 % interval is y ± 2 u_c. :func:`monte_carlo` draws
all inputs at once instead (GUM Supplement 1, JCGM 101:2008), the check of the
linearisation. Inputs without a tolerance are listed with their sensitivities
d ln y/d ln q and contribute nothing: u_c covers only what was given.

The inputs are the setup's and the recording's (:mod:`frontrheo.uncertainty_inputs`); the
width w of a scale read off the walls enters twice (the geometry and the scale, fully
correlated). The temperature moves η and K directly by d ln η/dT (the fluid's, or water's,
:mod:`frontrheo.water`): the viscosity reported is that at the temperature stated. The
result is a :class:`frontrheo.uncertainty_table.Budget`.
"""
from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from . import water
from .analysis_result import Analysis, Rheology
from .config import Setup
from .inertia import Inertia
from .inertia_check import density_of
from .kinematics import FrontTrace, segment_velocities
from .segment_table import channel_drop, segment_table
from .theory import Tube
from .uncertainty_inputs import Video, inputs_of, video_of
from .uncertainty_table import Budget, Estimate, Term

if TYPE_CHECKING:
    from .fitting import FitResult

#: the relative step of a sensitivity where no tolerance is given
RELATIVE_STEP = 1e-3
#: the step of a sensitivity for an input whose value is 0 (an inlet offset) [m]
ZERO_STEP = 1e-5


def budget(rh: Rheology, video: Video | None = None) -> Budget | None:
    """The uncertainty budget of ``rh`` (module docstring), computed once and kept on it;
    None without a usable front fit."""
    cached = rh.budget
    if cached is not None and cached[0] == video:
        return cached[1]
    result = _budget(rh, video)
    rh.budget = (video, result)
    return result


def budget_of(analysis: Analysis) -> Budget | None:
    """:func:`budget` of a recording's analysis, with its scale, frame rate and inlet."""
    return budget(analysis.rheology, video_of(analysis))


def _budget(rh: Rheology, video: Video | None) -> Budget | None:
    fit = rh.model_fit
    if fit is None or fit.failed:
        return None
    base = inputs_of(rh, video)
    ref = _reference_segment(rh.segments)
    y0, stat = _outputs(fit, rh.segments, ref, _gamma_ref(rh)), _statistical(fit, rh.segments, ref)
    terms = []
    for name, (value, u, source) in base.items():
        if name == "temperature":
            derivative = _temperature_derivative(rh, y0)
        else:
            step = u if u else (RELATIVE_STEP * abs(value) if value else ZERO_STEP)
            hi = _evaluate(rh, video, base, {name: value + step}, ref)
            lo = _evaluate(rh, video, base, {name: value - step}, ref)
            derivative = {q: (hi[q] - lo[q]) / (2 * step) for q in y0}
        contribution = {q: abs(d) * u for q, d in derivative.items()} if u else {}
        terms.append(Term(name, value, u, source, derivative, contribution))
    if "temperature" in base and "viscosity_tc" in rh.setup.tolerances:
        terms.append(_coefficient_term(rh, y0, base["temperature"][1] or 0.0))
    headline = "eta" if "eta" in y0 else "K"
    terms.sort(key=lambda t: (-(t.contribution.get(headline) or 0.0),
                              -abs(t.sensitivity(headline, y0[headline]) or 0.0)))
    estimates = {q: Estimate(y0[q], stat[q], float(np.sqrt(sum(t.contribution.get(q, 0.0) ** 2 for t in terms))))
                 for q in y0 if np.isfinite(y0[q])}
    notes = []
    if rh.setup.temperature is None:
        notes.append("no temperature given: η is that of the recording's (unknown) temperature; water's changes by "
                     f"{water.viscosity_temperature_coefficient():.2%}/K at 20 °C")
    return Budget(estimates, terms, headline, ref, None if video is None else video.wall_width_u_statistical,
                  notes=tuple(notes))


def monte_carlo(rh: Rheology, video: Video | None = None, samples: int = 200, seed: int = 0) -> dict[str, np.ndarray]:
    """All inputs with a tolerance drawn at once from normal distributions of their standard
    uncertainties, the trace fitted again for each draw: the outputs' samples (the check of
    the linearised :func:`budget`, GUM Supplement 1)."""
    key = "newtonian" if rh.fluid == "newtonian" else "power_law"
    base = inputs_of(rh, video)
    ref = _reference_segment(rh.segments)
    y0 = _outputs(rh.fits[key], rh.segments, ref, _gamma_ref(rh))
    rng = np.random.default_rng(seed)
    c = _viscosity_tc(rh.setup) if "temperature" in base else 0.0
    u_tc, viscous = rh.setup.tolerances.get("viscosity_tc", 0.0), _viscous(y0)
    draws = {q: [] for q in y0}
    for _ in range(samples):
        values = {k: v + rng.normal(0.0, u) for k, (v, u, _s) in base.items() if u}
        y = _evaluate(rh, video, base, {k: v for k, v in values.items() if k != "temperature"}, ref)
        dT = values.get("temperature", base.get("temperature", (0.0,))[0]) - base.get("temperature", (0.0,))[0]
        tc = c + rng.normal(0.0, u_tc) if u_tc else c  # the fluid's d ln η/dT drawn too
        for q in y0:
            draws[q].append(y[q] + tc * viscous[q] * dT)
    return {q: np.asarray(v) for q, v in draws.items()}


def reanalyse(rh: Rheology, trace: FrontTrace, setup: Setup, entrance: float = 1.0) -> tuple[FitResult, pd.DataFrame]:
    """The front fit of ``rh``'s fluid model and the segment table for a trace and setup
    close to ``rh``'s (an input moved): the fluid is kept, the fit seeded by ``rh``'s,
    ``entrance`` scales the entrance coefficients."""
    from .fitting import fit_newtonian_front, fit_power_law_front

    key = "newtonian" if rh.fluid == "newtonian" else "power_law"
    inertia = Inertia(density_of(setup)[0], entrance) if rh.checks.get("inertia_modelled") else None
    fit_front = fit_newtonian_front if key == "newtonian" else fit_power_law_front
    fit = fit_front(trace, setup.drive, setup.channel, setup.tubes, inertia=inertia, guess=rh.fits[key])
    n_split = 1.0 if key == "newtonian" else fit.params["n"]
    segs = segment_velocities(trace, setup.segment)
    return fit, segment_table(segs, setup, rh.fluid, n_split, 0.0, channel_drop(setup, fit, inertia, trace))


def _realise(rh: Rheology, video: Video | None, base: dict, values: dict) -> tuple[FrontTrace, Setup, float]:
    """The trace, setup and entrance factor with the inputs at ``values`` (the rest at ``base``)."""
    s = rh.setup
    v = {k: values.get(k, b[0]) for k, b in base.items()}
    tubes = tuple(Tube(v.get(f"tube{i}_length", t.length), v.get(f"tube{i}_radius", t.radius))
                  for i, t in enumerate(s.tubes))
    changes = {k: v[k] for k in ("height", "width", "pressure", "surface_tension", "contact_angle", "density",
                                 "inlet_offset") if k in v}
    setup = replace(s, tubes=tubes, **changes)
    tr = rh.trace
    t, x, x_err = tr.t, tr.x, tr.x_err
    if video is not None:
        t = t * video.fps / v["fps"]
        if video.scale_source == "given":
            px_per_m = v["scale"]
        elif video.wall_width_px is not None:
            px_per_m = v["wall_width_px"] / (v["width"] if s.side_walls else v["height"])
        else:
            px_per_m = video.px_per_m
        ratio = video.px_per_m / px_per_m
        edge = video.edge if video.edge is not None else 0.0
        new_edge = v.get("inlet_offset", edge) if video.edge is not None else 0.0
        x, x_err = new_edge + (x - edge) * ratio, x_err * ratio
    return FrontTrace(tr.frame, t, x, x_err), setup, v.get("entrance", 1.0)


def _evaluate(rh: Rheology, video: Video | None, base: dict, values: dict, ref: float | None) -> dict[str, float]:
    """The outputs (:func:`_outputs`) of ``rh`` fitted again with the inputs at ``values``."""
    trace, setup, entrance = _realise(rh, video, base, values)
    fit, table = reanalyse(rh, trace, setup, entrance)
    return _outputs(fit, table, ref, _gamma_ref(rh))


def _gamma_ref(rh: Rheology) -> float | None:
    return rh.fits["power_law"].params["gamma_ref"] if rh.fluid == "power-law" else None


def _reference_segment(table) -> float | None:
    """x_lo [m] of the middle segment, where τ_w and γ̇_w are quoted (None: no stresses)."""
    if "tau_w_Pa" not in table or not len(table):
        return None
    return float(table["x_lo_mm"].iloc[len(table) // 2]) * 1e-3


def _row(table, ref: float | None):
    if ref is None or "tau_w_Pa" not in table:
        return None
    hit = table[np.isclose(table["x_lo_mm"] * 1e-3, ref, rtol=0, atol=1e-9)]
    return None if hit.empty else hit.iloc[0]


def _outputs(fit, table, ref: float | None, gamma_ref: float | None = None) -> dict[str, float]:
    """η, or K, n and the viscosity K γ̇_refⁿ⁻¹ at the base fit's reference shear rate
    ``gamma_ref`` (kept fixed), and τ_w, γ̇_w at the reference segment."""
    if "eta" in fit.params:
        out = {"eta": fit.params["eta"]}
    else:
        K, n = fit.params["K"], fit.params["n"]
        out = {"K": K, "n": n, "eta_ref": K * gamma_ref ** (n - 1)}
    row = _row(table, ref)
    if ref is not None:
        out["tau_w"] = np.nan if row is None else float(row["tau_w_Pa"])
        out["gamma_w"] = np.nan if row is None else float(row["gamma_w_1_s"])
    return out


def _statistical(fit, table, ref: float | None) -> dict[str, float]:
    if "eta" in fit.params:
        out = {"eta": fit.stderr["eta"]}
    else:
        out = {"K": fit.stderr["K"], "n": fit.stderr["n"], "eta_ref": fit.stderr["tau_ref"] / fit.params["gamma_ref"]}
    row = _row(table, ref)
    if row is not None:
        out["tau_w"], out["gamma_w"] = float(row["tau_w_err_Pa"]), float(row["gamma_w_err_1_s"])
    return out


def _viscosity_tc(s: Setup) -> float:
    """The d ln η/dT [1/K] the budget uses: the fluid's, or water's at the temperature."""
    return s.viscosity_tc if s.viscosity_tc is not None else water.viscosity_temperature_coefficient(s.temperature)


def _temperature_derivative(rh: Rheology, y0: dict[str, float]) -> dict[str, float]:
    """∂y/∂T [per K]: η and K by the fluid's d ln η/dT (water's without one); n, τ_w, γ̇_w not."""
    c = _viscosity_tc(rh.setup)
    return {q: c * y for q, y in _viscous(y0).items()}


def _viscous(y0: dict[str, float]) -> dict[str, float]:
    """The outputs a viscosity factor scales (η, K, η at γ̇_ref), the others 0."""
    return {q: (y if q in ("eta", "K", "eta_ref") else 0.0) for q, y in y0.items()}


def _coefficient_term(rh: Rheology, y0: dict[str, float], u_t: float) -> Term:
    """The term of the fluid's d ln η/dT, c, given with a tolerance: η is reported at the stated
    temperature, so c enters only through the temperature's error δT, as δη = η δc δT: its
    derivative ∂y/∂c is y u(T) (over the temperature's spread), its contribution y u(T) u(c)
    (GUM §5.1.2, the product of two independent errors)."""
    u = rh.setup.tolerances["viscosity_tc"]
    derivative = {q: y * u_t for q, y in _viscous(y0).items()}
    return Term("viscosity_tc", rh.setup.viscosity_tc, u, "given", derivative,
                {q: abs(d) * u for q, d in derivative.items()})
