"""How rule scripts die and how files are written: one-line errors, umask modes, no leftovers."""

import os
import subprocess
import sys
import textwrap

import pandas as pd
import pytest
from conftest import REPO

from wheelgp.io import atomic_path, temporary_files, write_parquet, write_text


def run_script(tmp_path, body: str) -> subprocess.CompletedProcess:
    script = tmp_path / "script.py"
    script.write_text(
        textwrap.dedent(
            f"""
            from wheelgp.logs import log_to
            log = log_to({str(tmp_path / "job.log")!r}, "job")
            """
        )
        + textwrap.dedent(body)
    )
    env = {**os.environ, "PYTHONPATH": str(REPO / "workflow")}
    return subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, env=env, check=False
    )


def test_expected_error_is_one_line_on_stderr_and_a_traceback_in_the_log(tmp_path):
    result = run_script(
        tmp_path,
        """
        from wheelgp.ingest import IngestError
        raise IngestError("ingest: run_1.csv row 3 column force_x:\\n'abc' is not a number")
        """,
    )
    assert result.returncode == 1
    assert result.stderr == "ingest: run_1.csv row 3 column force_x: 'abc' is not a number\n"
    log = (tmp_path / "job.log").read_text()
    assert "Traceback" in log and "IngestError" in log


def test_unexpected_error_keeps_its_traceback(tmp_path):
    result = run_script(tmp_path, "{}['missing']\n")
    assert result.returncode == 1
    assert "Traceback" in result.stderr and "KeyError: 'missing'" in result.stderr
    assert "Traceback" in (tmp_path / "job.log").read_text()


def test_outputs_get_the_mode_the_umask_gives(tmp_path):
    previous = os.umask(0o022)
    try:
        write_text("x\n", tmp_path / "a.txt")
        os.umask(0o027)
        write_parquet(pd.DataFrame({"a": [1]}), tmp_path / "b.parquet")
    finally:
        os.umask(previous)
    assert (tmp_path / "a.txt").stat().st_mode & 0o777 == 0o644
    assert (tmp_path / "b.parquet").stat().st_mode & 0o777 == 0o640


def test_a_killed_write_leaves_a_temporary_file_that_the_next_write_removes(tmp_path):
    target = tmp_path / "table.parquet"
    stale = tmp_path / ".table.parquet.abc123.tmp"
    stale.write_bytes(b"half a file")
    other = tmp_path / ".other.parquet.abc123.tmp"  # another output's: not touched
    other.write_bytes(b"")
    assert temporary_files(target) == [stale]
    write_text("done\n", target)
    assert target.read_text() == "done\n"
    assert not stale.exists() and other.exists()


def test_a_failed_write_leaves_neither_output_nor_temporary_file(tmp_path):
    target = tmp_path / "out.txt"
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_text("partial")
        raise RuntimeError("killed")
    assert list(tmp_path.iterdir()) == []
