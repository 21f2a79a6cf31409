"""Timing and comparison helpers of scripts/bench.py and its section modules (stdlib at import time).

``USER_ENVIRONMENT`` is the environment the benchmark was started with (this module is imported before
`bench.main` sets thread counts): what the ``phonglab`` processes it times run under.
"""

from __future__ import annotations

import math
import os
import statistics
import tempfile
import time
from pathlib import Path

USER_ENVIRONMENT = {key: value for key, value in os.environ.items() if key != "PYTHONDONTWRITEBYTECODE"}
USER_ENVIRONMENT["PYTHONPYCACHEPREFIX"] = str(Path(tempfile.gettempdir()) / "phonglab-bench-bytecode")
"""The environment the benchmark was started with: what `phonglab render`, `phonglab batch` and the peer
processes run under, except that their bytecode is kept (in a private cache, whatever
``PYTHONDONTWRITEBYTECODE`` says), as an installed package and its peers have their ``.pyc`` files."""


def mesa_required() -> bool:
    return os.environ.get("PHONGLAB_REQUIRE_MESA", "") not in ("", "0")


def size_for(megapixels: float) -> tuple[int, int]:
    """A 16:9 (width, height) with about ``megapixels`` million pixels."""
    height = max(1, round(math.sqrt(megapixels * 1e6 * 9 / 16)))
    return max(1, round(megapixels * 1e6 / height)), height


def median(values) -> float:
    return float(statistics.median(values))


GAP_S = 0.02
"""Idle time before each timed call, so that the threads of the previous call (OpenMP workers spin for a while
after a parallel region) have gone to sleep and do not compete with the next one."""


def interleaved(calls: dict, repeats: dict | int, warm_up: bool = True) -> dict[str, list[float]]:
    """Time each callable ``repeats[name]`` times, one of each per round.

    Each is called once untimed first, unless the caller has warmed them up.
    """
    counts = {name: repeats if isinstance(repeats, int) else repeats[name] for name in calls}
    if warm_up:
        for call in calls.values():
            call()
    times: dict[str, list[float]] = {name: [] for name in calls}
    for round_ in range(max(counts.values(), default=0)):
        for name, call in calls.items():
            if round_ < counts[name]:
                time.sleep(GAP_S)
                start = time.perf_counter()
                call()
                times[name].append(time.perf_counter() - start)
    return times


def paired_ratio(numerator: list[float], denominator: list[float]) -> float:
    """Median over rounds of numerator/denominator measured in the same round."""
    return median([a / b for a, b in zip(numerator, denominator, strict=True)])


def difference(image, reference) -> dict:
    """Largest and mean absolute difference of two images, and the largest relative to the reference's peak."""
    import numpy as np

    delta = np.abs(np.asarray(image, np.float64) - np.asarray(reference, np.float64))
    peak = float(np.max(np.abs(reference)))
    return {"max_abs": float(delta.max()), "mean_abs": float(delta.mean()),
            "max_rel_to_peak": float(delta.max() / peak) if peak > 0 else float("nan"), "reference_peak": peak}


def finite_or_null(value):
    """``value`` with every NaN or infinity replaced by None (strict JSON has neither)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {key: finite_or_null(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite_or_null(item) for item in value]
    return value


def write_atomic(path: Path, data: bytes) -> None:
    """Write to a temporary file in the same folder, then rename into place."""
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(handle, "wb") as stream:
            stream.write(data)
        os.chmod(temporary, 0o644)
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
