"""End-to-end: the smoke study in a temporary copy, partial reruns, determinism, the report.

These run Snakemake itself (as a user would, via its command line) in a copy
of the repository, so nothing here touches the working tree's results/.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
import yaml
from conftest import REPO, run_frame, write_run

SNAKEMAKE = [sys.executable, "-m", "snakemake"]
COPIED = ("Snakefile", "workflow", "config")
# Columns that hold wall-clock measurements; everything else must be reproducible.
TIMING = re.compile(r"(?i)(seconds|time)")

pytestmark = pytest.mark.slow


def copy_repo(dest: Path) -> Path:
    dest.mkdir(parents=True, exist_ok=True)
    for name in COPIED:
        source = REPO / name
        if source.is_dir():
            shutil.copytree(source, dest / name, ignore=shutil.ignore_patterns("__pycache__"))
        else:
            shutil.copy2(source, dest / name)
    return dest


def snakemake(workdir: Path, *args: str, check: bool = True) -> subprocess.CompletedProcess:
    result = subprocess.run(
        [*SNAKEMAKE, "--cores", "2", *args],
        cwd=workdir,
        capture_output=True,
        text=True,
    )
    if check and result.returncode != 0:
        raise AssertionError(f"snakemake {' '.join(args)} failed:\n{result.stderr[-6000:]}")
    return result


def planned_jobs(workdir: Path, *args: str) -> list[str]:
    """Output files that a run would (re)create, from `snakemake --summary`."""
    out = snakemake(workdir, "--summary", *args).stdout
    rows = [line.split("\t") for line in out.splitlines()[1:] if "\t" in line]
    return sorted(row[0] for row in rows if row[-1].strip() != "no update")


@pytest.fixture(scope="module")
def smoke(tmp_path_factory):
    workdir = copy_repo(tmp_path_factory.mktemp("smoke"))
    start = time.perf_counter()
    snakemake(workdir, "--configfile", "config/smoke.yaml")
    return workdir, time.perf_counter() - start


def parquet_contents(root: Path) -> dict[str, pd.DataFrame]:
    frames = {}
    for path in sorted((root / "results").rglob("*.parquet")):
        if "benchmark" in path.name:
            continue
        frame = pd.read_parquet(path)
        frames[str(path.relative_to(root))] = frame[
            [c for c in frame.columns if not TIMING.search(c)]
        ]
    return frames


def test_smoke_study_produces_sane_outputs(smoke):
    workdir, seconds = smoke
    print(f"smoke study wall time: {seconds:.1f} s")
    results = workdir / "results"
    for dataset, fidelity_runs in (("terra", 10), ("scm", 6)):
        report = json.loads((results / dataset / "ingest" / "report.json").read_text())
        assert report["runs_accepted"] == fidelity_runs and report["runs_quarantined"] == 0
        stats = pd.read_csv(results / dataset / "describe" / "statistics.csv").set_index("column")
        assert stats.loc["angular_velocity_y", "max"] <= 2.0 + 1e-9
        assert stats.loc["velocity_y", "std"] == 0.0  # the contract's exact zeros survive ingest
        features = json.loads((results / dataset / "features" / "features.json").read_text())
        assert features["target"] == "force_x"
        assert not {"torque_y", "force_z", "velocity_y"} & set(features["features"])
        summary = json.loads((results / dataset / "split" / "summary.json").read_text())
        assert sum(s["runs"] for s in summary.values()) == fidelity_runs
        assert all(s["runs"] >= 1 for s in summary.values())
        for figure in (
            "density",
            "correlation",
            "target_density",
            "tsne_2d",
            "scree",
            "height_map",
        ):
            png = results / dataset / "figures" / f"{figure}.png"
            assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", png
        for method in ("greedy_bic",):
            kernel = json.loads((results / dataset / "search" / method / "kernel.json").read_text())
            assert kernel, f"{dataset}/{method} chose no kernel"
            trace = pd.read_parquet(results / dataset / "search" / method / "trace.parquet")
            assert len(trace) >= 2


def test_noop_rerun_plans_nothing_and_is_quick(smoke):
    workdir, _ = smoke
    start = time.perf_counter()
    result = snakemake(workdir, "--configfile", "config/smoke.yaml", "-n")
    print(f"no-op dry run: {time.perf_counter() - start:.1f} s")
    assert "Nothing to be done" in result.stdout + result.stderr


def test_report_builds_offline(smoke):
    workdir, _ = smoke
    snakemake(workdir, "--configfile", "config/smoke.yaml", "--report", "results/report.html")
    html = (workdir / "results" / "report.html").read_text(errors="replace")
    assert len(html) > 100_000 and "Positional statistics" in html


def test_same_config_and_seed_give_equal_parquet_contents(smoke, tmp_path):
    first, _ = smoke
    second = copy_repo(tmp_path / "again")
    snakemake(second, "--configfile", "config/smoke.yaml")
    a, b = parquet_contents(first), parquet_contents(second)
    assert a.keys() == b.keys() and len(a) > 20
    for name in a:
        pd.testing.assert_frame_equal(a[name], b[name], check_exact=False, rtol=1e-9, obj=name)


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

FRONT = ("ingest/report.md", "describe/statistics.md", "pca/explained_variance.csv")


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
    targets = [f"results/{d}/{f}" for d in study["datasets"] for f in FRONT]
    snakemake(workdir, *targets, "--configfile", "config/user.yaml")
    return workdir, targets


def test_changing_one_raw_file_replans_only_its_dataset(user_runs):
    workdir, targets = user_runs
    assert planned_jobs(workdir, *targets, "--configfile", "config/user.yaml") == []
    kinematics, hm = run_frame(rows=20, seed=999)
    write_run(workdir / "data" / "raw" / "rover_a" / "run_002.parquet", kinematics, hm)
    planned = planned_jobs(workdir, *targets, "--configfile", "config/user.yaml")
    assert planned, "a changed raw file must replan its dataset"
    assert all(path.startswith("results/rover_a/") for path in planned), planned
    assert "results/rover_a/ingest/table.parquet" in planned


def test_table_dataset_runs_through_the_same_stages(user_runs):
    workdir, _ = user_runs
    summary = json.loads((workdir / "results" / "plain" / "split" / "summary.json").read_text())
    assert {k: v["runs"] for k, v in summary.items()} == {"train": 7, "validation": 2, "test": 1}
    assert summary["train"]["rows"] == 42


# --- the DAG: the test split is read by the evaluation rules only ----------------------------

TEST_READERS = {"evaluate", "evaluate_peers", "learning_curve"}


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
def test_only_evaluation_rules_read_the_test_split(inputs):
    result = snakemake(
        REPO,
        "-n",
        "--forceall",
        "--configfile",
        "config/smoke.yaml",
        "--config",
        f"model={{inputs: {inputs}}}",
    )
    out = result.stdout
    assert jobs_reading(out, r"/split/test\.parquet") <= TEST_READERS | {"pca_scores"}
    assert jobs_reading(out, r"/(split|pca)/test\.parquet") >= TEST_READERS
    assert jobs_reading(out, r"/pca/test\.parquet") <= TEST_READERS
    assert "search" not in jobs_reading(out, r"test\.parquet")
