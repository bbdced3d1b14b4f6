"""The drive budget of an sph2d channel run file: flow, inlet and front pressure, wall stress
(the measures ``pipelines/sph_channel_budget.py`` prints; its docstring states them)."""
from __future__ import annotations

import numpy as np

BIN = 0.2e-3  # [m] wall-stress bins
MARGIN = 0.3e-3  # [m] pressure fit: from this x, to this far behind the front


def load_run(path):
    """The run file's attributes, particle kinds, masses, wall offsets, diagnostics, volume
    front, snapshots and its frontrheo trace (t, tube, K and n), as a dict."""
    import h5py

    with h5py.File(path, "r") as f:
        a = dict(f.attrs)
        if a.get("generator") != "sph-2d":
            raise ValueError(f"{path}: not an sph2d channel run (generator {a.get('generator')!r})")
        offset = f["particles/wall_offset_m"][()] if "particles/wall_offset_m" in f else None
        run = {"attrs": a, "kind": f["particles/kind"][()], "mass": f["particles/mass_kg"][()], "offset": offset,
               "diag": {k: f["diagnostics"][k][()] for k in ("time_s", "buffer_velocity_m_per_s",
                                                              "inlet_pressure_mean_Pa")},
               "x_volume": f["trace/x_volume_m"][()],
               "snapshots": [dict({name: g[name][()] for name in g}, time_s=float(g.attrs["time_s"]))
                             for _, g in sorted(f["snapshots"].items())]}
    from frontrheo.runfile import read_run

    trace = read_run(path)
    run.update(t_trace=trace.t_s, tube=trace.tube, K_n=trace.K_n)
    return run


def flow_ratio(run):
    """U / U_lumped(x_volume) at each diagnostics row (after the first two)."""
    from frontrheo.theory import Channel

    from sph.channel import lumped

    a = run["attrs"]
    t, u = run["diag"]["time_s"], run["diag"]["buffer_velocity_m_per_s"]
    x = np.interp(t, run["t_trace"] - run["t_trace"][0], run["x_volume"])
    ch = Channel(float(a["height_m"]), float(a["width_m"]))
    u_l = lumped.velocity(x, float(a["drive_Pa"]), *run["K_n"], ch, run["tube"], True)
    return x[2:], u[2:] / u_l[2:]


