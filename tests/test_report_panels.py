"""The report's panels: a legend of what was drawn, and a line saying so (no Matplotlib
warning) where a panel has nothing labelled to show."""
import warnings
from types import SimpleNamespace

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from frontrheo.report import plot_velocity  # noqa: E402


def _panel(segments: pd.DataFrame):
    fig, ax = plt.subplots()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # Matplotlib's "No artists with labels" is a UserWarning
        plot_velocity(ax, SimpleNamespace(segments=segments, model_fit=None))
    legend, texts = ax.get_legend(), [t.get_text() for t in ax.texts]
    plt.close(fig)
    return legend, texts


def test_a_panel_with_nothing_labelled_says_so_and_warns_nothing():
    legend, texts = _panel(pd.DataFrame(columns=["x_mid_mm", "v_mm_s", "v_err_mm_s"]))
    assert legend is None and texts == ["nothing to show: no full segment and no fit"]


def test_a_panel_with_segments_has_their_legend():
    seg = pd.DataFrame({"x_mid_mm": [1.0, 2.0], "v_mm_s": [5.0, 4.0], "v_err_mm_s": [0.1, 0.1]})
    legend, texts = _panel(seg)
    assert [t.get_text() for t in legend.get_texts()] == ["segments"] and not texts


def test_a_failed_fits_title_is_wrapped_to_fit_the_figure():
    """The report's title names a failed fit and why; a long reason is wrapped, not cut off
    at the figure's edges."""
    from pathlib import Path

    from frontrheo.config import Setup
    from frontrheo.report import TITLE_WIDTH, _title

    reason = "undefined standard errors for η [mPa·s], x0 [mm]: the data do not determine the fit"
    fit = SimpleNamespace(name="newtonian front (inertia and entrance)", failed=reason)
    rh = SimpleNamespace(setup=Setup(height=150e-6, pressure=500.0), model_fit=fit, fluid="newtonian")
    title = _title(SimpleNamespace(source=Path("s26.avi"), rheology=rh))
    lines = title.split("\n")
    assert len(lines) > 2 and max(map(len, lines)) <= TITLE_WIDTH
    assert " ".join(lines[1:]) == f"the {fit.name} fit failed ({reason}): no value reported"


def test_the_viscosity_panel_without_segment_values_says_why_and_draws_the_model_along_the_front():
    """One segment of a power law has no n′, so no η: the panel says so, and the model's wall
    viscosity K γ̇_w^(n−1) is drawn along the fitted front (it was drawn at the segments only)."""
    import numpy as np

    from frontrheo.config import Setup
    from frontrheo.report import plot_viscosity

    K, n, b = 0.05, 0.6, 150e-6
    fit = SimpleNamespace(failed=None, params={"K": K, "n": n}, curve=lambda t: 1e-3 * np.sqrt(1.0 + 20.0 * t))
    seg = pd.DataFrame({"x_mid_mm": [1.5], "tau_w_Pa": [2.0], "eta_mPa_s": [np.nan], "eta_err_mPa_s": [np.nan],
                        "gamma_w_1_s": [np.nan]})
    rh = SimpleNamespace(segments=seg, model_fit=fit, fluid="power-law", setup=Setup(height=b),
                         trace=SimpleNamespace(t=np.linspace(0.0, 1.0, 50)))
    fig, ax = plt.subplots()
    plot_viscosity(ax, rh)
    (line,) = ax.get_lines()
    x, eta = line.get_data()
    t = (np.square(x * 1e-3 / 1e-3) - 1.0) / 20.0
    u = 1e-3 * 10.0 / np.sqrt(1.0 + 20.0 * t)
    gamma_w = 6 * u / b * (2 * n + 1) / (3 * n)
    assert np.allclose(eta[5:-5], K * gamma_w[5:-5] ** (n - 1) * 1e3, rtol=1e-3)
    assert [t.get_text() for t in ax.texts] == ["η per segment needs n′ from 3 segments or more"]
    plt.close(fig)
