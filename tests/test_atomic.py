"""cip_bt.atomic: files written whole or not at all, with the modes the umask gives."""

from __future__ import annotations

import os
import stat

import pytest

from cip_bt.atomic import atomic_path, write_atomically


@pytest.fixture
def umask_027():
    old = os.umask(0o027)
    yield 0o027
    os.umask(old)


def _mode(path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


def test_a_new_file_gets_the_mode_the_umask_gives_not_a_private_one(tmp_path, umask_027):
    written = write_atomically(tmp_path / "a.txt", b"one")
    assert written.read_bytes() == b"one" and _mode(written) == 0o640
    with atomic_path(tmp_path / "b.bin") as tmp:
        tmp.write_bytes(b"two")
    assert (tmp_path / "b.bin").read_bytes() == b"two" and _mode(tmp_path / "b.bin") == 0o640
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt", "b.bin"]


def test_a_failed_write_keeps_the_previous_file_and_leaves_no_temporary(tmp_path, monkeypatch):
    target = write_atomically(tmp_path / "a.txt", b"old")

    def refuse(*args):
        raise OSError("disk full")

    monkeypatch.setattr("cip_bt.atomic.os.replace", refuse)
    with pytest.raises(OSError, match="disk full"):
        write_atomically(target, b"new")
    with pytest.raises(OSError, match="disk full"), atomic_path(target) as tmp:
        tmp.write_bytes(b"new")
    assert target.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["a.txt"]


def test_a_writer_that_raises_leaves_the_target_as_it_was(tmp_path):
    with pytest.raises(RuntimeError, match="half"), atomic_path(tmp_path / "sub" / "c") as tmp:
        tmp.write_bytes(b"half")
        raise RuntimeError("half written")
    assert list((tmp_path / "sub").iterdir()) == []


def test_before_rename_runs_after_the_data_is_written(tmp_path):
    seen = []
    target = tmp_path / "d"
    write_atomically(target, b"data", before_rename=lambda: seen.append(target.exists()))
    assert seen == [False] and target.read_bytes() == b"data"
