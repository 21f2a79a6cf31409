"""The batch tests' shared reference: the sweep rendered once, uninterrupted, in this process, without reuse."""

from __future__ import annotations

import subprocess
import sys

import pytest

from helpers.batch_sweep import NAMES, SWEEP, SWEEP_TOML, outputs, write_toml
from phonglab.batch import run


@pytest.fixture(scope="session")
def reference(tmp_path_factory) -> dict[str, bytes]:
    """The sweep's files, name → bytes.

    A subprocess renders one job first so that numba's on-disk cache of the shading kernel exists before
    this process or any worker needs it: a freshly compiled kernel and one loaded from the cache differ in the
    last bits of some pixels (seen with numba 0.68), so processes must agree on which one they run for their
    bytes to agree. That is a shading-kernel property, not the batch's."""
    warm = tmp_path_factory.mktemp("warm")
    one_job = SWEEP_TOML.replace("[4, 16, 64, 128]", "[4]").replace("[-1, 1]", "[0]")
    subprocess.run([sys.executable, "-m", "phonglab", "batch", str(write_toml(warm / "jobs.toml", one_job)),
                    "-o", str(warm / "out"), "--workers", "0", "-q"], check=True, timeout=120)
    outdir = tmp_path_factory.mktemp("reference")
    assert run(SWEEP, outdir, workers=0, reuse=False).exit_code == 0  # one trace per render: no G-buffer shared
    files = outputs(outdir)
    assert sorted(files) == sorted(f"{n}.{k}" for n in NAMES for k in ("exr", "png"))
    return files
