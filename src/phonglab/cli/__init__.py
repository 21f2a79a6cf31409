"""The command line: the only place that touches argv, the terminal and exit codes.

`main` (parser, dispatch, error reporting), `exit_codes` (the one exit-code table), `progress` (the one
progress reporter) and `batch` (``phonglab batch``).
"""

from .main import main

__all__ = ["main"]
