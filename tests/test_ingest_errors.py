"""Bad input gets one clear line naming the file, row and column; raw files stay untouched."""

import hashlib

import numpy as np
import pandas as pd
import pytest
from conftest import run_frame, write_run

from wheelgp.contract import HEIGHT_MAP_COLUMNS
from wheelgp.ingest import (
    IngestError,
    discover_runs,
    ingest_runs,
    ingest_table,
    quarantine_summary,
    read_run,
)


def csv_run(tmp_path, name="run_0001.csv", rows=20, edit=None):
    """A CSV run (20 rows keep the 4114-column file quick to write)."""
    kinematics, hm = run_frame(rows)
    frame = pd.concat([kinematics, pd.DataFrame(hm, columns=HEIGHT_MAP_COLUMNS)], axis=1)
    if edit:
        frame = edit(frame)
    path = tmp_path / name
    frame.to_csv(path, index=False)
    return path


def test_valid_csv_and_parquet_runs_read_the_same(tmp_path):
    kinematics, hm = run_frame(rows=20)
    csv = read_run(write_run(tmp_path / "a.csv", kinematics, hm), 20)
    parquet = read_run(write_run(tmp_path / "b.parquet", kinematics, hm), 20)
    pd.testing.assert_frame_equal(csv.kinematics, parquet.kinematics, rtol=1e-12)
    np.testing.assert_allclose(csv.height_map, parquet.height_map, rtol=1e-6)
    assert (csv.layout, parquet.layout) == ("columns", "list")


def test_missing_column_is_named(tmp_path):
    path = csv_run(tmp_path, edit=lambda f: f.drop(columns=["gravity_z"]))
    with pytest.raises(IngestError, match=r"run_0001.csv column gravity_z: missing"):
        read_run(path)


def test_misnamed_column_suggests_the_contract_name(tmp_path):
    path = csv_run(tmp_path, edit=lambda f: f.rename(columns={"velocity_x": "velocty_x"}))
    with pytest.raises(
        IngestError,
        match=r"column velocty_x: not a column of the contract \(did you mean 'velocity_x'\?\)",
    ):
        read_run(path)


def test_extra_column_is_rejected(tmp_path):
    path = csv_run(tmp_path, edit=lambda f: f.assign(temperature=1.0))
    with pytest.raises(IngestError, match=r"column temperature: not a column of the contract"):
        read_run(path)


def test_non_numeric_cell_names_row_and_column(tmp_path):
    def edit(frame):
        frame["velocity_x"] = frame["velocity_x"].astype(object)
        frame.loc[16, "velocity_x"] = "abc"
        return frame

    path = csv_run(tmp_path, edit=edit)
    with pytest.raises(
        IngestError,
        match=r"run_0001.csv row 17 \(line 18\) column velocity_x: 'abc' is not a number",
    ):
        read_run(path)


@pytest.mark.parametrize(
    "value, what",
    [("nan", "empty or NaN value"), ("", "empty or NaN value"), ("inf", "inf is not finite")],
)
def test_nan_and_inf_are_rejected_with_their_position(tmp_path, value, what):
    def edit(frame):
        frame["force_z"] = frame["force_z"].astype(object)
        frame.loc[4, "force_z"] = value
        return frame

    path = csv_run(tmp_path, edit=edit)
    with pytest.raises(IngestError, match=rf"row 5 \(line 6\) column force_z: {what}"):
        read_run(path)


def test_nan_in_parquet_height_map_is_located(tmp_path):
    kinematics, hm = run_frame()
    hm[7, 123] = np.nan
    path = write_run(tmp_path / "run_0003.parquet", kinematics, hm)
    with pytest.raises(IngestError, match=r"run_0003.parquet row 8 column height_map\[123\]"):
        read_run(path)


def test_wrong_row_count_is_reported(tmp_path):
    path = csv_run(tmp_path, rows=19)
    with pytest.raises(IngestError, match=r"run_0001.csv: 19 rows, expected 20"):
        read_run(path, 20)


