"""Tests for phonglab.io.atomic: temporary name in the destination folder, rename on success."""

from __future__ import annotations

import errno
import os
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest

import phonglab.io.atomic as atomic
from phonglab.io.atomic import (
    atomic_files,
    atomic_output,
    atomic_write,
    remove_stale_temporaries,
    scratch_file,
    temporary_prefix,
)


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


def _hold_temporary(destination: Path, ready: Path) -> subprocess.Popen:
    """A process that opens an atomic write of ``destination`` and stops inside it (until killed)."""
    code = ("import sys, time; from pathlib import Path; from phonglab.io.atomic import atomic_output\n"
            "with atomic_output(sys.argv[1]) as tmp:\n"
            "    tmp.write_bytes(b'partial'); Path(sys.argv[2]).write_text(tmp.name); time.sleep(600)\n")
    process = subprocess.Popen([sys.executable, "-c", code, str(destination), str(ready)])
    for _ in range(600):
        if ready.exists() and ready.read_text():
            return process
        time.sleep(0.05)
    process.kill()
    raise AssertionError("the writer did not start")


@pytest.mark.skipif(sys.platform == "win32", reason="no flock: stale temporaries are kept")
class TestStaleTemporaries:
    def test_sigkilled_write_leaves_a_temporary_the_next_write_removes(self, tmp_path):
        destination = tmp_path / "default.exr"
        writer = _hold_temporary(destination, tmp_path / "ready")
        writer.kill()  # SIGKILL: no cleanup runs in the writer
        writer.wait(10)
        left = tmp_path / (tmp_path / "ready").read_text()
        assert left.exists() and left.name.startswith(".default.exr.tmp-")
        atomic_write(destination, lambda tmp: tmp.write_bytes(b"complete"))
        assert not left.exists()
        assert _listing(tmp_path) == ["default.exr", "ready"]

    def test_running_write_of_the_same_file_is_left_alone(self, tmp_path):
        destination = tmp_path / "default.exr"
        writer = _hold_temporary(destination, tmp_path / "ready")
        try:
            live = tmp_path / (tmp_path / "ready").read_text()
            assert remove_stale_temporaries(destination) == []
            atomic_write(destination, lambda tmp: tmp.write_bytes(b"complete"))
            assert live.read_bytes() == b"partial"
        finally:
            writer.kill()
            writer.wait(10)

    def test_only_temporaries_of_that_name_are_removed(self, tmp_path):
        mine = tmp_path / ".a.exr.tmp-abcd1234"
        others = [tmp_path / ".a.exr.tmp-abcd1234.tmp-zzzzzzzz", tmp_path / ".b.exr.tmp-abcd1234",
                  tmp_path / ".a.exr.tmp-", tmp_path / ".a.exr.tmp-a-b", tmp_path / "a.exr.tmp-abcd1234"]
        for path in (mine, *others):
            path.write_bytes(b"left over")
        assert remove_stale_temporaries(tmp_path / "a.exr") == [mine]
        assert all(path.exists() for path in others)

    def test_symlink_named_like_a_temporary_is_not_followed(self, tmp_path):
        target = tmp_path / "keep.txt"
        target.write_text("keep")
        (tmp_path / ".a.exr.tmp-abcd1234").symlink_to(target)
        assert remove_stale_temporaries(tmp_path / "a.exr") == []
        assert target.read_text() == "keep"


class TestTemporaryNames:
    def test_name_of_240_letters_writes(self, tmp_path):
        # ".NAME.tmp-XXXXXXXX" would be 254 + 4 bytes: over the 255-byte limit of a file name
        name = "a" * 240 + ".exr"
        atomic_write(tmp_path / name, lambda tmp: tmp.write_bytes(b"complete"))
        assert _listing(tmp_path) == [name]

    def test_long_name_prefix_fits_and_is_the_same_each_time(self):
        name = "é" * 200 + ".png"
        prefix = temporary_prefix(name)
        assert len(os.fsencode(prefix)) + 8 <= 255
        assert prefix == temporary_prefix(name) != temporary_prefix("é" * 201 + ".png")

    def test_short_name_prefix_keeps_the_name(self):
        assert temporary_prefix("default.exr") == ".default.exr.tmp-"

    def test_atomic_writer_inside_an_atomic_write_writes_the_outer_temporary(self, tmp_path):
        destination = tmp_path / "x.bin"
        with atomic_output(destination) as outer:
            atomic_write(outer, lambda inner: inner.write_bytes(b"nested"))
            assert _listing(tmp_path) == [outer.name]
        assert destination.read_bytes() == b"nested"
        assert _listing(tmp_path) == ["x.bin"]


class TestErrorsNameTheDestination:
    def test_full_disk_in_the_writer_is_about_the_destination(self, tmp_path):
        def full(tmp: Path) -> None:
            tmp.write_bytes(b"part")
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

        with pytest.raises(OSError) as info:
            atomic_write(tmp_path / "a.png", full)
        assert (info.value.errno, info.value.filename) == (errno.ENOSPC, str(tmp_path / "a.png"))
        assert _listing(tmp_path) == []

    def test_library_message_naming_the_temporary_names_the_destination(self, tmp_path):
        def failing(tmp: Path) -> None:
            raise OSError(errno.EIO, f'cannot write "{tmp}"')

        with pytest.raises(OSError) as info:
            atomic_write(tmp_path / "a.exr", failing)
        assert info.value.strerror == f'cannot write "{tmp_path / "a.exr"}"'

    def test_missing_folder_names_the_destination(self, tmp_path):
        with pytest.raises(FileNotFoundError) as info:
            atomic_write(tmp_path / "missing" / "a.txt", lambda tmp: None)
        assert info.value.filename == str(tmp_path / "missing" / "a.txt")


class TestAtomicFiles:
    def test_each_file_is_fsynced_and_the_folder_once_after_the_renames(self, tmp_path, monkeypatch):
        synced = []
        monkeypatch.setattr(atomic, "_fsync_file", lambda path: synced.append(("file", path.parent)))
        monkeypatch.setattr(atomic, "_fsync_directory",
                            lambda folder: synced.append(("folder", sorted(os.listdir(folder)))))
        atomic_files(tmp_path, {"a.exr": lambda tmp: tmp.write_bytes(b"a"), "a.png": lambda tmp: tmp.write_bytes(b"p")})
        assert synced == [("file", tmp_path), ("file", tmp_path), ("folder", ["a.exr", "a.png"])]


class TestScratchFile:
    def test_an_atomic_writer_writes_it_in_place_and_it_is_removed_afterwards(self, tmp_path):
        with scratch_file(".bin") as scratch:
            assert scratch.name.endswith(".bin") and scratch.read_bytes() == b""
            atomic_write(scratch, lambda tmp: tmp.write_bytes(b"payload"))
            assert scratch.read_bytes() == b"payload"
            assert [p.name for p in scratch.parent.iterdir() if p.name.startswith(f".{scratch.name}")] == []
        assert not scratch.exists()
