"""harvib.base.files: an output file is replaced whole or not at all, with open()'s permissions."""

from __future__ import annotations

import os
import stat

import pytest

from harvib.base.files import replaced_atomically, write_atomically


@pytest.mark.parametrize("umask", [0o022, 0o027, 0o077])
def test_new_file_gets_0666_less_the_umask(tmp_path, umask):
    old = os.umask(umask)
    try:
        out = write_atomically(tmp_path / "model.toml", "ka1 = 1.0\n")
    finally:
        os.umask(old)
    assert stat.S_IMODE(os.stat(out).st_mode) == 0o666 & ~umask
    assert out.read_text(encoding="utf-8") == "ka1 = 1.0\n"


def test_str_is_written_as_utf8_and_bytes_as_given(tmp_path):
    assert write_atomically(tmp_path / "a.txt", "Z向加速度").read_bytes() == "Z向加速度".encode()
    assert write_atomically(tmp_path / "b.pdf", b"%PDF-1.7\x00\xff").read_bytes() == b"%PDF-1.7\x00\xff"


def test_a_failure_in_the_block_keeps_the_old_file_and_leaves_nothing(tmp_path):
    out = tmp_path / "day.csv"
    out.write_text("old\n")
    with pytest.raises(RuntimeError, match="writer failed"), replaced_atomically(out) as tmp:
        tmp.write_text("half")
        raise RuntimeError("writer failed")
    assert out.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["day.csv"]


def test_the_block_writes_a_fresh_empty_file_beside_the_target(tmp_path):
    out = tmp_path / "index.csv"
    out.write_text("old content that must not show through\n")
    with replaced_atomically(out) as tmp:
        assert tmp.parent == tmp_path and tmp.name.startswith(".index.csv.") and tmp.stat().st_size == 0
        tmp.write_text("new\n")
    assert out.read_text() == "new\n" and not tmp.exists()


def test_a_missing_folder_is_an_oserror_naming_nothing_written(tmp_path):
    with pytest.raises(FileNotFoundError):
        write_atomically(tmp_path / "no_such_folder" / "x.txt", "x")
    assert list(tmp_path.iterdir()) == []