def test_duplicate_run_id_names_both_files(run_folder):
    write_run(run_folder / "run_0003.csv", *run_frame(rows=5))
    with pytest.raises(
        IngestError, match=r"duplicate run id 'run_0003': .*run_0003.csv and .*run_0003.parquet"
    ):
        discover_runs(run_folder, "*")


def test_missing_folder_names_the_config_key(tmp_path):
    with pytest.raises(
        IngestError, match=r"folder .*nowhere does not exist \(datasets.mine.runs.folder\)"
    ):
        discover_runs(tmp_path / "nowhere", "*.csv", key="datasets.mine.runs.folder")


def test_empty_folder_is_reported(tmp_path):
    (tmp_path / "empty").mkdir()
    with pytest.raises(IngestError, match=r"no run files .* match '\*.csv' in .*empty"):
        discover_runs(tmp_path / "empty", "*.csv")


def test_unreadable_file_is_reported(tmp_path):
    path = tmp_path / "run_0009.parquet"
    path.write_bytes(b"this is not parquet")
    with pytest.raises(IngestError, match=r"run_0009.parquet: cannot read the file"):
        read_run(path)


def test_fail_mode_stops_at_the_bad_run_and_leaves_no_output(run_folder, tmp_path):
    write_run(run_folder / "run_0004.parquet", *run_frame(rows=100))
    out = tmp_path / "out" / "height_maps.parquet"
    with pytest.raises(IngestError, match="run_0004.parquet: 100 rows"):
        ingest_runs(discover_runs(run_folder), out, 151, "fail")
    assert not out.exists()
    assert list(out.parent.iterdir()) == []


def test_quarantine_lists_bad_runs_with_reason_and_keeps_the_rest(run_folder, tmp_path):
    write_run(run_folder / "run_0004.parquet", *run_frame(rows=100))
    result = ingest_runs(discover_runs(run_folder), tmp_path / "hm.parquet", 151, "quarantine")
    assert [q["run_id"] for q in result.quarantined] == ["run_0004"]
    assert "100 rows, expected 151" in result.quarantined[0]["reason"]
    assert sorted(result.table["run_id"].unique()) == [f"run_{i:04d}" for i in range(6) if i != 4]


def test_raw_files_are_never_modified(run_folder, tmp_path):
    def digest():
        return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in run_folder.iterdir()}

    before = digest()
    ingest_runs(discover_runs(run_folder), tmp_path / "hm.parquet", 151)
    assert digest() == before


def test_table_dataset_errors_name_row_and_column(tmp_path):
    path = tmp_path / "plain.csv"
    pd.DataFrame({"a": ["1", "2", "x"], "y": [1.0, 2.0, 3.0]}).to_csv(path, index=False)
    with pytest.raises(
        IngestError, match=r"plain.csv row 3 \(line 4\) column a: 'x' is not a number"
    ):
        ingest_table(path, "y")
    with pytest.raises(IngestError, match=r"column strength: missing \(the target column"):
        ingest_table(path, "strength")


def test_table_dataset_groups_become_runs(tmp_path):
    path = tmp_path / "plain.csv"
    pd.DataFrame({"g": ["b", "a", "b"], "x": [1.0, 2.0, 3.0], "y": [0.0, 1.0, 0.0]}).to_csv(
        path, index=False
    )
    result = ingest_table(path, "y", group="g")
    assert result.table["run_id"].tolist() == ["b", "a", "b"]
    assert result.table["step"].tolist() == [0, 0, 1]
    assert list(result.table.columns) == ["run_id", "step", "x", "y"]


def test_a_ragged_csv_row_is_named_by_row_and_line(tmp_path):
    path = csv_run(tmp_path)
    lines = path.read_text().splitlines()
    lines[7] += ",0.5"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(
        IngestError, match=r"run_0001.csv row 7 \(line 8\): 4115 fields, expected 4114"
    ):
        read_run(path)


def test_an_empty_file_is_named(tmp_path):
    path = tmp_path / "run_0001.csv"
    path.write_text("")
    with pytest.raises(IngestError, match=r"run_0001.csv: cannot read the file \(empty file\)"):
        read_run(path)


