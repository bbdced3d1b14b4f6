"""The argument parser of the command lines (``frontrheo``, ``sph``): argparse whose usage
errors are one line, as every other error of those commands is, and which takes a value that
starts with a minus and a digit (``--inlet-offset -1mm``) as a value, not as a flag."""
import argparse
import re

#: what argparse takes for a value rather than a flag: a minus, then a digit (or ".digit"). Its own
#: test accepts plain numbers only (-1, -.5), so that ``--inlet-offset -1mm`` read as a flag "-1mm"
NEGATIVE_VALUE = re.compile(r"^-\.?\d")


class OneLineParser(argparse.ArgumentParser):
    """argparse with one-line usage errors (``error: ...``, exit 2) and negative quantities
    with units as values."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        # argparse's test of a negative number (no option of these parsers looks like one)
        self._negative_number_matcher = NEGATIVE_VALUE

    def error(self, message: str):
        self.exit(2, f"error: {message} (see {self.prog} --help)\n")
