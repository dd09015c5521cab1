"""``write_atomic``: whole files, planted links never followed, nothing left on failure."""

from __future__ import annotations

import os
import stat

import pytest

from regret_search_env.files import write_atomic


def test_writes_text_and_bytes_with_the_given_mode(tmp_path):
    write_atomic(tmp_path / "a.json", '{"x": 1}')
    assert (tmp_path / "a.json").read_text() == '{"x": 1}'
    write_atomic(tmp_path / "b.bin", b"\x00\x01", mode=0o600)
    assert (tmp_path / "b.bin").read_bytes() == b"\x00\x01"
    assert stat.S_IMODE(os.stat(tmp_path / "b.bin").st_mode) == 0o600
    assert stat.S_IMODE(os.stat(tmp_path / "a.json").st_mode) == 0o644


def test_planted_links_at_old_temporary_names_are_never_followed(tmp_path):
    victim = tmp_path / "victim"
    victim.write_text("keep")
    target = tmp_path / "out.json"
    for name in (f".{target.name}.{os.getpid()}.tmp", f"{target.name}.tmp", ".out.json.tmp"):
        (tmp_path / name).symlink_to(victim)
    write_atomic(target, "new")
    assert target.read_text() == "new" and victim.read_text() == "keep"


def test_a_symlink_at_the_target_is_replaced_not_written_through(tmp_path):
    victim = tmp_path / "victim"
    victim.write_text("keep")
    target = tmp_path / "out.json"
    target.symlink_to(victim)
    write_atomic(target, "new")
    assert not target.is_symlink() and target.read_text() == "new"
    assert victim.read_text() == "keep"


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch):
    target = tmp_path / "out.json"
    target.write_text("old")

    def broken(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", broken)
    with pytest.raises(OSError, match="disk full"):
        write_atomic(target, "new")
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.json"]
