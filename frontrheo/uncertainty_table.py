"""The uncertainty budget as a table: each input's term (value, tolerance, sensitivities,
contributions), each output's estimate (statistical, systematic, combined and expanded
uncertainties), and the two ways it is shown, the summary.json keys and the text lines of
the terminal and the report. :func:`frontrheo.uncertainty.budget` fills it.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: the coverage factor of the reported interval (≈ 95 % for a normal distribution)
COVERAGE_FACTOR = 2.0
#: quantity -> (summary.json unit suffix, factor from SI, display unit)
UNITS = {"eta": ("Pa_s", 1.0, "mPa·s"), "K": ("Pa_sn", 1.0, "Pa·sⁿ"), "n": ("", 1.0, ""),
         "eta_ref": ("Pa_s", 1.0, "Pa·s"),
         "tau_w": ("Pa", 1.0, "Pa"), "gamma_w": ("1_s", 1.0, "1/s")}
#: input key -> (label, display unit, factor from SI)
LABELS = {"height": ("channel height b", "µm", 1e6), "width": ("channel width w", "mm", 1e3),
          "pressure": ("inlet pressure ΔP", "Pa", 1.0), "surface_tension": ("surface tension γ", "mN/m", 1e3),
          "contact_angle": ("contact angle θ", "°", 180 / np.pi), "fps": ("frame rate", "fps", 1.0),
          "scale": ("image scale", "px/mm", 1e-3), "wall_width_px": ("channel width in the image (walls)", "px", 1.0),
          "inlet_offset": ("inlet offset", "mm", 1e3), "density": ("density ρ", "kg/m³", 1.0),
          "entrance": ("entrance coefficients (factor)", "", 1.0), "temperature": ("temperature T", "°C", 1.0),
          "viscosity_tc": ("fluid's d ln η/dT", "%/K", 100.0)}
#: input key -> (the quantity its sensitivity is per, in summary.json keys; display suffix; that unit in SI):
#: d ln y/dT per kelvin for the temperature, d ln y/dc in K for the temperature coefficient c, d ln y/dx
#: per mm for the inlet offset (often 0, where d ln y/d ln q says nothing), d ln y/d ln q for the rest
PER = {"temperature": ("dT_1_K", " /K", 1.0), "viscosity_tc": ("dtc_K", " K", 1.0),
       "inlet_offset": ("dx_1_mm", " /mm", 1e-3)}


@dataclass(frozen=True)
class Term:
    """One input of the budget: its value [SI], standard uncertainty (None: not given) and
    source, the derivatives ∂y/∂q of every output y, and its contributions |∂y/∂q| u."""

    key: str
    value: float
    u: float | None
    source: str
    derivative: dict[str, float]
    contribution: dict[str, float]

    @property
    def label(self) -> str:
        if self.key.startswith("tube"):
            i, what = self.key[4:].split("_")
            return f"tube {int(i) + 1} {'length L' if what == 'length' else 'radius r'}"
        return LABELS[self.key][0]

    def sensitivity(self, name: str, y: float) -> float | None:
        """d ln y/d ln q (dn/d ln q for n), or per the unit of :data:`PER` (d ln y/dT per K for
        the temperature, …); None where q = 0 for the rest."""
        d = self.derivative.get(name)
        if d is None or not np.isfinite(d):
            return None
        if self.key in PER:
            return (d / y if name != "n" else d) * PER[self.key][2]
        if self.value == 0:
            return None
        return d * self.value / (y if name != "n" else 1.0)


@dataclass(frozen=True)
class Estimate:
    """A budget's result for one quantity: value, statistical (the fit's standard error),
    systematic (the inputs) and combined standard uncertainties, SI."""

    value: float
    statistical: float
    systematic: float

    @property
    def combined(self) -> float:
        return float(np.hypot(self.statistical, self.systematic))

    @property
    def expanded(self) -> float:
        """Half-width of the ≈ 95 % interval, k u_c."""
        return COVERAGE_FACTOR * self.combined


@dataclass(frozen=True)
class Budget:
    """The uncertainty budget of an analysis (:mod:`frontrheo.uncertainty`). ``headline`` is the
    quantity the terms are ordered by (η, or K of a power law); ``x_ref`` the segment
    midpoint [m] where τ_w and γ̇_w are quoted."""

    estimates: dict[str, Estimate]
    terms: list[Term]
    headline: str
    x_ref: float | None
    wall_width_u_statistical: float | None = None  # the walls' scatter part of the scale's u [px]
    method: str = ("linearised: each input moved by ±u (±0.1 % without a tolerance) and the trace fitted again; "
                   "u_c = sqrt(statistical² + Σ contributions²), 95 % interval ± 2 u_c")
    notes: tuple[str, ...] = field(default=())

    @property
    def untoleranced(self) -> list[str]:
        return [t.key for t in self.terms if t.u is None]

    def summary(self) -> dict:
        """summary.json keys: ``<q>_u_<unit>`` (combined), ``<q>_u_statistical_<unit>``,
        ``<q>_u_systematic_<unit>``, ``<q>_U95_<unit>``, and the budget table."""
        out: dict = {}
        for name, e in self.estimates.items():
            suffix = UNITS[name][0]
            tail = f"_{suffix}" if suffix else ""
            out.update({f"{name}_u{tail}": e.combined, f"{name}_u_statistical{tail}": e.statistical,
                        f"{name}_u_systematic{tail}": e.systematic, f"{name}_U95{tail}": e.expanded})
        out["uncertainty_budget"] = {
            "method": self.method, "coverage_factor": COVERAGE_FACTOR, "ordered_by": self.headline,
            "x_ref_mm": None if self.x_ref is None else self.x_ref * 1e3,
            "inputs_without_tolerance": self.untoleranced, "notes": list(self.notes),
            "wall_width_u_statistical_px": self.wall_width_u_statistical,
            "terms": [{"input": t.key, "label": t.label, "value_SI": t.value, "u_SI": t.u, "source": t.source,
                       **{f"{'dn' if name == 'n' else 'dln' + name}_{PER.get(t.key, ('dlnq',))[0]}":
                          t.sensitivity(name, e.value) for name, e in self.estimates.items()},
                       **{f"contribution_{name}{'_' + UNITS[name][0] if UNITS[name][0] else ''}": t.contribution.get(name)
                          for name in self.estimates}}
                      for t in self.terms]}
        return out

    def lines(self, limit: int | None = None) -> list[str]:
        """The budget as text lines (largest contribution first), for the terminal and report:
        every input, or the first ``limit`` and a line saying how many more summary.json lists."""
        e = self.estimates[self.headline]
        unit, k = ("mPa·s", 1e3) if self.headline == "eta" else (UNITS[self.headline][2], 1.0)
        sym = {"eta": "η", "K": "K"}[self.headline]
        rows = [f"{sym} = {e.value * k:.5g} ± {e.statistical * k:.2g} (stat) ± {e.systematic * k:.2g} (sys) {unit}; "
                f"u_c = {e.combined * k:.2g} {unit} ({e.combined / abs(e.value):.2%}), 95 %: ± {e.expanded * k:.2g}"]
        for name, text, k2, unit2 in (("n", "n", 1.0, ""), ("eta_ref", "η at γ̇_ref", 1e3, " mPa·s")):
            if name in self.estimates:
                q = self.estimates[name]
                rows.append(f"{text} = {q.value * k2:.5g} ± {q.statistical * k2:.2g} (stat) ± {q.systematic * k2:.2g} "
                            f"(sys){unit2}; u_c = {q.combined * k2:.2g}{unit2}, 95 %: ± {q.expanded * k2:.2g}")
        rows.append(f"  {'input':<36} {'value':>10} {'u':>9}  {'d ln ' + sym + '/d ln q':>13}  {'→ u(' + sym + ')':>10}")
        for t in self.terms[:limit]:
            label, disp_unit, factor = _display(t)
            value = t.value * factor if t.key != "temperature" else t.value - 273.15
            u = "–" if t.u is None else f"{t.u * factor:.3g}"
            s = t.sensitivity(self.headline, e.value)
            c = t.contribution.get(self.headline)
            per = PER.get(t.key, ("", "", 1.0))[1]
            rows.append(f"  {label[:36]:<36} {value:>10.4g} {u:>9}  {('–' if s is None else f'{s:+.3g}') + per:>13}  "
                        f"{'–' if c is None else f'{c / abs(e.value):.3%}':>10}")
        if limit is not None and len(self.terms) > limit:
            rows.append(f"  … {len(self.terms) - limit} more input(s), with smaller contributions and sensitivities: "
                        "summary.json's uncertainty_budget lists every one")
        if self.untoleranced:
            rows.append(f"  no tolerance given for {len(self.untoleranced)} input(s): they are not in u_c")
        return rows


def _display(t: Term) -> tuple[str, str, float]:
    if t.key.startswith("tube"):
        return f"{t.label} [{'mm' if t.key.endswith('length') else 'µm'}]", "", 1e3 if t.key.endswith("length") else 1e6
    if t.key == "wall_width_px":
        return "width in the image (walls) [px]", "px", 1.0
    label, unit, factor = LABELS[t.key]
    return (f"{label} [{unit}]" if unit else label), unit, factor