def pressure_ends(run):
    """(p at x = 0, p at the front) [Pa] of each snapshot in the last two thirds."""
    b = float(run["attrs"]["height_m"])
    fluid = run["kind"] == 0
    out = []
    snaps = run["snapshots"]
    for s in snaps[len(snaps) // 3:]:
        x, p = s["x_m"], s["p_Pa"]
        front = x[fluid & (x[:, 0] > 0), 0].max()
        core = fluid & (np.abs(x[:, 1] - b / 2) < 3 * b / 8) & (x[:, 0] > MARGIN) & (x[:, 0] < front - MARGIN)
        if core.sum() < 10:
            continue
        slope, p0 = np.polyfit(x[core, 0], p[core], 1)
        out.append((p0, p0 + slope * front))
    return np.array(out)


def _pairs(x, reach):
    from scipy.spatial import cKDTree

    ij = cKDTree(x).query_pairs(reach, output_type="ndarray")
    return np.concatenate([ij[:, 0], ij[:, 1]]), np.concatenate([ij[:, 1], ij[:, 0]])


def wall_stress(run, snap, bin_width=BIN):
    """(front [m], U [m/s], τ_w/τ_exact per bin of ``bin_width`` [m] from x = 0, whole friction
    / (p_in b)), p_in the inlet's pressure (ΔP + p_c − the tube's drop), its mean over the steps
    up to the diagnostics row nearest the snapshot."""
    from sph.kernels import wendland, wendland_grad_factor
    from sph.viscosity import gradient_correction, lattice_correction
    from sph.walls import BETA_MAX

    a = run["attrs"]
    ds, b = float(a["spacing_m"]), float(a["height_m"])
    h = float(a["case_solver_h_ratio"]) * ds
    K, n = run["K_n"]
    d = run["diag"]
    p_in = d["inlet_pressure_mean_Pa"][np.argmin(np.abs(d["time_s"] - snap["time_s"]))]
    clip = (float(a.get("shear_rate_min_1_s", 0.0)), float(a.get("shear_rate_max_1_s", np.inf)))
    x, v, rho = snap["x_m"], snap["v_m_per_s"], snap["rho_kg_per_m3"]
    m, fluid = run["mass"], run["kind"] == 0
    i, j = _pairs(x, 2 * h)
    r = x[i] - x[j]
    d2 = (r * r).sum(1)
    w = wendland(np.sqrt(d2), h, 2)
    gf = wendland_grad_factor(np.sqrt(d2), h, 2)

    def shepard(pair_values, sel):  # Σ_f value_wf W_wf / Σ_f W_wf at each wall particle, pairs sel
        num = np.zeros((len(x),) + pair_values.shape[1:])
        den = np.zeros(len(x))
        ww = w[sel].reshape((-1,) + (1,) * (pair_values.ndim - 1))
        np.add.at(num, i[sel], ww * pair_values[sel])
        np.add.at(den, i[sel], w[sel])
        den = np.where(den > 0, den, np.inf)
        return num / den.reshape((-1,) + (1,) * (pair_values.ndim - 1))

    w_f = ~fluid[i] & fluid[j]
    # the no-slip ghost of fixed walls, −β v̂ (sph.walls; β = 1 for a run file without wall offsets)
    beta = np.ones(len(x))
    if run["offset"] is not None:
        offset = run["offset"]
        depth = np.linalg.norm(offset, axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            gap = -(shepard(r, w_f) * offset).sum(1) / depth - depth
            beta = np.where(depth > 0, np.minimum(depth / np.maximum(gap, 1e-12 * depth), BETA_MAX), 1.0)
    seen = np.where(fluid[:, None], v, -beta[:, None] * shepard(v[j], w_f))
    f_any = fluid[i]
    grad = np.zeros((len(x), 2, 2))
    volume = np.divide(m, rho, out=np.zeros(len(x)), where=rho > 0)  # m/ρ; a wall particle's ρ may be 0
    np.add.at(grad, i[f_any], (volume[j][f_any, None, None]
                               * np.einsum("pa,pb->pab", seen[j[f_any]] - v[i[f_any]], gf[f_any, None] * r[f_any])))
    grad *= gradient_correction(ds, h, 2)
    strain = 0.5 * (grad + grad.transpose(0, 2, 1))
    rate = np.clip(np.sqrt(2 * (strain**2).sum((1, 2))), *clip)
    nu = np.divide(K * rate ** (n - 1), rho, out=np.zeros(len(x)), where=fluid & (rho > 0))
    nu = np.where(fluid, nu, shepard(nu[j], w_f))
    to_wall = fluid[i] & ~fluid[j] & (x[j, 0] > 0)  # the channel's walls, not the buffer's
    ii, jj = i[to_wall], j[to_wall]
    nij = 2 * nu[ii] * nu[jj] / np.maximum(nu[ii] + nu[jj], 1e-30)
    term = m[jj] * 4 * nij * gf[to_wall] * d2[to_wall] / ((rho[ii] + rho[jj]) * (d2[to_wall] + 0.01 * h * h))
    fx = np.zeros(len(x))
    np.add.at(fx, ii, m[ii] * lattice_correction(ds, h, 2) * term * (v[ii, 0] - seen[jj, 0]))
    front = x[fluid & (x[:, 0] > 0), 0].max()
    u = v[fluid & (x[:, 0] > 0.25 * b) & (x[:, 0] < b), 0].mean()
    tau_exact = K * ((2 * n + 1) / n * 2 * u / b) ** n
    edges = np.arange(0.0, front + 1e-12, bin_width)
    per_bin = [-fx[fluid & (x[:, 0] >= lo) & (x[:, 0] < hi)].sum() / (2 * (hi - lo)) / tau_exact
               for lo, hi in zip(edges[:-1], edges[1:])]
    return front, u, np.array(per_bin), -fx[fluid & (x[:, 0] > 0)].sum() / (p_in * b)
