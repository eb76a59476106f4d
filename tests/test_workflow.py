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

import numpy as np
import pandas as pd
import pytest
import yaml
from conftest import REPO
from workflow_run import (
    SMOKE_STUDY,
    copy_repo,
    parquet_contents,
    planned_jobs,
    snakemake,
    write_table_study,
)

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def smoke(tmp_path_factory):
    workdir = copy_repo(tmp_path_factory.mktemp("smoke"))
    start = time.perf_counter()
    snakemake(workdir, "--configfile", "config/smoke.yaml")
    return workdir, time.perf_counter() - start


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
    write_table_study(workdir)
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


#: the SCM-like dataset's tables, its tables of models and kernels, and the multi-fidelity stage's
CLUSTER_TARGETS = (
    "results/smoke/scm/",
    "results/smoke/tables/repeat_0/scm/models_",
    "results/smoke/tables/repeat_0/scm/kernels.",
    "results/smoke/multifidelity/",
    "results/smoke/tables/repeat_0/multifidelity.",
)


def test_a_second_run_as_separate_processes_gives_the_same_contents(smoke, tmp_path):
    """The same config and seed give the same results, whoever runs the jobs.

    A second run of the smoke study in a fresh copy, with the cluster-generic executor and
    a submit script that starts each job as a process of its own (every job starts a
    Snakemake of its own, as on a cluster node). Its targets are the local run's Parquet
    tables of the SCM-like dataset and of the multi-fidelity stage, which takes the
    TerRA-like dataset's front half with it: every rule that writes a table of one dataset
    runs (the figures only draw them; the TerRA-like models run the same rules again), and
    every table the second run writes must hold the local run's contents.
    """
    local, _ = smoke
    a = parquet_contents(local)
    targets = [name for name in a if name.startswith(CLUSTER_TARGETS)]
    workdir = copy_repo(tmp_path / "cluster")
    submit = f"bash {REPO / 'tests' / 'local_submit.sh'}"
    snakemake(
        workdir,
        *targets,  # before --configfile, which takes every value after it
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
    assert set(targets) <= b.keys() <= a.keys() and len(b) > 20
    stages = (
        "/terra/repeat_0/split/",
        "/pca/",
        "/evaluate/",
        "/peers/",
        "/learning_curve/",
        "/models_",
    )
    assert all(any(stage in name for name in b) for stage in stages)
    for name in b:
        pd.testing.assert_frame_equal(a[name], b[name], check_exact=False, rtol=1e-9, obj=name)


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
