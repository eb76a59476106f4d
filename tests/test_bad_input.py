"""The bad-input matrix through the DAG: every expected failure is one line, no traceback.

Each data case is one dataset of a study: its ingest job runs in this process (the library
call the job's script makes, with the rule's parameters), and the cases that fail later, with
one ingest failure of each kind of source, also run through one `snakemake -k` of their
datasets. Each config case must fail before any job runs: it goes through the workflow's
front in this process (``study_config`` and ``check_before_jobs``, the two calls the
Snakefile makes), and one case of each check also through `snakemake -n` itself. A case
passes when the terminal output holds its one-line message (naming the file, row, column or
config key) outside any Python traceback.
"""

from __future__ import annotations

import io
import os
import re
import subprocess
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
import yaml
from conftest import run_frame, write_run
from workflow_run import SNAKEMAKE, copy_repo

from wheelgp.config import dataset_rows_per_run, dataset_target
from wheelgp.contract import HEIGHT_MAP_COLUMNS, HEIGHT_MAP_LIST_COLUMN
from wheelgp.errors import WheelgpError
from wheelgp.ingest import discover_runs, ingest_dataset
from wheelgp.logs import one_line
from wheelgp.study import DEFAULT_CONFIG, check_before_jobs, study_config

ROWS = 5  # rows per run: small files keep the matrix quick
BAD = "run_0000"  # the bad file of a case (three good runs beside it)


@dataclass
class Case:
    name: str
    expected: str  # regex the one-line message must match
    build: object  # callable(folder: Path) -> dataset entry (data) or study dict (config)


def csv_frame(seed=0, rows=ROWS):
    kinematics, hm = run_frame(rows, seed)
    return pd.concat([kinematics, pd.DataFrame(hm, columns=HEIGHT_MAP_COLUMNS)], axis=1)


def good_runs(folder: Path, n: int = 3) -> None:
    for i in range(1, n + 1):
        write_run(folder / f"run_{i:04d}.parquet", *run_frame(ROWS, seed=i))


def runs_entry(folder: Path) -> dict:
    return {"runs": {"folder": str(folder), "glob": "*", "rows_per_run": ROWS}}


def csv_case(edit):
    """A run dataset whose run_0000.csv is ``edit(frame)`` (or raw text if edit returns str)."""

    def build(folder: Path) -> dict:
        good_runs(folder)
        result = edit(csv_frame())
        path = folder / f"{BAD}.csv"
        if isinstance(result, bytes):
            path.write_bytes(result)
        else:
            result.to_csv(path, index=False)
        return runs_entry(folder)

    return build


def parquet_case(make_table):
    """A run dataset whose run_0000.parquet holds ``make_table()`` (an Arrow table or bytes)."""

    def build(folder: Path) -> dict:
        good_runs(folder)
        result = make_table()
        path = folder / f"{BAD}.parquet"
        if isinstance(result, bytes):
            path.write_bytes(result)
        else:
            pq.write_table(result, path)
        return runs_entry(folder)

    return build


def arrow_run(edit_kinematics=None, height_map=None, seed=0):
    kinematics, hm = run_frame(ROWS, seed)
    if edit_kinematics:
        kinematics = edit_kinematics(kinematics)
    table = pa.Table.from_pandas(kinematics, preserve_index=False)
    column = height_map if height_map is not None else pa.array(list(hm.astype(np.float32)))
    return table.append_column(HEIGHT_MAP_LIST_COLUMN, column)


def good_parquet_bytes() -> bytes:
    buffer = io.BytesIO()
    pq.write_table(arrow_run(), buffer)
    return buffer.getvalue()


def set_cell(column, value, row=2):
    def edit(frame):
        frame[column] = frame[column].astype(object)
        frame.loc[row, column] = value
        return frame

    return edit


def csv_text(frame: pd.DataFrame) -> str:
    return frame.to_csv(index=False)


def ragged(extra: bool):
    def edit(frame):
        lines = csv_text(frame).splitlines()
        lines[3] = lines[3] + ",1.0" if extra else lines[3].rsplit(",", 1)[0]
        return ("\n".join(lines) + "\n").encode()

    return edit


