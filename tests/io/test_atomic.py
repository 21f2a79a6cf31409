"""Tests for phonglab.io.atomic: temporary name in the destination folder, rename on success."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import pytest

from phonglab.io.atomic import atomic_output, atomic_write


def _listing(directory: Path) -> list[str]:
    return sorted(p.name for p in directory.iterdir())


class TestAtomicOutput:
    def test_success_writes_destination_and_leaves_no_temporary(self, tmp_path):
        destination = tmp_path / "image.exr"
        with atomic_output(destination) as tmp:
            assert tmp.parent == tmp_path
            assert tmp.name.startswith(".image.exr.tmp-")
            assert not destination.exists()
            tmp.write_bytes(b"complete")
        assert destination.read_bytes() == b"complete"
        assert _listing(tmp_path) == ["image.exr"]

    def test_exception_midway_keeps_existing_file_byte_identical(self, tmp_path):
        destination = tmp_path / "out.png"
        original = bytes(range(256)) * 3
        destination.write_bytes(original)
        with pytest.raises(RuntimeError, match="disk on fire"):
            with atomic_output(destination) as tmp:
                with open(tmp, "wb") as stream:
                    stream.write(b"partial")
                    stream.flush()
                    raise RuntimeError("disk on fire")
        assert destination.read_bytes() == original
        assert _listing(tmp_path) == ["out.png"]

    def test_exception_without_existing_file_creates_nothing(self, tmp_path):
        with pytest.raises(ValueError):
            with atomic_output(tmp_path / "new.bin") as tmp:
                tmp.write_bytes(b"half")
                raise ValueError("bad")
        assert _listing(tmp_path) == []

    def test_keyboard_interrupt_also_cleans_up(self, tmp_path):
        destination = tmp_path / "a.txt"
        destination.write_text("old")
        with pytest.raises(KeyboardInterrupt):
            with atomic_output(destination) as tmp:
                tmp.write_text("new")
                raise KeyboardInterrupt
        assert destination.read_text() == "old"
        assert _listing(tmp_path) == ["a.txt"]

    def test_replaces_existing_file_and_keeps_its_mode(self, tmp_path):
        destination = tmp_path / "a.txt"
        destination.write_text("old")
        os.chmod(destination, 0o640)
        with atomic_output(destination) as tmp:
            tmp.write_text("new")
        assert destination.read_text() == "new"
        assert stat.S_IMODE(destination.stat().st_mode) == 0o640

    def test_new_file_gets_umask_mode_not_mkstemp_0600(self, tmp_path):
        previous = os.umask(0o022)
        try:
            with atomic_output(tmp_path / "a.txt") as tmp:
                tmp.write_text("x")
        finally:
            os.umask(previous)
        assert stat.S_IMODE((tmp_path / "a.txt").stat().st_mode) == 0o644

    def test_missing_folder_raises(self, tmp_path):
        with pytest.raises(FileNotFoundError):
            with atomic_output(tmp_path / "missing" / "a.txt"):
                pass  # pragma: no cover

    def test_temporary_removed_by_caller_is_an_error(self, tmp_path):
        destination = tmp_path / "a.txt"
        destination.write_text("old")
        with pytest.raises(FileNotFoundError):
            with atomic_output(destination) as tmp:
                tmp.unlink()
        assert destination.read_text() == "old"
        assert _listing(tmp_path) == ["a.txt"]


class TestAtomicWrite:
    def test_calls_writer_with_temporary_path(self, tmp_path):
        seen = []

        def writer(tmp: Path) -> None:
            seen.append(tmp)
            tmp.write_text("payload")

        result = atomic_write(tmp_path / "f.txt", writer)
        assert result == tmp_path / "f.txt"
        assert result.read_text() == "payload"
        assert seen[0].parent == tmp_path and seen[0] != result
        assert not seen[0].exists()

    def test_failing_writer_leaves_existing_file(self, tmp_path):
        destination = tmp_path / "f.txt"
        destination.write_bytes(b"\x00keep\xff")

        def writer(tmp: Path) -> None:
            tmp.write_bytes(b"garbage")
            raise OSError("no space left")

        with pytest.raises(OSError, match="no space left"):
            atomic_write(destination, writer)
        assert destination.read_bytes() == b"\x00keep\xff"
        assert _listing(tmp_path) == ["f.txt"]
