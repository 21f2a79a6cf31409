"""The batch manifest, ``OUTDIR/manifest.jsonl``, and the check that a job's outputs are what it recorded.

The manifest gets one JSON line per finished job (flushed at once; fsynced once per render group, see
`Manifest.append`): the job's index, id, name, scene,
overrides, sweep values, status, error, output files with their SHA-256, timings, worker, ``reused_trace``
(the job whose traced G-buffer it shaded, for a job that shared one; else null) and ``reused_render`` (the job
whose render made its files, for a job that shared one; else null). A job is *done*
when its latest record is ``ok`` and each output file exists, has the recorded SHA-256 and a readable EXR/PNG
header; anything else (no record, a partial or foreign file, a changed file) is rendered again. A job's id
hashes its final scene document, its options and the phonglab version, so editing the jobs or scene file makes
the changed jobs new jobs.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import IO, Any

from .jobs import Job

__all__ = ["MANIFEST_NAME", "OUTPUT_KINDS", "Manifest", "verified"]

MANIFEST_NAME = "manifest.jsonl"
"""The manifest's file name inside OUTDIR."""

OUTPUT_KINDS = ("exr", "png")
"""The files every job writes, ``OUTDIR/<name>.<kind>``."""


class Manifest:
    """``OUTDIR/manifest.jsonl``: one JSON object per line, appended, each line flushed (and fsynced when asked).

    Reading skips lines that are not complete JSON objects (a crash can cut the last line short, a corrupted
    file can hold anything, arrays nested too deeply for the parser included); opening
    for appending first cuts such a partial last line off, so every line stays a whole record.

    Parameters
    ----------
    path
        The manifest file (it need not exist yet).
    """

    def __init__(self, path: Path) -> None:
        self.path = path
        self._stream: IO[bytes] | None = None

    def records(self) -> list[dict[str, Any]]:
        """Every complete record, in file order."""
        try:
            data = self.path.read_bytes()
        except FileNotFoundError:
            return []
        records = []
        for line in data.split(b"\n"):
            try:
                record = json.loads(line)
            except (ValueError, RecursionError):  # not JSON (a cut or corrupted line), or nested too deeply
                continue
            if isinstance(record, dict):
                records.append(record)
        return records

    def latest(self) -> dict[str, dict[str, Any]]:
        """The last job record of each job id."""
        return {r["id"]: r for r in self.records() if r.get("record") == "job" and isinstance(r.get("id"), str)}

    def __enter__(self) -> Manifest:
        new = not self.path.exists()
        self._stream = open(self.path, "ab")
        self._repair()
        if new:
            _fsync_directory(self.path.parent)
        return self

    def __exit__(self, *exc_info: object) -> None:
        self._sync()
        self._open().close()
        self._stream = None

    def _open(self) -> IO[bytes]:
        if self._stream is None:
            raise RuntimeError("the manifest is not open for appending (use it as a context manager)")
        return self._stream

    def _repair(self) -> None:
        stream = self._open()
        size = stream.seek(0, os.SEEK_END)
        if size == 0:
            return
        data = self.path.read_bytes()
        if data.endswith(b"\n"):
            return
        stream.truncate(data.rfind(b"\n") + 1)
        stream.seek(0, os.SEEK_END)
        self._sync()

    def append(self, record: Mapping[str, Any], durable: bool = True) -> None:
        """Write one record as a line, handed to the OS at once; with ``durable``, fsync it and those before it.

        A line handed to the OS survives the end of this process, a SIGKILL included; one not yet fsynced can
        be lost to a power cut or an OS crash, and its job is then rendered again (a job counts as done only
        by a record whose files are there with its hashes, `verified`, so a lost line never makes a job done).
        The batch makes a render group's records durable together, after its last job (and on closing).
        """
        line = json.dumps(record, sort_keys=True, ensure_ascii=False, allow_nan=False, default=str)
        stream = self._open()
        stream.write((line + "\n").encode("utf-8"))
        stream.flush()
        if durable:
            self._sync()

    def _sync(self) -> None:
        stream = self._open()
        stream.flush()
        os.fsync(stream.fileno())


def _fsync_directory(directory: Path) -> None:
    with contextlib.suppress(OSError):
        fd = os.open(directory, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


# ---------------------------------------------------------------------------------------------------------
# Verifying outputs


def _sha256_file(path: Path) -> str | None:
    digest = hashlib.sha256()
    try:
        with open(path, "rb") as stream:
            for block in iter(lambda: stream.read(1 << 20), b""):
                digest.update(block)
    except OSError:
        return None
    return digest.hexdigest()


def _header_readable(kind: str, path: Path) -> bool:
    """Whether the EXR or PNG reader accepts the file's header."""
    try:
        if kind == "exr":
            import OpenEXR

            return bool(OpenEXR.isOpenExrFile(str(path))) and bool(
                OpenEXR.File(str(path), header_only=True).header())
        import png as pypng

        with open(path, "rb") as stream:
            pypng.Reader(file=stream).preamble()
        return True
    except Exception:  # the readers raise assorted errors on truncated or foreign files
        return False


def verified(job: Job, record: Mapping[str, Any] | None, outdir: Path) -> bool:
    """Whether ``record`` says ``job`` succeeded and its files are there, unchanged and readable.

    Parameters
    ----------
    job
        The job.
    record
        Its latest manifest record, or None.
    outdir
        The batch's output folder.

    Returns
    -------
    bool
        True when the job is done and need not be rendered again.
    """
    if not record or record.get("status") != "ok" or record.get("name") != job.name:
        return False
    outputs = record.get("outputs")
    if not isinstance(outputs, Mapping):
        return False
    for kind in OUTPUT_KINDS:
        entry = outputs.get(kind)
        expected = f"{job.name}.{kind}"
        if not isinstance(entry, Mapping) or entry.get("file") != expected:
            return False
        path = outdir / expected
        if _sha256_file(path) != entry.get("sha256") or not _header_readable(kind, path):
            return False
    return True
