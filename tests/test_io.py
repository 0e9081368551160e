"""Safe outputs: atomic writes keep the old file on failure; usual permissions; folder refusal."""

import os

import pytest

from antenna_drake import io


def test_atomic_write_replaces_and_keeps_permissions(tmp_path):
    p = tmp_path / "a.txt"
    io.atomic_write_text(p, "one")
    io.atomic_write_text(p, "two")
    assert p.read_text() == "two"
    mask = os.umask(0)
    os.umask(mask)
    assert (os.stat(p).st_mode & 0o777) == (0o666 & ~mask)
    assert [x.name for x in tmp_path.iterdir()] == ["a.txt"]


def test_failed_write_keeps_old_content(tmp_path, monkeypatch):
    p = tmp_path / "a.txt"
    io.atomic_write_text(p, "precious")

    def fail(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(OSError, match="disk full"):
        io.atomic_write_text(p, "garbage")
    assert p.read_text() == "precious"
    assert [x.name for x in tmp_path.iterdir()] == ["a.txt"]  # temporary file removed


def test_check_output_dir(tmp_path):
    d = tmp_path / "out"
    assert io.check_output_dir(d) == d and not d.exists()  # refuses or accepts without touching anything
    d.mkdir()
    (d / "x").write_text("1")
    with pytest.raises(io.OutputExistsError, match="not empty.*--force"):
        io.check_output_dir(d)
    assert io.check_output_dir(d, force=True) == d
    f = tmp_path / "file"
    f.write_text("")
    with pytest.raises(io.OutputExistsError, match="not a folder"):
        io.check_output_dir(f, force=True)