def truncated_csv(frame):
    text = csv_text(frame).encode()
    return text[: len(text) - len(text.splitlines()[-1]) // 2 - 1]


def duplicate_header(frame):
    lines = csv_text(frame).splitlines()
    lines[0] = lines[0].replace("velocity_y", "velocity_x")
    return ("\n".join(lines) + "\n").encode()


def kin(column, value, row=2):
    def edit(k):
        k = k.copy()
        k[column] = k[column].astype(str if isinstance(value, str) else float)
        k.loc[row, column] = value
        return k

    return edit


def list_maps(length=4096, nan_at=None, null_row=None, as_strings=False):
    rows = []
    for i in range(ROWS):
        values = list(np.zeros(length, dtype=np.float32))
        if nan_at is not None and i == 1:
            values[nan_at] = np.nan
        rows.append(None if i == null_row else values)
    if as_strings:
        return pa.array([[str(v) for v in r] for r in rows])
    return pa.array(rows, pa.list_(pa.float32()))


# --- table datasets --------------------------------------------------------------------------


def table_case(frame_or_bytes, target="y", group=None, suffix=".csv"):
    def build(folder: Path) -> dict:
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / f"table{suffix}"
        content = frame_or_bytes() if callable(frame_or_bytes) else frame_or_bytes
        if isinstance(content, bytes):
            path.write_bytes(content)
        elif suffix == ".csv":
            content.to_csv(path, index=False)
        else:
            content.to_parquet(path, index=False)
        return {"table": {"path": str(path), "target": target, "group": group}}

    return build


def plain(n=30, groups=10, **columns):
    rng = np.random.default_rng(0)
    frame = pd.DataFrame(
        {"a": rng.normal(size=n), "b": rng.normal(size=n), "g": np.arange(n) % groups}
    )
    frame["y"] = frame["a"] + rng.normal(scale=0.1, size=n)
    for name, value in columns.items():
        frame[name] = value
    return frame


def plain_with(column, value, row=4):
    frame = plain()
    frame[column] = frame[column].astype(object)
    frame.loc[row, column] = value
    return frame


# name, message regex (the folder of the case is data/raw/<name>), builder
DATA_CASES = [
    # run files, CSV
    Case(
        "csv_missing_column",
        r"run_0000.csv column gravity_z: missing",
        csv_case(lambda fr: fr.drop(columns=["gravity_z"])),
    ),
    Case(
        "csv_misnamed_column",
        r"run_0000.csv column velocty_x: not a column of the contract",
        csv_case(lambda fr: fr.rename(columns={"velocity_x": "velocty_x"})),
    ),
    Case(
        "csv_extra_column",
        r"run_0000.csv column temperature: not a column of the contract",
        csv_case(lambda fr: fr.assign(temperature=1.0)),
    ),
    Case(
        "csv_non_numeric",
        r"run_0000.csv row 3 \(line 4\) column velocity_x: 'abc' is not",
        csv_case(set_cell("velocity_x", "abc")),
    ),
    Case(
        "csv_nan",
        r"run_0000.csv row 3 \(line 4\) column force_z: empty or NaN",
        csv_case(set_cell("force_z", "nan")),
    ),
    Case(
        "csv_empty_cell",
        r"run_0000.csv row 3 \(line 4\) column force_z: empty or NaN",
        csv_case(set_cell("force_z", "")),
    ),
    Case(
        "csv_inf",
        r"run_0000.csv row 3 \(line 4\) column force_y: inf is not finite",
        csv_case(set_cell("force_y", "inf")),
    ),
    Case(
        "csv_minus_inf",
        r"run_0000.csv row 3 \(line 4\) column force_y: -inf is not finite",
        csv_case(set_cell("force_y", "-inf")),
    ),
    Case("csv_too_few_rows", r"run_0000.csv: 4 rows, expected 5", csv_case(lambda fr: fr.iloc[:4])),
    Case(
        "csv_too_many_rows",
        r"run_0000.csv: 6 rows, expected 5",
        csv_case(lambda fr: pd.concat([fr, fr.iloc[:1]])),
    ),
    Case(
        "csv_truncated",
        r"run_0000.csv row 5 \(line 6\): \d+ fields, expected 4114",
        csv_case(truncated_csv),
    ),
    Case(
        "csv_ragged_long_row",
        r"run_0000.csv row 3 \(line 4\): 4115 fields, expected 4114",
        csv_case(ragged(extra=True)),
    ),
    Case(
        "csv_ragged_short_row",
        r"run_0000.csv row 3 \(line 4\): 4113 fields, expected 4114",
        csv_case(ragged(extra=False)),
    ),
    Case("csv_empty_file", r"run_0000.csv: cannot read the file \(empty", csv_case(lambda fr: b"")),
    Case("csv_header_only", r"run_0000.csv: 0 rows, expected 5", csv_case(lambda fr: fr.iloc[:0])),
    Case(
        "csv_height_map_column_missing",
        r"run_0000.csv column hm_4095: missing",
        csv_case(lambda fr: fr.drop(columns=["hm_4095"])),
    ),
    Case(
        "csv_height_nan",
        r"run_0000.csv row 3 \(line 4\) column hm_0007: empty or NaN",
        csv_case(set_cell("hm_0007", "nan")),
    ),
    Case(
        "csv_huge_force",
        r"run_0000.csv row 3 \(line 4\) column force_x: 1e\+300 .*ingest.bounds.force",
        csv_case(set_cell("force_x", "1e300")),
    ),
    Case(
        "csv_huge_velocity",
        r"run_0000.csv row 3 \(line 4\) column velocity_x: .*ingest.bounds.velocity",
        csv_case(set_cell("velocity_x", "5e6")),
    ),
    Case(
        "csv_huge_height",
        r"run_0000.csv row 3 \(line 4\) column hm_0010: .*ingest.bounds.height_map",
        csv_case(set_cell("hm_0010", "1e7")),
    ),
    # run files, Parquet
    Case(
        "pq_missing_column",
        r"run_0000.parquet column torque_z: missing",
        parquet_case(lambda: arrow_run(lambda k: k.drop(columns=["torque_z"]))),
    ),
    Case(
        "pq_misnamed_column",
        r"run_0000.parquet column Force_x: not a column of the contract",
        parquet_case(lambda: arrow_run(lambda k: k.rename(columns={"force_x": "Force_x"}))),
    ),
    Case(
        "pq_string_cell",
        r"run_0000.parquet row 3 column velocity_z: 'fast' is not a number",
        parquet_case(lambda: arrow_run(kin("velocity_z", "fast"))),
    ),
    Case(
        "pq_nan",
        r"run_0000.parquet row 3 column gravity_x: empty or NaN",
        parquet_case(lambda: arrow_run(kin("gravity_x", np.nan))),
    ),
    Case(
        "pq_inf",
        r"run_0000.parquet row 3 column gravity_z: inf is not finite",
        parquet_case(lambda: arrow_run(kin("gravity_z", np.inf))),
    ),
    Case(
        "pq_minus_inf",
        r"run_0000.parquet row 3 column torque_x: -inf is not finite",
        parquet_case(lambda: arrow_run(kin("torque_x", -np.inf))),
    ),
    Case(
        "pq_huge_torque",
        r"run_0000.parquet row 3 column torque_y: .*ingest.bounds.torque",
        parquet_case(lambda: arrow_run(kin("torque_y", -1e300))),
    ),
    Case(
        "pq_too_few_rows",
        r"run_0000.parquet: 3 rows, expected 5",
        parquet_case(lambda: arrow_run().slice(0, 3)),
    ),
    Case(
        "pq_garbage",
        r"run_0000.parquet: cannot read the file",
        parquet_case(lambda: b"this is not parquet at all"),
    ),
    Case("pq_empty_file", r"run_0000.parquet: cannot read the file", parquet_case(lambda: b"")),
    Case(
        "pq_truncated",
        r"run_0000.parquet: cannot read the file",
        parquet_case(lambda: good_parquet_bytes()[:-200]),
    ),
    Case(
        "pq_height_map_short",
        r"run_0000.parquet row 1 column height_map: 4095 values, expected 4096",
        parquet_case(lambda: arrow_run(height_map=list_maps(4095))),
    ),
    Case(
        "pq_height_map_nan",
        r"run_0000.parquet row 2 column height_map\[9\]: NaN or infinite",
        parquet_case(lambda: arrow_run(height_map=list_maps(nan_at=9))),
    ),
    Case(
        "pq_height_map_null_row",
        r"run_0000.parquet row 3 column height_map: empty",
        parquet_case(lambda: arrow_run(height_map=list_maps(null_row=2))),
    ),
    Case(
        "pq_height_map_strings",
        r"run_0000.parquet column height_map: .*numbers",
        parquet_case(lambda: arrow_run(height_map=list_maps(as_strings=True))),
    ),
    Case(
        "pq_both_layouts",
        r"run_0000.parquet: both a 'height_map' column and hm_ columns",
        parquet_case(lambda: arrow_run().append_column("hm_0000", pa.array([0.0] * ROWS))),
    ),
    # plain tables
    Case(
        "table_missing_target",
        r"table.csv column y: missing \(the target column,"
        r" datasets.table_missing_target.table.target\)",
        table_case(plain().drop(columns=["y"])),
    ),
    Case(
        "table_missing_group",
        r"table.csv column batch: missing \(the group column,"
        r" datasets.table_missing_group.table.group\)",
        table_case(plain(), group="batch"),
    ),
    Case(
        "table_non_numeric",
        r"table.csv row 5 \(line 6\) column b: 'abc' is not a number",
        table_case(plain_with("b", "abc")),
    ),
    Case(
        "table_nan",
        r"table.csv row 5 \(line 6\) column a: empty or NaN value",
        table_case(plain_with("a", "")),
    ),
    Case(
        "table_inf",
        r"table.parquet row 5 column y: inf is not finite",
        table_case(plain_with("y", np.inf).astype({"y": float}), suffix=".parquet"),
    ),
    Case(
        "table_huge",
        r"table.csv row 5 \(line 6\) column b: 1e\+300 .*finite after arithmetic",
        table_case(plain_with("b", 1e300).astype({"b": float})),
    ),
    Case(
        "table_reserved_column",
        r"table.csv column run_id: name reserved by the pipeline",
        table_case(plain(run_id=1.0)),
    ),
    Case("table_header_only", r"table.csv: no rows", table_case(plain().iloc[:0])),
    Case("table_empty_file", r"table.csv: cannot read the file \(empty", table_case(b"")),
    Case(
        "table_ragged_row",
        r"table.csv row 2 \(line 3\): 5 fields, expected 4",
        table_case(b"a,b,g,y\n1,2,0,3\n4,5,1,6,7\n7,8,2,9\n"),
    ),
    Case(
        "table_garbage_parquet",
        r"table.parquet: cannot read the file",
        table_case(b"PAR1 nonsense", suffix=".parquet"),
    ),
    # later stages, decided by the data
    Case(
        "split_two_groups",
        r"split: datasets.split_two_groups: 2 run\(s\)",
        table_case(plain(groups=2), group="g"),
    ),
    Case(
        "features_all_constant",
        r"features: datasets.features_all_constant: no column survives",
        table_case(plain(a=1.0, b=2.0, g=0)),
    ),
]

# Decided by the ingest job (the whole file is read): legal-looking files that are wrong.
DATA_CASES += [
    Case(
        "pq_bool_column",
        r"run_0000.parquet column velocity_x: true/false values \(bool\), expected numbers",
        parquet_case(lambda: arrow_run(lambda k: k.assign(velocity_x=k["velocity_x"] > 0))),
    ),
    Case(
        "runs_constant_target",
        r"ingest: datasets.runs_constant_target: the target force_x is 1 in all 20 rows",
        lambda folder: constant_target_runs(folder),
    ),
    Case(
        "table_constant_target",
        r"ingest: datasets.table_constant_target: the target y is 1 in all 30 rows",
        table_case(plain(y=1.0)),
    ),
    Case(
        "table_empty_group_cell",
        r"table.csv row 5 \(line 6\) column g: empty group value"
        r" \(datasets.table_empty_group_cell.table.group\)",
        table_case(plain_with("g", ""), group="g"),
    ),
    Case(
        "table_empty_group_parquet",
        r"table.parquet row 5 column g: empty group value",
        table_case(plain_with("g", None).astype({"g": float}), group="g", suffix=".parquet"),
    ),
]


def constant_target_runs(folder: Path) -> dict:
    for i in range(4):
        kinematics, hm = run_frame(ROWS, seed=i)
        write_run(folder / f"run_{i:04d}.parquet", kinematics.assign(force_x=1.0), hm)
    return runs_entry(folder)


def write_data_cases(workdir: Path, cases) -> dict:
    datasets = {}
    for case in cases:
        folder = Path("data") / "raw" / case.name
        (workdir / folder).mkdir(parents=True, exist_ok=True)
        # builders write relative to the work folder: run them there
        entry = case.build(workdir / folder)
        text = yaml.safe_dump(entry).replace(str(workdir) + "/", "")
        datasets[case.name] = yaml.safe_load(text)
    return datasets


def in_traceback(lines: list[str], i: int) -> bool:
    """Whether line ``i`` is part of a Python traceback (its last line or inside it)."""
    if re.match(r"^[\w.]+(Error|Exception|Warning)\b.*: ", lines[i]):
        return True
    j = i - 1
    while j >= 0 and (lines[j].startswith((" ", "\t")) or not lines[j].strip()):
        j -= 1
    return j >= 0 and lines[j].startswith("Traceback (most recent call last)")


#: A message longer than this is no readable line (a whole CSV header, say).
MAX_LINE = 400


def one_line_cases(output: str, cases) -> dict[str, bool]:
    lines = output.splitlines()
    verdict = {}
    for case in cases:
        hits = [
            i
            for i, line in enumerate(lines)
            if re.search(case.expected, line) and len(line) <= MAX_LINE
        ]
        verdict[case.name] = bool(hits) and not all(in_traceback(lines, i) for i in hits)
    return verdict


def test_a_message_counts_only_outside_a_traceback():
    case = Case("c", r"row 3 column x: bad", None)
    plain = "Select jobs...\ningest: a.csv row 3 column x: bad\nRuleException:\n"
    inside = (
        'Traceback (most recent call last):\n  File "s.py", line 3, in <module>\n'
        "    raise IngestError(msg)\nwheelgp.ingest.runs.IngestError: ingest: a.csv row 3"
        " column x: bad\n"
    )
    assert one_line_cases(plain, [case]) == {"c": True}
    assert one_line_cases(inside, [case]) == {"c": False}
    assert one_line_cases("nothing here\n", [case]) == {"c": False}
    assert one_line_cases("a.csv row 3 column x: bad" + ";x" * 300, [case]) == {"c": False}


#: The data cases that fail after ingest, in the split and feature jobs.
DATA_AFTER_INGEST = ("split_two_groups", "features_all_constant")
#: The data cases that also run through one `snakemake -k` of their datasets: those two, and
#: an ingest failure of each kind of source, to show that a job turns its error into its one
#: line while the other jobs go on.
DATA_THROUGH_SNAKEMAKE = (
    *DATA_AFTER_INGEST,
    "csv_non_numeric",  # a CSV run file
    "pq_bool_column",  # a Parquet run file
    "table_ragged_row",  # a table
    "runs_constant_target",  # the target's check, after the runs are read
)


@contextmanager
def inside(workdir: Path):
    """Run the block with ``workdir`` as the current folder, as a Snakemake run there would."""
    cwd = os.getcwd()
    os.chdir(workdir)
    try:
        yield
    finally:
        os.chdir(cwd)


def ingest_message(config: dict, skipped: dict, name: str, height_maps: Path) -> str | None:
    """The one line that dataset ``name``'s ingest job ends with, run in this process with
    the rule's parameters (None: the job succeeds)."""
    entry = config["datasets"][name]
    runs = None
    if "runs" in entry:
        runs = discover_runs(entry["runs"]["folder"], entry["runs"]["glob"])
    try:
        ingest_dataset(
            name,
            entry,
            runs,
            height_maps,
            target=dataset_target(config, name),
            rows_per_run=dataset_rows_per_run(config, name),
            on_error=config["ingest"]["on_error"],
            bounds=config["ingest"]["bounds"],
            skipped=skipped.get(name, []),
        )
    except WheelgpError as error:
        return one_line(error)
    return None


@pytest.fixture(scope="module")
def data_matrix(tmp_path_factory):
    workdir = copy_repo(tmp_path_factory.mktemp("bad_input"))
    study = {
        "datasets": write_data_cases(workdir, DATA_CASES),
        "features": {"leak_columns": []},
    }
    (workdir / "config" / "matrix.yaml").write_text(yaml.safe_dump(study))
    files = ["config/matrix.yaml"]
    with inside(workdir):
        config = study_config(DEFAULT_CONFIG, files)
        _, skipped = check_before_jobs(config, files)
        in_process = {
            c.name: ingest_message(config, skipped, c.name, workdir / "maps" / f"{c.name}.parquet")
            for c in DATA_CASES
        }
    targets = [
        f"results/matrix/{name}/repeat_0/features/features.json" for name in DATA_THROUGH_SNAKEMAKE
    ]
    result = subprocess.run(
        [*SNAKEMAKE, *targets, "--cores", "2", "-k", "--configfile", files[0]],
        cwd=workdir,
        capture_output=True,
        text=True,
    )
    (workdir / "matrix.out").write_text(result.stdout + result.stderr)
    return workdir, result, in_process


@pytest.mark.slow
def test_every_bad_data_case_fails_with_its_one_line_message(data_matrix):
    _, result, in_process = data_matrix
    output = result.stdout + result.stderr
    through = [case for case in DATA_CASES if case.name in DATA_THROUGH_SNAKEMAKE]
    verdict = one_line_cases(output, through)
    for case in DATA_CASES:
        message = in_process[case.name]
        if case.name in DATA_AFTER_INGEST:
            ok = message is None  # its ingest job succeeds; the later job fails (above)
        else:
            ok = message is not None and one_line_cases(message, [case])[case.name]
        verdict[case.name] = verdict.get(case.name, True) and ok
    print(
        f"data cases with a one-line message and no traceback: {sum(verdict.values())}"
        f" of {len(verdict)} ({len(through)} also through snakemake -k)"
    )
    assert result.returncode != 0
    print("failing:", [name for name, ok in verdict.items() if not ok])
    assert [name for name, ok in verdict.items() if not ok] == []
    assert "Traceback" not in output


def test_the_data_cases_through_snakemake_exist():
    assert set(DATA_THROUGH_SNAKEMAKE) <= {case.name for case in DATA_CASES}


@pytest.mark.slow
def test_bad_data_writes_no_results_for_the_bad_dataset(data_matrix):
    """Neither a failed job nor a failed ingest in this process leaves a file behind."""
    workdir, _, in_process = data_matrix
    target = Path("repeat_0") / "features" / "features.json"
    results = workdir / "results" / "matrix"
    finished = [c.name for c in DATA_CASES if (results / c.name / target).exists()]
    assert finished == []
    failed = [name for name, message in in_process.items() if message is not None]
    assert len(failed) == len(DATA_CASES) - len(DATA_AFTER_INGEST)
    assert [name for name in failed if (workdir / "maps" / f"{name}.parquet").exists()] == []
    assert all((workdir / "maps" / f"{name}.parquet").is_file() for name in DATA_AFTER_INGEST)


# --- config cases: each must fail before any job runs ----------------------------------------


def smoke_study(**changes) -> dict:
    study = {"datasets": {"sim": {"simulate": {"fidelity": "terra", "runs": 4}}}}
    study.update(changes)
    return study


def run_folder_study(n_files, duplicate=False, make=True):
    def build(folder: Path) -> dict:
        if make:
            folder.mkdir(parents=True, exist_ok=True)
        for i in range(n_files):
            write_run(folder / f"run_{i:04d}.parquet", *run_frame(ROWS, seed=i))
        if duplicate:
            write_run(folder / "run_0000.csv", *run_frame(ROWS))
        return {"datasets": {"mine": runs_entry(folder)}}

    return build


def table_study(**entry):
    def build(folder: Path) -> dict:
        folder.mkdir(parents=True, exist_ok=True)
        plain().to_csv(folder / "t.csv", index=False)
        return {"datasets": {"tab": {"table": {"path": str(folder / "t.csv"), **entry}}}}

    return build


CONFIG_CASES = [
    Case(
        "config_unknown_key",
        r"config: unknown key 'split.sed'",
        lambda folder: smoke_study(split={"sed": 1}),
    ),
    Case(
        "config_misspelt_target",
        r"config: target: 'forcex' is not a column of the run contract",
        lambda folder: smoke_study(target="forcex"),
    ),
    Case(
        "config_two_simulated_runs",
        r"config: datasets.sim.simulate.runs: 2 run\(s\)",
        lambda folder: {"datasets": {"sim": {"simulate": {"fidelity": "scm", "runs": 2}}}},
    ),
    Case(
        "config_two_run_files",
        r"config: datasets.mine.runs.folder: 2 run\(s\)",
        run_folder_study(2),
    ),
    Case(
        "config_missing_folder",
        r"folder .*nowhere does not exist \(datasets.mine.runs.folder\)",
        lambda folder: run_folder_study(0, make=False)(folder.parent / "nowhere"),
    ),
    Case(
        "config_empty_folder",
        r"no run files .* match '\*' in .* \(datasets.mine.runs.folder\)",
        run_folder_study(0),
    ),
    Case(
        "config_duplicate_run_id",
        r"duplicate run id 'run_0000'",
        run_folder_study(3, duplicate=True),
    ),
    Case(
        "config_missing_table",
        r"config: datasets.tab.table.path: .*nothing.csv does not exist",
        lambda folder: {
            "datasets": {"tab": {"table": {"path": "data/nothing.csv", "target": "y"}}}
        },
    ),
    Case(
        "config_target_is_group",
        r"config: datasets.tab.table.group: .*the target",
        table_study(target="y", group="y"),
    ),
    Case(
        "config_split_sum",
        r"config: split.train \+ split.validation \+ split.test must be 1",
        lambda folder: smoke_study(split={"train": 0.5, "validation": 0.2, "test": 0.1}),
    ),
    Case(
        "config_unknown_method",
        r"config: search.methods.fancy: unknown algorithm 'fancy'",
        lambda folder: smoke_study(search={"methods": {"fancy": {}}}),
    ),
    Case(
        "config_bad_bound",
        r"config: ingest.bounds.force: ",
        lambda folder: smoke_study(ingest={"bounds": {"force": -1}}),
    ),
    Case(
        "config_unknown_surrogate_model",
        r"config: surrogate.model: 'best' is not auto, se_ard or a search method \(",
        lambda folder: smoke_study(surrogate={"model": "best"}),
    ),
]


# Settings the schema declares and study files read strictly: each names the key (or file and
# line) when the config is read. A case may build the study file's text itself.
def with_bases(method, *names):
    return smoke_study(search={"methods": {method: {"settings": {"base_kernels": list(names)}}}})


SIM = "datasets:\n  sim: {simulate: {fidelity: terra, runs: 4}}\n"
SETTINGS_CASES = [
    Case(
        "config_split_given_twice",
        r"config_split_given_twice.yaml: line 4: key 'split' is given twice \(first on line 1",
        lambda folder: "split: {seed: 1}\n" + SIM + "split: {seed: 2}\n",
    ),
    Case(
        "config_dataset_given_twice",
        r"config_dataset_given_twice.yaml: line 3: key 'sim' is given twice",
        lambda folder: SIM + "  sim: {simulate: {fidelity: scm, runs: 4}}\n",
    ),
    Case(
        "config_float_repeats",
        r"config: split.repeats: 2.0 is not of type 'integer'",
        lambda folder: smoke_study(split={"repeats": 2.0}),
    ),
    Case(
        "config_unbounded_runs",
        r"config: datasets.sim.simulate.runs: 100000 is greater than the maximum of 5000",
        lambda folder: {"datasets": {"sim": {"simulate": {"fidelity": "terra", "runs": 100000}}}},
    ),
    Case(
        "config_unknown_base_kernel",
        r"config: search.methods.greedy_bic.settings.base_kernels: item 1: 'Matern53' is not one",
        lambda folder: with_bases("greedy_bic", "RBF", "Matern53"),
    ),
    Case(
        "config_misspelt_periodic",
        r"config: search.methods.compositional.settings.base_kernels: item 1: 'Periodc'",
        lambda folder: with_bases("compositional", "RBF", "Periodc"),
    ),
    Case(
        "config_negative_subsample",
        r"config: search.defaults.subsample: -5 is less than the minimum of 2",
        lambda folder: smoke_study(search={"defaults": {"subsample": -5}}),
    ),
    Case(
        "config_include_unknown_column",
        r"config: features.include: 'velocty_x' is not a column of dataset sim .*'velocity_x'",
        lambda folder: smoke_study(features={"include": ["velocty_x"]}),
    ),
    # Snakemake reads a --configfile before the workflow, and rejects an empty or a
    # list-valued file itself, without naming it (wheelgp.config.read_config_file names it
    # for the files the workflow reads).
    Case(
        "config_empty_file",
        r"Config file must be given as JSON or YAML with keys at top level",
        lambda folder: "",
    ),
    Case(
        "config_list_file",
        r"Config file must be given as JSON or YAML with keys at top level",
        lambda folder: "- sim\n- terra\n",
    ),
]
CONFIG_CASES += SETTINGS_CASES


def folder_with_entry(make_entry):
    """A run folder of three good runs and one entry ``make_entry(folder)`` that is no file."""

    def build(folder: Path) -> dict:
        good_runs(folder)
        make_entry(folder)
        return {"datasets": {"mine": runs_entry(folder)}}

    return build


def table_bytes(content: bytes, name="t.csv", **entry):
    def build(folder: Path) -> dict:
        folder.mkdir(parents=True, exist_ok=True)
        (folder / name).write_bytes(content)
        table = {"path": str(folder / name), "target": "y", **entry}
        return {"datasets": {"tab": {"table": table}}}

    return build


def xlsx_bytes() -> bytes:
    import zipfile

    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as book:
        book.writestr("xl/workbook.xml", "<workbook/>")
    return buffer.getvalue()


def in_run_study(build_entry):
    """A study of one run dataset ``mine`` whose folder ``build_entry(folder)`` writes."""
    return lambda folder: {"datasets": {"mine": build_entry(folder)}}


PLAIN_CSV = plain().to_csv(index=False)

# Decided by a look at the files before any job: each fails its `snakemake -n`.
SOURCE_CASES = [
    Case(
        "source_dangling_link",
        r"run_0000.parquet: a dangling symbolic link \(to gone.parquet\); the run cannot be"
        r" read \(datasets.mine.runs.folder\)",
        folder_with_entry(lambda f: (f / f"{BAD}.parquet").symlink_to("gone.parquet")),
    ),
    Case(
        "source_link_loop",
        r"run_0000.parquet: a symbolic link loop; the run cannot be read",
        folder_with_entry(lambda f: (f / f"{BAD}.parquet").symlink_to(f"{BAD}.parquet")),
    ),
    # run CSV files: their first bytes decide (with ingest.on_error: fail)
    Case(
        "source_runs_duplicate_column",
        r"run_0000.csv column velocity_x: appears twice in the header"
        r" \(datasets.mine.runs.folder\)",
        in_run_study(csv_case(duplicate_header)),
    ),
    Case(
        "source_runs_binary_garbage",
        r"run_0000.csv: holds NUL bytes \(UTF-16 text or a binary file\)",
        in_run_study(csv_case(lambda fr: bytes(range(256)) * 8)),
    ),
    Case(
        "source_runs_semicolons",
        r"run_0000.csv: the header has no commas but 4113 semicolons: it looks"
        r" semicolon-separated; write it comma-separated \(datasets.mine.runs.folder\)$",
        in_run_study(csv_case(lambda fr: fr.to_csv(index=False, sep=";").encode())),
    ),
    Case(
        "source_runs_tabs",
        r"run_0000.csv: the header has no commas but 4113 tabs: it looks tab-separated",
        in_run_study(csv_case(lambda fr: fr.to_csv(index=False, sep="\t").encode())),
    ),
    Case(
        "source_runs_utf16",
        r"run_0000.csv: UTF-16-encoded text \(byte-order mark\); save it as UTF-8"
        r" \(datasets.mine.runs.folder\)",
        in_run_study(csv_case(lambda fr: csv_text(fr).encode("utf-16"))),
    ),
    Case(
        "source_table_repeated_header",
        r"t.csv column a: appears twice in the header",
        table_bytes(PLAIN_CSV.replace("a,b,g,y", "a,a,g,y", 1).encode()),
    ),
    Case(
        "source_table_semicolons",
        r"t.csv: the header has no commas but 3 semicolons: it looks semicolon-separated",
        table_bytes(plain().to_csv(index=False, sep=";").encode()),
    ),
    Case(
        "source_table_tabs",
        r"t.csv: the header has no commas but 3 tabs: it looks tab-separated",
        table_bytes(plain().to_csv(index=False, sep="\t").encode()),
    ),
    Case(
        "source_table_utf16",
        r"t.csv: UTF-16-encoded text \(byte-order mark\); save it as UTF-8",
        table_bytes(PLAIN_CSV.encode("utf-16")),
    ),
    Case(
        "source_table_utf16_no_bom",
        r"t.csv: holds NUL bytes \(UTF-16 text or a binary file\)",
        table_bytes(PLAIN_CSV.encode("utf-16-le")),
    ),
    Case(
        "source_table_latin1",
        r"t.csv: not UTF-8 text \(byte 0xe9 at offset 3\); save it as UTF-8",
        table_bytes(PLAIN_CSV.replace("b", "b\u00e9", 1).encode("latin-1")),
    ),
    Case(
        "source_table_directory",
        r"table .*t.csv is a directory, not a table file \(datasets.tab.table.path\)",
        lambda folder: (
            (folder / "t.csv").mkdir(parents=True)
            or {"datasets": {"tab": {"table": {"path": str(folder / "t.csv"), "target": "y"}}}}
        ),
    ),
    Case(
        "source_table_xlsx",
        r"t.xlsx: Excel workbooks are not supported; export the sheet as CSV or Parquet",
        table_bytes(xlsx_bytes(), name="t.xlsx"),
    ),
    Case(
        "source_table_nothing_left",
        r"features: datasets.tab: no candidate input column in .*t.csv",
        lambda folder: {
            **table_study(target="y", group="g")(folder),
            "features": {"exclude": ["a", "b"]},
        },
    ),
]


#: Study files that Snakemake itself rejects before the workflow reads them.
SNAKEMAKE_ONLY = ("config_empty_file", "config_list_file")
#: The cases that also run through `snakemake -n`: those two, and one of each check of the
#: front, to show that the Snakefile turns each into its one line, before any job.
THROUGH_SNAKEMAKE = (
    *SNAKEMAKE_ONLY,
    "config_split_given_twice",  # the overlay's strict reading (wheelgp.study)
    "config_dataset_given_twice",  # the same, inside a mapping
    "config_unknown_key",  # the schema
    "config_unknown_base_kernel",  # a method's settings
    "config_unknown_surrogate_model",  # the last check of validate_config
    "config_two_run_files",  # the folders and run counts (check_data_sources)
    "source_runs_semicolons",  # a look at the files (check_sources)
    "source_table_nothing_left",  # the same, for a table
)


def front_message(workdir: Path, study_file: str) -> str | None:
    """The error of the workflow's front for ``study_file``, run in ``workdir`` (None: none)."""
    with inside(workdir):
        try:
            check_before_jobs(study_config(DEFAULT_CONFIG, [study_file]), [study_file])
        except WheelgpError as error:
            return str(error)
    return None


@pytest.fixture(scope="module")
def config_matrix(tmp_path_factory):
    workdir = copy_repo(tmp_path_factory.mktemp("bad_config"))
    files = {}
    for case in [*CONFIG_CASES, *SOURCE_CASES]:
        study = case.build(workdir / "data" / "raw" / case.name)
        text = study if isinstance(study, str) else yaml.safe_dump(study)
        text = text.replace(str(workdir) + "/", "")
        files[case.name] = f"config/{case.name}.yaml"
        (workdir / files[case.name]).write_text(text)

    def run(name):
        command = [*SNAKEMAKE, "-n", "--configfile", files[name]]
        return name, subprocess.run(command, cwd=workdir, capture_output=True, text=True)

    with ThreadPoolExecutor(2) as pool:
        through_snakemake = dict(pool.map(run, THROUGH_SNAKEMAKE))
    in_process = {
        name: front_message(workdir, path)
        for name, path in files.items()
        if name not in SNAKEMAKE_ONLY
    }
    return workdir, through_snakemake, in_process


@pytest.mark.slow
def test_every_bad_config_fails_before_any_job_with_one_line(config_matrix):
    workdir, through_snakemake, in_process = config_matrix
    verdict = {}
    for case in [*CONFIG_CASES, *SOURCE_CASES]:
        checks = []
        if case.name in through_snakemake:
            result = through_snakemake[case.name]
            output = result.stdout + result.stderr
            checks.append(result.returncode != 0 and "Traceback" not in output)
            checks.append(one_line_cases(output, [case])[case.name])
        if case.name in in_process:
            message = in_process[case.name]
            checks.append(message is not None and "\n" not in message)
            checks.append(message is not None and one_line_cases(message, [case])[case.name])
        verdict[case.name] = all(checks)
    print(
        f"config cases with a one-line message and no traceback: {sum(verdict.values())}"
        f" of {len(verdict)} ({len(through_snakemake)} also through snakemake -n)"
    )
    print("failing:", [name for name, ok in verdict.items() if not ok])
    assert [name for name, ok in verdict.items() if not ok] == []
    assert not (workdir / "results").exists()


def test_the_cases_through_snakemake_exist():
    names = {case.name for case in [*CONFIG_CASES, *SOURCE_CASES]}
    assert set(THROUGH_SNAKEMAKE) <= names


# --- legal but suspect: a warning line each, and the study goes on -----------------------------


def target_with_sibling_inputs(folder: Path) -> dict:
    good_runs(folder, 4)
    entry = runs_entry(folder)
    entry["runs"]["glob"] = "*.parquet"
    return entry


WARNING_CASES = [
    Case(
        "warn_directory_entry",
        r"ingest: .*warn_directory_entry/run_0000.parquet: a directory, not a run file; skipped",
        lambda folder: (
            good_runs(folder, 4) or (folder / f"{BAD}.parquet").mkdir() or runs_entry(folder)
        ),
    ),
    Case(
        "warn_table_bool_column",
        r"table.parquet column flag: true/false values \(bool\), read as 0/1",
        table_case(plain().assign(flag=lambda f: f["a"] > 0), suffix=".parquet"),
    ),
    Case(
        "warn_sibling_wheel_outputs",
        r"config: features.leak_columns: force_x \(wheel outputs, like the target force_y\) stay"
        r" inputs",
        target_with_sibling_inputs,
    ),
]


@pytest.fixture(scope="module")
def warning_matrix(tmp_path_factory):
    workdir = copy_repo(tmp_path_factory.mktemp("suspect_input"))
    study = {
        "datasets": write_data_cases(workdir, WARNING_CASES),
        "target": "force_y",
        "features": {"leak_columns": ["force_z", "torque_x", "torque_y", "torque_z"]},
    }
    (workdir / "config" / "suspect.yaml").write_text(yaml.safe_dump(study))
    targets = [f"results/suspect/{c.name}/ingest/report.md" for c in WARNING_CASES]
    result = subprocess.run(
        [*SNAKEMAKE, *targets, "--cores", "2", "--configfile", "config/suspect.yaml"],
        cwd=workdir,
        capture_output=True,
        text=True,
    )
    return workdir, result


@pytest.mark.slow
def test_every_suspect_input_gives_its_warning_line_and_the_study_goes_on(warning_matrix):
    workdir, result = warning_matrix
    output = result.stdout + result.stderr
    assert result.returncode == 0, output[-3000:]
    verdict = one_line_cases(output, WARNING_CASES)
    print("missing warnings:", [name for name, ok in verdict.items() if not ok])
    assert [name for name, ok in verdict.items() if not ok] == []
    assert "Traceback" not in output
    report = workdir / "results" / "suspect" / "warn_directory_entry" / "ingest" / "report.md"
    skipped = report.read_text().split("## Skipped", 1)[1]
    assert "run_0000.parquet" in skipped and "a directory, not a run file" in skipped
    accepted = (workdir / "results/suspect/warn_directory_entry/ingest/report.json").read_text()
    assert '"runs_accepted": 4' in accepted
