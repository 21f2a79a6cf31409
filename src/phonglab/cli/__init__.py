"""The command line: the only place that touches argv, the terminal and exit codes."""

from .main import main

__all__ = ["main"]
