"""``agents.atomic.atomic_write``: the one way files are written (results, checkpoints, agents, curves)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

from agents.atomic import atomic_write


def test_writes_text_bytes_and_writers_creating_the_folder(tmp_path):
    d = tmp_path / "a" / "b"
    assert atomic_write(d / "t.txt", "héllo").read_text(encoding="utf-8") == "héllo"
    assert atomic_write(d / "b.bin", b"\x00\x01").read_bytes() == b"\x00\x01"
    assert atomic_write(d / "f.bin", lambda f: f.write(b"file")).read_bytes() == b"file"

    def by_path(p: str) -> None:
        with open(p, "w") as f:
            f.write("path")

    assert atomic_write(d / "p.txt", by_path, binary_file=False).read_text() == "path"
    assert sorted(os.listdir(d)) == ["b.bin", "f.bin", "p.txt", "t.txt"]  # no temporary left


@pytest.mark.parametrize("binary_file", [True, False])
def test_a_writer_that_fails_leaves_the_old_file_and_no_temporary(tmp_path, binary_file):
    path = tmp_path / "keep.json"
    path.write_text("old")

    def dies(target):
        if binary_file:
            target.write(b"partial")
        else:
            with open(target, "w") as f:
                f.write("partial")
        raise OSError("disk full")

    with pytest.raises(OSError, match="disk full"):
        atomic_write(path, dies, binary_file=binary_file)
    assert path.read_text() == "old" and os.listdir(tmp_path) == ["keep.json"]


def test_permissions_follow_the_umask_and_bad_data_is_refused(tmp_path):
    old = os.umask(0o022)
    try:
        for i, data in enumerate(["t", b"b", bytearray(b"ba"), memoryview(b"mv"), lambda f: f.write(b"w")]):
            p = atomic_write(tmp_path / f"f{i}", data)
            assert p.stat().st_mode & 0o777 == 0o644, data
        assert (tmp_path / "f3").read_bytes() == b"mv"
    finally:
        os.umask(old)
    with pytest.raises(TypeError, match="int"):
        atomic_write(tmp_path / "x", 3)
    assert not (tmp_path / "x").exists()


def test_a_benchmark_block_replaces_only_its_own_markers(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """benchmarks/markdown_block.py: a script's block goes between its markers, the rest of the page unchanged; a
    page without them gets it appended; a page with two pairs is refused before anything is written."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    import markdown_block

    page = tmp_path / "p.md"
    page.write_text("intro\n<!-- x:begin -->\nold\n<!-- x:end -->\n<!-- y:begin -->\nkeep\n<!-- y:end -->\nend\n")
    markdown_block.write(page, "x", "new table")
    assert page.read_text() == ("intro\n<!-- x:begin -->\nnew table\n<!-- x:end -->\n<!-- y:begin -->\nkeep\n"
                                "<!-- y:end -->\nend\n")
    markdown_block.write(page, "z", "added")
    assert page.read_text().endswith("end\n\n<!-- z:begin -->\nadded\n<!-- z:end -->\n")
    twice = tmp_path / "twice.md"
    twice.write_text("<!-- x:begin -->\n<!-- x:end -->\n<!-- x:begin -->\n<!-- x:end -->\n")
    with pytest.raises(ValueError, match="found 2 begin"):
        markdown_block.check(twice, "x")
    assert twice.read_text().count("x:begin") == 2
    # the command a page quotes: the script under benchmarks/, its arguments shell-quoted
    assert markdown_block.command("/any/where/benchmarks/x.py", ["--markdown", "docs/b.md", "--ids", "a b"]) == \
        "python3 benchmarks/x.py --markdown docs/b.md --ids 'a b'"
    # the block's first line: the variables as this process ran with them (not as the script assumes), the note
    monkeypatch.setenv("OMP_NUM_THREADS", "2")
    markdown_block.publish(page, "x", "/b/benchmarks/x.py", ["--fast"], "| t |", note="one run",
                           env=("OMP_NUM_THREADS",))
    assert "<!-- x:begin -->\nCommand: `OMP_NUM_THREADS=2 python3 benchmarks/x.py --fast` (one run)\n\n| t |\n" \
        in page.read_text()
