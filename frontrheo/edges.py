"""The sub-pixel leading edge of a front, from the difference to the dry background.

:func:`row_edges` finds each row's edge by the area under its normalised step (unbiased
for any symmetric blur), :func:`parabola_tip` the leading edge as the maximum of a robust
parabola through the rows' edges (without walls, of the parabola less its linear term: a tilt
not levelled away), and :func:`with_scatter` floors the positions' errors
by the trace's own frame-to-frame scatter.
"""
from __future__ import annotations

import cv2
import numpy as np
from scipy.ndimage import median_filter

from .robust import median


def row_edges(diff: np.ndarray, contrast: np.ndarray, reach: int, group: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Rows and their edges (u within ``diff``, pixel centres at integers) of the front in
    ``diff`` = image − background (rows × columns, oriented: the liquid on the left),
    given the per-row ``contrast`` (rows × 1, the liquid's step) and the half-width
    ``reach`` of each row's window; ``group`` rows are averaged first (√group less noise).
    Rows without a wet pixel are left out."""
    if group > 1:
        n = (diff.shape[0] // group) * group
        diff = diff[:n].reshape(-1, group, diff.shape[1]).mean(axis=1)
        contrast = contrast[:n].reshape(-1, group, 1).mean(axis=1)
    wet = cv2.blur(diff / contrast, (3, 1)) > 0.5
    has = wet.any(axis=1)
    last = diff.shape[1] - 1 - np.argmax(wet[:, ::-1], axis=1)  # last wet column per row
    # the step's height right behind each row's own edge: shading varies along x
    # (np.maximum / np.minimum rather than np.clip: the same, without its call overhead)
    behind = np.minimum(np.maximum(last[:, None] + np.arange(-2 * reach - 4, -reach - 1), 0), diff.shape[1] - 1)
    local = median_filter(median(np.take_along_axis(diff, behind, axis=1), axis=1), size=max(15 // group, 3),
                          mode="nearest")
    local = np.where(np.abs(local) > 0.5 * np.abs(contrast[:, 0]), local, contrast[:, 0])
    start = np.minimum(np.maximum(last - reach, 0), diff.shape[1] - 2 * reach - 1)
    cols = start[:, None] + np.arange(2 * reach + 1)
    norm = np.minimum(np.maximum(np.take_along_axis(diff, cols, axis=1) / local[:, None], 0.0), 1.0)
    # area under the normalised step = distance from the window's start to the edge
    edges = start - 0.5 + norm.sum(axis=1)
    rows = np.arange(diff.shape[0], dtype=float) * group + 0.5 * (group - 1)
    return rows[has], edges[has]


def with_scatter(frames, x: np.ndarray, err: np.ndarray) -> np.ndarray:
    """Position errors no smaller than the trace's own frame-to-frame scatter.

    The fit's standard error assumes independent rows; blur and compression correlate
    them. The scatter is estimated from second differences of consecutive frames,
    σ = 1.4826 MAD(x[i+1] − 2x[i] + x[i−1]) / √6, which a smooth motion leaves at zero.
    """
    frames = np.asarray(frames)
    run = np.flatnonzero((np.diff(frames[:-1]) == 1) & (np.diff(frames[1:]) == 1))
    if run.size < 5:
        return err
    d2 = x[run + 2] - 2 * x[run + 1] + x[run]
    scatter = 1.4826 * np.median(np.abs(d2 - np.median(d2))) / np.sqrt(6.0)
    return np.maximum(err, scatter)


def parabola_tip(rows: np.ndarray, edges: np.ndarray, passes: int = 3, untilted: bool = False):
    """Maximum of a robust parabola edge(row) over the rows (``untilted``: of the parabola less
    its linear term, a tilt across the rows that no walls levelled away), with its standard error.

    Least squares by the 3×3 normal equations, refitted without rows more than 3 MAD (at
    least 0.3 px) off, up to ``passes`` times. Returns (tip, stderr, mask of the rows used);
    (nan, nan, mask) with fewer than 8 rows. The 3×3 algebra is done on Python floats: on
    arrays this small NumPy's call overhead, not the arithmetic, would be the cost.
    """
    used = np.ones(rows.size, bool)
    if rows.size < 8:
        return np.nan, np.nan, used
    y = rows - rows.mean()
    A = np.empty((rows.size, 3))
    A[:, 0], A[:, 1], A[:, 2] = y * y, y, 1.0
    coef, inverse = _normal_fit(A, edges, used)
    count = rows.size
    for _ in range(passes):
        res = edges - A @ coef
        mad = 1.4826 * float(median(np.abs(res[used])))
        new = np.abs(res) <= max(3.0 * mad, 0.3)
        count_new = int(np.count_nonzero(new))
        if count_new < 8 or (count_new == count and not (new ^ used).any()):
            break
        used, count = new, count_new
        coef, inverse = _normal_fit(A, edges, used)
    a, b, c = coef.tolist()
    if untilted:  # a y² + c is largest at the middle (a < 0) or at the rows' farther end
        y_used = y[used]
        y_tip = 0.0 if a < 0 else max(abs(float(y_used.min())), abs(float(y_used.max())))
        a_tip = (y_tip * y_tip, 0.0, 1.0)
    else:
        y_used = y[used]
        y_lo, y_hi = float(y_used.min()), float(y_used.max())
        candidates = [y_lo, y_hi] + ([-b / (2 * a)] if a < 0 and y_lo < -b / (2 * a) < y_hi else [])
        y_tip = max(candidates, key=lambda yy: (a * yy + b) * yy + c)
        a_tip = (y_tip * y_tip, y_tip, 1.0)
    res = edges[used] - A[used] @ coef
    sigma2 = float(res @ res) / max(count - 3, 1)
    variance = sum(a_tip[i] * inverse[i][j] * a_tip[j] for i in range(3) for j in range(3))
    return a_tip[0] * a + a_tip[1] * b + c, float(np.sqrt(sigma2 * variance)), used


def _normal_fit(A: np.ndarray, edges: np.ndarray, used: np.ndarray):
    """Coefficients of the least squares A[used] c = edges[used] (an array) and the inverse
    of its normal matrix (nested lists), by the symmetric 3×3 adjugate."""
    Au = A[used]
    (p, q, r), (_, s, t), (_, _, u) = (Au.T @ Au).tolist()
    cof = [[s * u - t * t, r * t - q * u, q * t - r * s],
           [r * t - q * u, p * u - r * r, q * r - p * t],
           [q * t - r * s, q * r - p * t, p * s - q * q]]
    det = p * cof[0][0] + q * cof[0][1] + r * cof[0][2]
    inverse = [[cij / det for cij in row] for row in cof]
    rhs = (Au.T @ edges[used]).tolist()
    return np.array([sum(inverse[i][j] * rhs[j] for j in range(3)) for i in range(3)]), inverse
