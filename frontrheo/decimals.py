"""Numbers for people: a value at a fixed number of decimals where that shows it, and at
significant figures where it would not (η = 0.0000 mPa·s for 3e-5 says nothing)."""


def fixed(value: float, places: int = 4) -> str:
    """``value`` at ``places`` decimals if it has at least three significant figures there and is
    below 10⁶, otherwise at ``places`` significant figures (NaN and ±inf as Python writes them)."""
    if value != value or abs(value) == float("inf"):
        return f"{value}"
    if value == 0 or 10.0 ** (2 - places) <= abs(value) < 1e6:
        return f"{value:.{places}f}"
    return f"{value:.{places}g}"
