"""End-to-end, without the smoke study: a second checkout, the SLURM plan, config errors,
user run files and tables, test-split isolation (each in a temporary copy).

Apart from ``test_workflow.py`` so that ``pytest -n 2 --dist loadfile`` runs these beside
the smoke study's tests.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from conftest import REPO, run_frame, write_run
from workflow_run import SMOKE_STUDY, SNAKEMAKE, TIMING, copy_repo, planned_jobs, snakemake

from wheelgp.split import split_by_run

THESIS_SPLIT = {"train": 0.7, "validation": 0.2, "test": 0.1}

pytestmark = pytest.mark.slow


MARK = """
import os as _os
if _os.environ.get("WHEELGP_MARK"):
    with open(_os.environ["WHEELGP_MARK"], "a") as _mark:
        _mark.write(_os.path.dirname(_os.path.abspath(__file__)) + "\\n")
"""


def test_a_second_checkout_runs_its_own_library_beside_another_one_s(tmp_path):
    """Two clones, the first one's library on the path (as an editable install of it puts
    it): Snakemake in the second imports the second's library, and so does every job."""
    first, second = copy_repo(tmp_path / "first"), copy_repo(tmp_path / "second")
    for clone in (first, second):
        init = clone / "workflow" / "wheelgp" / "__init__.py"
        init.write_text(init.read_text() + MARK)
    mark = tmp_path / "imports.txt"
    target = "results/smoke/terra/simulate/cost.json"
    env = {**os.environ, "PYTHONPATH": str(first / "workflow"), "WHEELGP_MARK": str(mark)}
    result = subprocess.run(
        [*SNAKEMAKE, "-j1", target, *SMOKE_STUDY], cwd=second, env=env, capture_output=True
    )
    assert result.returncode == 0, result.stderr[-3000:]
    imported = mark.read_text().splitlines()
    assert len(imported) >= 2  # the workflow and the job
    assert set(imported) == {str((second / "workflow" / "wheelgp").resolve())}, imported


def test_slurm_profile_plans_the_study_with_its_resources():
    result = snakemake(
        REPO,
        "-n",
        "--forceall",
        "--workflow-profile",
        "workflow/profiles/slurm",
        "--configfile",
        "config/smoke.yaml",
    )
    profile = yaml.safe_load((REPO / "workflow" / "profiles" / "slurm" / "config.yaml").read_text())
    expected = profile["set-resources"]["search"]
    block = result.stdout.split("rule search:", 1)[1].split("\n[", 1)[0]
    resources = dict(
        item.split("=", 1) for item in re.search(r"resources: (.*)", block)[1].split(", ")
    )
    assert int(resources["mem_mb"]) == expected["mem_mb"]  # not the rule's own 4000
    assert int(resources["runtime"]) == expected["runtime"]


def test_bad_config_key_fails_before_anything_runs(tmp_path):
    workdir = copy_repo(tmp_path / "badcfg")
    study = yaml.safe_load((workdir / "config" / "smoke.yaml").read_text())
    study["split"] = {"sed": 1}
    (workdir / "config" / "bad.yaml").write_text(yaml.safe_dump(study))
    result = snakemake(workdir, "--configfile", "config/bad.yaml", "-n", check=False)
    assert result.returncode != 0
    assert "unknown key 'split.sed'" in result.stdout + result.stderr
    assert not (workdir / "results").exists()


# --- user run files: partial reruns -----------------------------------------------------------

FRONT = ("ingest/report.md", "describe/statistics.md", "repeat_0/pca/explained_variance.csv")


