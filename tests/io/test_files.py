"""phonglab.io.files: input files are regular files of bounded size; reads never block or run away."""

from __future__ import annotations

import os

import pytest

from phonglab.errors import JobsError
from phonglab.io.files import check_regular, read_limited
from phonglab.io.toml import read_toml


class TestCheckRegular:
    def test_regular_file_gives_its_size(self, tmp_path):
        path = tmp_path / "a.toml"
        path.write_bytes(b"x" * 37)
        assert check_regular(path, "scene") == 37

    def test_missing_file(self, tmp_path):
        with pytest.raises(ValueError, match=r"a\.toml: no such scene file$"):
            check_regular(tmp_path / "a.toml", "scene")

    def test_character_device_dev_zero(self):
        with pytest.raises(ValueError, match=r"^/dev/zero: not a regular file \(a character device\)"):
            check_regular("/dev/zero", "EXR")

    def test_symlink_to_dev_zero_is_refused_by_its_target(self, tmp_path):
        link = tmp_path / "z.exr"
        link.symlink_to("/dev/zero")
        with pytest.raises(ValueError, match=r"z\.exr: not a regular file \(a character device\)"):
            check_regular(link, "EXR")

    def test_folder(self, tmp_path):
        with pytest.raises(JobsError, match=r"not a regular file \(a folder\)"):
            check_regular(tmp_path, "jobs", JobsError)


class TestReadLimited:
    def test_reads_the_whole_file(self, tmp_path):
        path = tmp_path / "a.toml"
        path.write_bytes(b"abc\n")
        assert read_limited(path, "scene") == b"abc\n"

    def test_file_at_the_limit_is_read(self, tmp_path):
        path = tmp_path / "a.toml"
        path.write_bytes(b"x" * 100)
        assert len(read_limited(path, "scene", limit=100)) == 100

    def test_file_over_the_limit_is_refused_unread(self, tmp_path):
        path = tmp_path / "a.toml"
        path.write_bytes(b"x" * (2**20 + 1))
        with pytest.raises(ValueError, match=r"a\.toml: the scene file is larger than 1 MiB"):
            read_limited(path, "scene", limit=2**20)

    def test_dev_zero_is_refused_not_read_until_memory_runs_out(self):
        with pytest.raises(ValueError, match=r"^/dev/zero: not a regular file"):
            read_limited("/dev/zero", "scene")

    def test_folder_is_refused_by_name(self, tmp_path):
        with pytest.raises(ValueError, match=rf"^{tmp_path}: not a regular file \(a folder\)"):
            read_limited(tmp_path, "jobs")

    def test_fifo_does_not_block(self, tmp_path):
        fifo = tmp_path / "scene.toml"
        os.mkfifo(fifo)  # no writer: opening it for reading without O_NONBLOCK would block forever
        with pytest.raises(ValueError, match=r"scene\.toml: not a regular file \(a FIFO\)"):
            read_limited(fifo, "scene")


class TestReadToml:
    def test_deeply_nested_array_is_a_syntax_error_not_a_recursion_error(self, tmp_path):
        path = tmp_path / "deep.toml"
        path.write_text("a = " + "[" * 5000 + "]" * 5000 + "\n")
        with pytest.raises(JobsError, match=r"^deep\.toml: TOML syntax error: .*nested too deeply"):
            read_toml(path, "jobs", JobsError)

    def test_document_and_bytes(self, tmp_path):
        path = tmp_path / "a.toml"
        path.write_text("x = 1\n")
        assert read_toml(path, "jobs", JobsError) == ({"x": 1}, b"x = 1\n")
