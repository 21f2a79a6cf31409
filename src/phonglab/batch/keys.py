"""Dotted keys into scene documents (`phonglab._keys`, shared by jobs files and the command line's ``--set``)."""

from .._keys import *  # noqa: F403
from .._keys import __all__ as __all__
