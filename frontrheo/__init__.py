"""frontrheo — microfluidic front rheometry from filling videos.

Input units are text with units at the edge (``"300um"``) and SI floats inside; output
tables name their unit in every column (``x_mm``, ``tau_w_Pa``).

Public API::

    from frontrheo import Setup, analyze_video, analyze_trace, write_results
    setup = Setup(height=300e-6, width=1e-3, pressure=500.0, tubes=(Tube(0.05, 125e-6),))
    analysis = analyze_video("video.avi", setup)
    write_results(analysis, "results/video")

Physics lives in :mod:`frontrheo.theory` and :mod:`frontrheo.rheology`; synthetic test
videos in :mod:`frontrheo.synthetic`.
"""
import importlib
from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("frontrheo")
except PackageNotFoundError:  # running from a source tree without installing
    __version__ = "0+unknown"

#: the public API and the module each name lives in, imported on first use (PEP 562): a user
#: of frontrheo.theory alone (the sph package) does not pay the 1.2 s import of the video and
#: fitting stack (OpenCV, lmfit, pint, dask)
_API = {"Analysis": "analysis", "Rheology": "analysis", "analyze_trace": "analysis",
        "analyze_video": "analysis", "Setup": "config", "build_setup": "config",
        "resolve_setup": "config", "FrontrheoError": "errors", "FrontTrace": "kinematics",
        "write_results": "output", "Channel": "theory", "Tube": "theory"}

__all__ = [*_API, "__version__"]


def __getattr__(name):
    if name in _API:
        return getattr(importlib.import_module(f".{_API[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted([*globals(), *_API])
