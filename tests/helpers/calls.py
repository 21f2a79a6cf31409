"""Recording the calls of a module's function in a test (through pytest's ``monkeypatch``)."""

from __future__ import annotations

from types import ModuleType
from typing import Any


def record_calls(monkeypatch, module: ModuleType, name: str) -> list[tuple[tuple[Any, ...], dict[str, Any]]]:
    """Wrap ``module.name`` for the test: each call from now on appends its ``(args, kwargs)`` to the list returned.

    The wrapped function still runs and returns its value; ``monkeypatch`` puts it back after the test.
    """
    calls: list[tuple[tuple[Any, ...], dict[str, Any]]] = []
    real = getattr(module, name)

    def recording(*args, **kwargs):
        calls.append((args, kwargs))
        return real(*args, **kwargs)

    monkeypatch.setattr(module, name, recording)
    return calls
