"""The real footage shipped with the tests (tests/data/wettingfront_example.mp4, JSS95/WettingFront's
sample, licence beside it) and the reference its own project tracks it with."""
from pathlib import Path

import numpy as np

#: a wetting front rising through a porous sheet, filmed from above: no walls, a brightening background
REAL_FOOTAGE = Path(__file__).resolve().parents[2] / "tests" / "data" / "wettingfront_example.mp4"


def row_jump_reference(path: str | Path = REAL_FOOTAGE) -> np.ndarray:
    """Per frame, the front's row in px from the frame's bottom edge by WettingFront's own
    method: the row of the largest jump of the row-mean grey level."""
    import cv2

    cap = cv2.VideoCapture(str(path))
    rows_px = []
    while True:
        ok, frame = cap.read()
        if not ok:
            break
        rows = cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY).astype(float).mean(axis=1)
        rows_px.append(rows.size - 1 - np.argmax(np.abs(np.diff(rows))))
    cap.release()
    return np.asarray(rows_px, float)
