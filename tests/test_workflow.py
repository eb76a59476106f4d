"""End-to-end: the smoke study in a temporary copy, partial reruns, determinism, the report.

These run Snakemake itself (as a user would, via its command line) in a copy
of the repository, so nothing here touches the working tree's results/.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from conftest import REPO, run_frame, write_run

from wheelgp.split import split_by_run

SNAKEMAKE = [sys.executable, "-m", "snakemake"]
COPIED = ("Snakefile", "workflow", "config")
# Columns that hold wall-clock measurements; everything else must be reproducible.
TIMING = re.compile(r"(?i)(seconds|time)")

THESIS_SPLIT = {"train": 0.7, "validation": 0.2, "test": 0.1}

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
    results = workdir / "results" / "smoke"
    for dataset, fidelity_runs in (("terra", 10), ("scm", 6)):
        report = json.loads((results / dataset / "ingest" / "report.json").read_text())
        assert report["runs_accepted"] == fidelity_runs and report["runs_quarantined"] == 0
        stats = pd.read_csv(results / dataset / "describe" / "statistics.csv").set_index("column")
        assert stats.loc["angular_velocity_y", "max"] <= 2.0 + 1e-9
        assert stats.loc["velocity_y", "std"] == 0.0  # the contract's exact zeros survive ingest
        first = results / dataset / "repeat_0"
        features = json.loads((first / "features" / "features.json").read_text())
        assert features["target"] == "force_x"
        assert not {"torque_y", "force_z", "velocity_y"} & set(features["features"])
        summary = json.loads((first / "split" / "summary.json").read_text())
        assert sum(s["runs"] for s in summary.values()) == fidelity_runs
        assert all(s["runs"] >= 1 for s in summary.values())
        pngs = [results / dataset / "figures" / f"{f}.png" for f in ("density", "height_map")]
        pngs += [
            first / "figures" / f"{f}.png"
            for f in ("correlation", "target_density", "tsne_2d", "scree", "comparison")
        ]
        for png in pngs:
            assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", png
        for method in ("greedy_bic",):
            kernel = json.loads((first / "search" / method / "kernel.json").read_text())
            assert kernel, f"{dataset}/{method} chose no kernel"
            trace = pd.read_parquet(first / "search" / method / "trace.parquet")
            assert len(trace) >= 2
    per_repeat = pd.read_parquet(results / "tables" / "repeat_0" / "overall.parquet")
    summary = pd.read_parquet(results / "tables" / "overall.parquet")
    assert list(summary["entry"]) == list(per_repeat["entry"])
    assert (summary["repeats"] == 1).all()


def test_noop_rerun_plans_nothing_and_is_quick(smoke):
    workdir, _ = smoke
    start = time.perf_counter()
    result = snakemake(workdir, "--configfile", "config/smoke.yaml", "-n")
    print(f"no-op dry run: {time.perf_counter() - start:.1f} s")
    assert "Nothing to be done" in result.stdout + result.stderr


def test_report_builds_offline(smoke):
    workdir, _ = smoke
    snakemake(workdir, "--report", "results/smoke/report.html", "--configfile", "config/smoke.yaml")
    html = (workdir / "results" / "smoke" / "report.html").read_text(errors="replace")
    assert len(html) > 100_000 and "Positional statistics" in html


def readme_commands(study: str) -> list[list[str]]:
    """The README's `snakemake ...` commands (in backticks) that name ``study``'s file."""
    text = (REPO / "README.md").read_text()
    commands = re.findall(r"`(snakemake [^`]+)`", " ".join(text.split()))
    return [c.split()[1:] for c in commands if f"config/{study}.yaml" in c]


def test_the_readme_commands_work_as_shown_after_the_smoke_study(smoke):
    """The report and the by-path command of README.md, word for word, on the smoke study."""
    workdir, _ = smoke
    commands = readme_commands("smoke")
    assert [c[0] for c in commands] == ["--report", "-j2"], commands
    for words in commands:
        result = snakemake(workdir, *words)
        output = result.stdout + result.stderr
        assert "Missing metadata" not in output and "Traceback" not in output, output[-3000:]
    html = (workdir / "results" / "smoke" / "report.html").read_text(errors="replace")
    assert len(html) > 100_000 and "surrogate" in html.lower()
    assert not (workdir / "report.html").exists()
    # the by-path target was read as a target, not as a second study file
    assert "Nothing to be done" in output
    assert "results/smoke/terra/figures/density.png" in " ".join(commands[1])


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


def copy_study(source: Path, dest: Path) -> Path:
    """A finished study folder, mtimes and Snakemake metadata included."""
    shutil.copytree(source, dest, symlinks=True)
    return dest


def aggregate(path: str) -> bool:
    """Outputs that read several datasets: the figures and per-run tables written from the
    cross-dataset comparison, and the multi-fidelity stage (its high-fidelity outputs read the
    low-fidelity dataset too)."""
    downstream = ("/figures/comparison.", "/figures/calibration.", "/runs.")
    return any(part in path for part in downstream) or "multifidelity" in path


SMOKE_STUDY = ("--configfile", "config/smoke.yaml")
TERRA_RUNS = Path("data") / "simulated" / "smoke" / "terra"


def only_terra_chain(planned: list[str]) -> None:
    """Every planned output is the terra dataset's or a cross-dataset aggregate's."""
    assert "results/smoke/terra/ingest/table.parquet" in planned
    assert not [p for p in planned if "scm" in p and not aggregate(p)], planned
    assert not [p for p in planned if p.startswith("results/default/")], planned


def test_deleting_one_simulated_run_alone_simulates_it_again(smoke, tmp_path):
    workdir = copy_study(smoke[0], tmp_path / "deleted")
    assert planned_jobs(workdir, *SMOKE_STUDY) == []
    (workdir / TERRA_RUNS / "run_0004.parquet").unlink()
    dry_run = snakemake(workdir, "-n", *SMOKE_STUDY).stdout
    assert "Nothing to be done" not in dry_run and "simulate_terra" in dry_run
    assert "simulate_scm" not in dry_run
    planned = planned_jobs(workdir, *SMOKE_STUDY)
    assert str(TERRA_RUNS / "run_0004.parquet") in planned
    only_terra_chain(planned)


def test_editing_one_simulated_run_alone_replans_its_dataset_only(smoke, tmp_path):
    workdir = copy_study(smoke[0], tmp_path / "edited")
    run = workdir / TERRA_RUNS / "run_0003.parquet"
    frame = pd.read_parquet(run)
    frame["force_x"] += 50.0
    frame.to_parquet(run, index=False)
    planned = planned_jobs(workdir, *SMOKE_STUDY)
    assert not [p for p in planned if p.startswith("data/")], planned  # not re-simulated
    only_terra_chain(planned)


def test_adding_one_simulated_run_alone_replans_its_dataset_only(smoke, tmp_path):
    workdir = copy_study(smoke[0], tmp_path / "added")
    study = yaml.safe_load((workdir / "config" / "smoke.yaml").read_text())
    study["datasets"]["terra"]["simulate"]["runs"] = 11
    # study: smoke; the keys in their order (Snakemake compares params as written)
    (workdir / "config" / "added.yaml").write_text(yaml.safe_dump(study, sort_keys=False))
    planned = planned_jobs(workdir, "--configfile", "config/added.yaml")
    assert str(TERRA_RUNS / "run_0010.parquet") in planned
    only_terra_chain(planned)


def test_studies_sit_side_by_side(smoke, tmp_path):
    """Smoke, then a table study in the same checkout, then the default study planned:
    three result sets in their own folders; neither run replans the other study."""
    workdir = copy_study(smoke[0], tmp_path / "studies")
    study = yaml.safe_load((workdir / "config" / "smoke.yaml").read_text())
    rng = np.random.default_rng(3)
    table = pd.DataFrame(rng.normal(size=(60, 3)), columns=["a", "b", "c"])
    table["y"] = np.sin(table["a"]) + 0.5 * table["b"] + 0.1 * rng.normal(size=60)
    table["batch"] = np.arange(60) // 6
    (workdir / "data" / "raw").mkdir(parents=True, exist_ok=True)
    table.to_csv(workdir / "data" / "raw" / "tab.csv", index=False)
    study.update(
        study="tab",
        datasets={"tab": {"table": {"path": "data/raw/tab.csv", "target": "y", "group": "batch"}}},
    )
    study["multifidelity"]["pairs"] = []
    (workdir / "config" / "tab.yaml").write_text(yaml.safe_dump(study))
    tab_study = ("--configfile", "config/tab.yaml")
    snakemake(workdir, *tab_study)
    for args in (SMOKE_STUDY, tab_study):
        assert "Nothing to be done" in snakemake(workdir, "-n", *args).stdout, args
    results = workdir / "results"
    assert (results / "tab" / "tables" / "overall.md").is_file()
    assert (
        results / "tab" / "tab" / "repeat_0" / "search" / "greedy_bic" / "kernel.json"
    ).is_file()
    for name, datasets in (("smoke", {"terra", "scm"}), ("tab", {"tab"})):
        overall = pd.read_parquet(results / name / "tables" / "overall.parquet")
        assert set(overall["dataset"]) == datasets, name
    assert sorted(p.name for p in results.iterdir()) == ["smoke", "tab"]
    # each study's report, as README shows it
    for name, args in (("smoke", SMOKE_STUDY), ("tab", tab_study)):
        snakemake(workdir, "--report", f"results/{name}/report.html", *args)
        assert (results / name / "report.html").stat().st_size > 100_000
    # the default study plans its own folders only, and then every job of its own
    planned = planned_jobs(workdir)
    assert planned and all(
        p.startswith(("results/default/", "data/simulated/default/")) for p in planned
    )
    assert "results/default/tables/overall.md" in planned
    assert "Nothing to be done" in snakemake(workdir, "-n", *SMOKE_STUDY).stdout


def test_a_second_run_as_separate_processes_gives_the_same_contents(smoke, tmp_path):
    """The same config and seed give the same results, whoever runs the jobs.

    A second run of the smoke study in a fresh copy, with the cluster-generic executor and
    a submit script that starts each job as a process of its own (every job starts a
    Snakemake of its own, as on a cluster node). Its targets are every Parquet table of
    the local run (the figures only draw them): each must hold the same contents.
    """
    local, _ = smoke
    a = parquet_contents(local)
    workdir = copy_repo(tmp_path / "cluster")
    submit = f"bash {REPO / 'tests' / 'local_submit.sh'}"
    snakemake(
        workdir,
        *a,  # targets before --configfile, which takes every value after it
        "--executor",
        "cluster-generic",
        "--cluster-generic-submit-cmd",
        submit,
        "--jobs",
        "2",
        "--seconds-between-status-checks",
        "1",
        *SMOKE_STUDY,
    )
    b = parquet_contents(workdir)
    assert a.keys() == b.keys() and len(a) > 20
    for name in a:
        pd.testing.assert_frame_equal(a[name], b[name], check_exact=False, rtol=1e-9, obj=name)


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


def test_smoke_surrogate_predicts_a_simulated_run_in_a_fresh_process(smoke, tmp_path):
    """The smoke study's SCM-like surrogate, alone in a copy whose other results are deleted,
    predicts a newly simulated run from the command line."""
    from wheelgp.simulate import write_dataset

    workdir = copy_study(smoke[0], tmp_path / "study")
    folder = workdir / "results" / "smoke" / "scm" / "surrogate"
    card = (folder / "card.md").read_text()
    assert "Surrogate.load" in card and "Test accuracy" in card
    meta = json.loads((folder / "surrogate.json").read_text())
    assert meta["reproduction"]["max_relative_mean"] < 1e-8
    assert meta["reproduction"]["max_relative_std"] < 1e-8
    kept = tmp_path / "surrogate"
    shutil.move(folder, kept)
    shutil.rmtree(workdir / "results")
    runs = tmp_path / "new"
    write_dataset(runs, fidelity="scm", n_runs=1, seed=123)
    out = tmp_path / "predicted.parquet"
    result = subprocess.run(
        [sys.executable, "-m", "wheelgp", "predict", str(kept), str(runs), "-o", str(out)],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert result.returncode == 0, result.stderr
    predicted = pd.read_parquet(out)
    assert len(predicted) == 151 and predicted["std"].gt(0).all()
    assert np.isfinite(predicted["mean"]).all()
