"""Progress bars for long work (frames, recordings), silenced by ``--quiet``."""
from __future__ import annotations

import sys

from tqdm import tqdm


class Progress:
    """A tqdm bar on stderr whose total may be learnt on the first update.

    ``update(done, total)`` takes the index of the item just started (0-based); the bar is
    redrawn every ``every`` items (1 for slow items such as whole recordings).
    """

    def __init__(self, unit: str, quiet: bool = False, total: int | None = None, every: int = 16):
        self.quiet = quiet
        self.every = every
        self.bar = None if quiet else tqdm(total=total or None, unit=unit[:-1] if unit.endswith("s") else unit,
                                           file=sys.stderr, dynamic_ncols=True, leave=False,
                                           disable=None)

    def update(self, index: int, total: int | None = None) -> None:
        if self.bar is None:
            return
        if total and not self.bar.total:
            self.bar.total = total
        self.bar.n = index + 1
        if index % self.every == 0:
            self.bar.refresh()

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc) -> None:
        if self.bar is not None:
            self.bar.close()
