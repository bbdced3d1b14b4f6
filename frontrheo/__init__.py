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
from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("frontrheo")
except PackageNotFoundError:  # running from a source tree without installing
    __version__ = "0+unknown"

from .analysis import Analysis, Rheology, analyze_trace, analyze_video  # noqa: E402
from .config import Setup, build_setup, resolve_setup  # noqa: E402
from .errors import FrontrheoError  # noqa: E402
from .kinematics import FrontTrace  # noqa: E402
from .output import write_results  # noqa: E402
from .theory import Channel, Tube  # noqa: E402

__all__ = ["Analysis", "Rheology", "analyze_trace", "analyze_video", "Setup", "build_setup",
           "resolve_setup", "FrontrheoError", "FrontTrace", "write_results", "Channel", "Tube",
           "__version__"]