def test_a_value_beyond_its_group_bound_names_the_config_key(tmp_path):
    kinematics, hm = run_frame(rows=20)
    kinematics.loc[11, "force_y"] = -2e5
    path = write_run(tmp_path / "run_0002.parquet", kinematics, hm)
    read_run(path, 20, bounds={"force": 1e6})  # within a looser bound: accepted
    with pytest.raises(
        IngestError,
        match=r"run_0002.parquet row 12 column force_y: -200000 is beyond the plausible"
        r" magnitude 100000 \(ingest.bounds.force\)",
    ):
        read_run(path, 20, bounds={"force": 1e5})


def test_a_height_beyond_its_bound_names_the_map_cell(tmp_path):
    kinematics, hm = run_frame(rows=20)
    hm[3, 77] = 50.0
    path = write_run(tmp_path / "run_0002.parquet", kinematics, hm)
    with pytest.raises(IngestError, match=r"row 4 column height_map\[77\]: 50 .*height_map"):
        read_run(path, 20, bounds={"height_map": 10.0})


def test_values_that_overflow_arithmetic_are_rejected_without_a_bound(tmp_path):
    path = tmp_path / "plain.csv"
    pd.DataFrame({"a": [1.0, 1e300, 2.0], "y": [1.0, 2.0, 3.0]}).to_csv(path, index=False)
    with pytest.raises(IngestError, match=r"row 2 \(line 3\) column a: 1e\+300 is too large"):
        ingest_table(path, "y")
    quarantined = ingest_table(path, "y", on_error="quarantine")
    assert [q["run_id"] for q in quarantined.quarantined] == ["row_000001"]


def test_bad_runs_are_quarantined_with_a_one_line_summary(run_folder, tmp_path):
    kinematics, hm = run_frame()
    kinematics.loc[0, "velocity_x"] = 1e9
    write_run(run_folder / "run_0002.parquet", kinematics, hm)
    result = ingest_runs(
        discover_runs(run_folder),
        tmp_path / "hm.parquet",
        151,
        "quarantine",
        bounds={"velocity": 1e3},
    )
    assert [q["run_id"] for q in result.quarantined] == ["run_0002"]
    assert quarantine_summary("mine", result, "results/mine/ingest/report.md") == (
        "ingest: datasets.mine: 1 of 6 runs quarantined (run_0002);"
        " reasons in results/mine/ingest/report.md"
    )


def test_a_missing_table_column_names_its_config_key(tmp_path):
    path = tmp_path / "plain.csv"
    pd.DataFrame({"a": [1.0], "y": [1.0]}).to_csv(path, index=False)
    with pytest.raises(
        IngestError, match=r"column g: missing \(the group column, datasets.p.table.group\)"
    ):
        ingest_table(path, "y", group="g", key="datasets.p.table")


def test_a_run_folder_s_csv_heads_are_read_before_any_job_unless_bad_runs_are_quarantined(
    tmp_path,
):
    from wheelgp.ingest.sources import SourceError, check_sources

    csv_run(tmp_path, "run_0001.csv")
    bad = csv_run(tmp_path, "run_0002.csv")
    bad.write_text(pd.read_csv(bad).to_csv(index=False, sep=";"))
    entry = {"runs": {"folder": str(tmp_path), "glob": "*.csv"}}
    features = {"leak_columns": ["torque_y"], "exclude": [], "include": None}
    config = {"datasets": {"mine": entry}, "features": features, "target": "force_x"}
    with pytest.raises(
        SourceError,
        match=r"run_0002.csv: the header has no commas but 4113 semicolons: it looks"
        r" semicolon-separated; write it comma-separated \(datasets.mine.runs.folder\)$",
    ):
        check_sources({**config, "ingest": {"on_error": "fail"}})
    warnings, skipped = check_sources({**config, "ingest": {"on_error": "quarantine"}})
    assert skipped == {"mine": []}
