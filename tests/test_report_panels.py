"""The report's panels: a legend of what was drawn, and none (no Matplotlib warning) where a
panel has nothing labelled to show."""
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
    legend = ax.get_legend()
    plt.close(fig)
    return legend


def test_a_panel_with_nothing_labelled_has_no_legend_and_warns_nothing():
    assert _panel(pd.DataFrame(columns=["x_mid_mm", "v_mm_s", "v_err_mm_s"])) is None


def test_a_panel_with_segments_has_their_legend():
    seg = pd.DataFrame({"x_mid_mm": [1.0, 2.0], "v_mm_s": [5.0, 4.0], "v_err_mm_s": [0.1, 0.1]})
    legend = _panel(seg)
    assert [t.get_text() for t in legend.get_texts()] == ["segments"]