@pytest.fixture(scope="module")
def user_runs(tmp_path_factory):
    """Two run-file datasets and one plain table, front half of the DAG built."""
    workdir = copy_repo(tmp_path_factory.mktemp("user_runs"))
    for dataset, n in (("rover_a", 5), ("rover_b", 4)):
        for i in range(n):
            kinematics, hm = run_frame(rows=20, seed=100 * len(dataset) + i)
            write_run(workdir / "data" / "raw" / dataset / f"run_{i:03d}.parquet", kinematics, hm)
    table = pd.DataFrame(run_frame(rows=60, seed=7)[0].iloc[:, :6]).assign(
        batch=[i // 6 for i in range(60)]
    )
    table.to_csv(workdir / "data" / "raw" / "plain.csv", index=False)
    study = {
        "datasets": {
            "rover_a": {"runs": {"folder": "data/raw/rover_a", "rows_per_run": 20}},
            "rover_b": {"runs": {"folder": "data/raw/rover_b", "rows_per_run": 20}},
            "plain": {
                "table": {"path": "data/raw/plain.csv", "target": "force_x", "group": "batch"}
            },
        },
        "features": {"leak_columns": ["torque_x", "torque_y", "torque_z"]},
    }
    (workdir / "config" / "user.yaml").write_text(yaml.safe_dump(study))
    targets = [f"results/user/{d}/{f}" for d in study["datasets"] for f in FRONT]
    snakemake(workdir, *targets, "--configfile", "config/user.yaml")
    return workdir, targets


def test_changing_one_raw_file_replans_only_its_dataset(user_runs):
    workdir, targets = user_runs
    assert planned_jobs(workdir, *targets, "--configfile", "config/user.yaml") == []
    kinematics, hm = run_frame(rows=20, seed=999)
    write_run(workdir / "data" / "raw" / "rover_a" / "run_002.parquet", kinematics, hm)
    planned = planned_jobs(workdir, *targets, "--configfile", "config/user.yaml")
    assert planned, "a changed raw file must replan its dataset"
    assert all(path.startswith("results/user/rover_a/") for path in planned), planned
    assert "results/user/rover_a/ingest/table.parquet" in planned


def test_table_dataset_runs_through_the_same_stages(user_runs):
    workdir, _ = user_runs
    summary = json.loads(
        (workdir / "results" / "user" / "plain" / "repeat_0" / "split" / "summary.json").read_text()
    )
    assert {k: v["runs"] for k, v in summary.items()} == {"train": 7, "validation": 2, "test": 1}
    assert summary["train"]["rows"] == 42


def test_raising_split_repeats_adds_repeats_and_keeps_repeat_zero(user_runs):
    workdir, _ = user_runs
    study = yaml.safe_load((workdir / "config" / "user.yaml").read_text())
    study["split"] = {"repeats": 2}
    study["study"] = "user"  # the same study folder as user.yaml's
    (workdir / "config" / "user2.yaml").write_text(yaml.safe_dump(study))
    targets = [f"results/user/plain/repeat_{r}/features/features.json" for r in (0, 1)]
    planned = planned_jobs(workdir, *targets, "--configfile", "config/user2.yaml")
    assert planned and all(p.startswith("results/user/plain/repeat_1/") for p in planned), planned
    snakemake(workdir, *targets, "--configfile", "config/user2.yaml")
    first, second = (
        pd.read_parquet(workdir / f"results/user/plain/repeat_{r}/split/assignment.parquet")
        for r in (0, 1)
    )
    ids = pd.read_parquet(workdir / "results/user/plain/ingest/table.parquet")["run_id"]
    pd.testing.assert_frame_equal(first, split_by_run(ids, THESIS_SPLIT, seed=42))
    assert list(first["run_id"]) == list(second["run_id"])
    assert not first["split"].equals(second["split"])
    assert second["split"].value_counts().to_dict() == first["split"].value_counts().to_dict()


# --- decisions on training runs only -----------------------------------------------------------

DECISIONS = (
    "features/features.json",
    "features/selection.csv",
    "pca/loadings.csv",
    "pca/model.json",
    "search/greedy_bic/kernel.json",
    "evaluate/greedy_bic/fitted.json",
    "peers/fitted.json",
)


def without_timings(value):
    """A JSON value with every key that names a wall-clock measurement left out."""
    if isinstance(value, dict):
        return {k: without_timings(v) for k, v in value.items() if not TIMING.search(k)}
    if isinstance(value, list):
        return [without_timings(v) for v in value]
    return value


def decision_files(root: Path) -> dict:
    out = {}
    for name in DECISIONS:
        path = root / name
        if path.suffix == ".json":
            out[name] = without_timings(json.loads(path.read_text()))
        else:
            out[name] = pd.read_csv(path)
    return out


@pytest.fixture(scope="module")
def test_runs_changed(tmp_path_factory):
    """A table dataset through search and evaluation, then again with its test runs altered.

    ``probe`` is constant, so feature selection drops it; the altered test runs make it vary
    (over all rows its std is well above the threshold), a trap for a selection on all rows.
    """
    workdir = copy_repo(tmp_path_factory.mktemp("test_runs"))
    rng = np.random.default_rng(5)
    n_groups, rows = 20, 8
    table = pd.DataFrame(rng.normal(size=(n_groups * rows, 3)), columns=["a", "b", "c"])
    table["probe"] = 1.0
    table["y"] = np.sin(2 * table["a"]) + table["b"] + 0.1 * rng.normal(size=len(table))
    table["batch"] = np.repeat(np.arange(n_groups), rows)
    raw = workdir / "data" / "raw" / "probe.csv"
    raw.parent.mkdir(parents=True)
    table.to_csv(raw, index=False)
    entry = {"table": {"path": "data/raw/probe.csv", "target": "y", "group": "batch"}}
    study = {
        "datasets": {"probe": entry},
        "search": {
            "defaults": {"subsample": 100, "max_iter": 30},
            "methods": {"greedy_bic": {"settings": {"base_kernels": ["RBF", "DotProduct"]}}},
        },
        "evaluate": {"settings": {"train_subsample": 100, "tuning": {"n_restarts": [0, 1]}}},
    }
    (workdir / "config" / "probe.yaml").write_text(yaml.safe_dump(study))
    first = workdir / "results" / "probe" / "probe" / "repeat_0"
    targets = [str((first / name).relative_to(workdir)) for name in DECISIONS]
    snakemake(workdir, *targets, "--configfile", "config/probe.yaml")
    before = decision_files(first)
    assignment = pd.read_parquet(first / "split" / "assignment.parquet")
    test_runs = assignment.loc[assignment["split"] == "test", "run_id"].astype(int)
    rows_of_test = table["batch"].isin(test_runs).to_numpy()
    altered = table.copy()
    for column in ("a", "b", "c", "probe", "y"):
        altered.loc[rows_of_test, column] += rng.normal(scale=3.0, size=rows_of_test.sum())
    altered.to_csv(raw, index=False)
    snakemake(workdir, *targets, "--configfile", "config/probe.yaml")
    test_after = pd.read_parquet(first / "split" / "test.parquet")
    return before, decision_files(first), test_after, table, altered, rows_of_test


def test_altered_test_runs_reach_the_test_split(test_runs_changed):
    _, _, test_split, original, altered, rows = test_runs_changed
    assert rows.sum() >= 8 and not np.allclose(altered.loc[rows, "y"], original.loc[rows, "y"])
    np.testing.assert_allclose(np.sort(test_split["y"]), np.sort(altered.loc[rows, "y"]))
    assert test_split["probe"].std() > 1.0  # varies there, constant in the training runs


@pytest.mark.parametrize("name", DECISIONS)
def test_changing_only_test_runs_changes_no_decision(test_runs_changed, name):
    before, after, *_ = test_runs_changed
    if isinstance(before[name], pd.DataFrame):
        pd.testing.assert_frame_equal(before[name], after[name], check_exact=True, obj=name)
    else:
        assert before[name] == after[name], name
    if name == "features/features.json":
        assert "probe" not in after[name]["features"]


# --- the DAG: the test split is read by the evaluation rules only ----------------------------

# the surrogate reads the test runs only for its card's accuracy, after choosing on validation
TEST_READERS = {"evaluate", "evaluate_peers", "learning_curve", "multifidelity", "surrogate"}


def jobs_reading(dry_run: str, pattern: str) -> set[str]:
    """Rules of the dry-run jobs whose inputs match ``pattern`` (``all`` only collects)."""
    readers, rule = set(), None
    for line in dry_run.splitlines():
        if line.startswith(("rule ", "localrule ")):
            rule = line.split()[1].rstrip(":")
        elif line.strip().startswith("input:") and re.search(pattern, line):
            readers.add(rule)
    return readers - {"all"}


@pytest.mark.parametrize("inputs", ["features", "pca"])
def test_only_evaluation_rules_read_the_test_split(inputs, tmp_path):
    # --config would pass a nested number as a string: two repeats come from a second file
    (tmp_path / "repeats.yaml").write_text(yaml.safe_dump({"split": {"repeats": 2}}))
    result = snakemake(
        REPO,
        "-n",
        "--forceall",
        "--configfile",
        "config/smoke.yaml",
        str(tmp_path / "repeats.yaml"),
        "--config",
        f"model={{inputs: {inputs}}}",
        # multi-fidelity needs the features (a config error with pca inputs)
        *(["multifidelity={pairs: []}"] if inputs == "pca" else []),
    )
    out = result.stdout
    assert jobs_reading(out, r"/split/test\.parquet") <= TEST_READERS | {"pca_scores"}
    expected = TEST_READERS if inputs == "features" else TEST_READERS - {"multifidelity"}
    assert jobs_reading(out, r"/(split|pca)/test\.parquet") >= expected
    assert jobs_reading(out, r"/pca/test\.parquet") <= TEST_READERS
    assert "search" not in jobs_reading(out, r"test\.parquet")
    # the decisions before the models see the training runs and nothing else
    assert {"select_features", "pca"} <= jobs_reading(out, r"/split/train\.parquet")
    assert not {"select_features", "pca"} & jobs_reading(out, r"(validation|test)\.parquet")
    assert "split" not in jobs_reading(out, r"features\.json")
    assert re.search(r"repeat_1/search/greedy_bic/kernel\.json", out)
