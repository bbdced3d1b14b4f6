"""What the capillary pressure does to a front's analysis (docs/physics.md "Capillary drive").

* Capillary filling (no inlet pressure or ΔP = 0, γ and θ given) is driven by p_c alone, as in the
  capillary microviscometer of Srivastava, Davenport & Burns (Anal. Chem. 77, 383 (2005)): η follows
  from γ cos θ.
* Only drive/η enters x(t), so p_c and η cannot be separated within one recording: where
  p_c is a large share of the drive, η is as good as γ and θ (the uncertainty budget shows
  how much); a pressure series (:mod:`frontrheo.group_fit`) separates them.
* Without γ and θ, p_c is taken as 0; where water's γ at a contact angle of 30–75° would
  make it more than 10 % of ΔP, a warning says so.
* The capillary number Ca = η U/γ at the fastest tracked point, and the advancing angle it
  implies by the Cox–Voinov law θ_d³ = θ³ + 9 Ca ln(L/λ) (Voinov, Fluid Dyn. 11, 714
  (1976); Cox, J. Fluid Mech. 168, 169 (1986)), with L the channel height and λ = 1 nm:
  reported, not corrected for.
"""
from __future__ import annotations

import math

from .config import Setup
from .theory import capillary_pressure

#: the surface tension assumed to size an unknown p_c [N/m] (water's, the largest of common liquids)
WATER_SURFACE_TENSION = 0.0728
#: contact angles [rad] over which an unknown p_c is sized
ANGLES = (math.radians(30.0), math.radians(75.0))
#: a share of ΔP above which an unknown p_c is warned of, and a known one said to be inseparable from η
SHARE = 0.1
#: the microscopic cut-off length of the Cox–Voinov law [m]
SLIP_LENGTH = 1e-9


def capillary_check(setup: Setup, eta_wall: float | None, u_max: float | None) -> tuple[list[str], dict]:
    """(notes, summary keys) about the capillary pressure of ``setup``, with the wall
    viscosity ``eta_wall`` [Pa·s] and the fastest velocity ``u_max`` [m/s] of the fit (None:
    no fit). A warning is a note that starts with "warning:"."""
    notes, out = [], {}
    ch = setup.channel
    if setup.surface_tension is None:
        if setup.pressure:
            hi, lo = (capillary_pressure(WATER_SURFACE_TENSION, a, ch) for a in ANGLES)
            if hi > SHARE * setup.pressure:
                notes.append(f"warning: no surface tension and contact angle given, so p_c = 0 is assumed; with water's "
                                f"γ = {WATER_SURFACE_TENSION * 1e3:.3g} mN/m and θ = 30–75° it would be {lo:.0f}–{hi:.0f} Pa, "
                                f"{lo / setup.pressure:.0%}–{hi / setup.pressure:.0%} of ΔP, and the true η higher by as much: "
                                "give --surface-tension and --contact-angle")
        return notes, out
    p_c = setup.capillary_pressure
    share = p_c / setup.drive
    out["capillary_share"] = share
    if setup.capillary_filling:
        notes.append(f"capillary filling: the drive is p_c = 2γ cos θ (1/b + 1/w) = {p_c:.4g} Pa alone, so η rests "
                     "on γ and θ (their tolerances enter the budget)")
    if abs(share) >= SHARE:
        notes.append(f"p_c is {share:.0%} of the drive: p_c and η cannot be separated within one recording (x(t) "
                     "depends on drive/η only), so η scales with the p_c assumed; a fit across pressures "
                     "(frontrheo batch, several pressures in one group) separates them")
    if eta_wall is not None and u_max is not None and u_max > 0:
        ca = eta_wall * u_max / setup.surface_tension
        theta = setup.contact_angle
        theta_d = (theta**3 + 9.0 * ca * math.log(min(ch.height, ch.width) / SLIP_LENGTH)) ** (1.0 / 3.0)
        change = math.cos(theta_d) / math.cos(theta) - 1.0 if abs(math.cos(theta)) > 1e-9 else math.nan
        out.update(capillary_number=ca, dynamic_contact_angle_deg=math.degrees(theta_d),
                   dynamic_capillary_change=change)
        notes.append(f"capillary number Ca = η U/γ = {ca:.3g} at the fastest tracked point: the Cox–Voinov law puts "
                     f"the advancing angle at {math.degrees(theta_d):.1f}° (θ = {math.degrees(theta):.1f}°), p_c "
                     f"{change:+.1%} there (not corrected for)")
    return notes, out
