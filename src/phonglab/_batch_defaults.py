"""Defaults of `phonglab.batch` that ``phonglab batch --help`` shows: a module that imports nothing.

The command line builds its parser before it knows which command runs, so it reads these here instead of
importing the batch machinery (numpy, multiprocessing, the executors) for every command.
"""

__all__ = ["DEFAULT_RECYCLE_AFTER"]

DEFAULT_RECYCLE_AFTER = 100
"""Renders (render groups) a local worker process makes before it is replaced by a fresh one."""
