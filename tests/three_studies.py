"""Three studies one after another in one checkout: separate, complete, each with its report.

    python tests/three_studies.py [--skip-default] [--keep DIR]

A fresh copy of the repository runs the default study (`snakemake -j2`), the smoke study
(`--configfile config/smoke.yaml`) and a table study (`--configfile config/tab.yaml`, a
60-row CSV table written here), in that order. After each run, for every study run so far:

* a dry run plans nothing (`snakemake -n`: "Nothing to be done"), and `snakemake --summary`
  lists no output to update;
* its report builds as README.md shows it (`snakemake --report results/<study>/report.html`,
  the study's `--configfile` after it), with no "Missing metadata" line;

and at the end `results/` holds exactly the three study folders, each overall table naming
that study's datasets only. With `--skip-default` the default study is only planned, after the
other two: every job it plans writes under `results/default/` or `data/simulated/default/`.
Exits non-zero on any failure. The default study costs about 10 minutes on 2 cores.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent))
from workflow_run import copy_repo, planned_jobs, snakemake, write_table_study  # noqa: E402

STUDIES = {
    "default": ((), {"terra", "scm"}),
    "smoke": (("--configfile", "config/smoke.yaml"), {"terra", "scm"}),
    "tab": (("--configfile", "config/tab.yaml"), {"tab"}),
}


def check_study(workdir: Path, name: str) -> list[str]:
    """Failures of one finished study: a dry run or summary that plans work, a bad report."""
    args, datasets = STUDIES[name]
    failures = []
    dry = snakemake(workdir, "-n", *args, check=False)
    if "Nothing to be done" not in dry.stdout + dry.stderr:
        failures.append(f"{name}: a dry run plans work:\n{dry.stdout[-2000:]}")
    planned = planned_jobs(workdir, *args)
    if planned:
        failures.append(
            f"{name}: --summary lists {len(planned)} output(s) to update: {planned[:5]}"
        )
    report = f"results/{name}/report.html"
    built = snakemake(workdir, "--report", report, *args, check=False)
    output = built.stdout + built.stderr
    if built.returncode != 0 or "Missing metadata" in output:
        failures.append(f"{name}: the report failed or misses metadata:\n{output[-2000:]}")
    elif (workdir / report).stat().st_size < 100_000:
        failures.append(f"{name}: {report} is only {(workdir / report).stat().st_size} bytes")
    overall = workdir / "results" / name / "tables" / "overall.parquet"
    if not overall.is_file():
        failures.append(f"{name}: {overall.relative_to(workdir)} is missing")
    elif set(pd.read_parquet(overall)["dataset"]) != datasets:
        failures.append(f"{name}: the overall table's datasets are not {sorted(datasets)}")
    return failures


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--skip-default", action="store_true", help="plan the default study instead of running it"
    )
    parser.add_argument("--keep", type=Path, help="run in this folder (kept) instead of a temp one")
    args = parser.parse_args(argv)
    order = ["smoke", "tab"] if args.skip_default else ["default", "smoke", "tab"]
    with tempfile.TemporaryDirectory(prefix="three_studies_") as tmp:
        workdir = copy_repo(args.keep or Path(tmp) / "repo")
        write_table_study(workdir)
        failures, done = [], []
        for name in order:
            start = time.perf_counter()
            run = snakemake(workdir, "-j2", *STUDIES[name][0], check=False)
            seconds = time.perf_counter() - start
            if run.returncode != 0:
                failures.append(f"{name}: the study failed:\n{run.stderr[-3000:]}")
                break
            done.append(name)
            found = [f for study in done for f in check_study(workdir, study)]
            print(
                f"{name} study: {seconds:.0f} s; then {len(done)} stud(ies) checked"
                f" ({', '.join(done)}): {len(found)} failure(s)",
                flush=True,
            )
            failures += found
        folders = sorted(p.name for p in (workdir / "results").iterdir())
        if folders != sorted(done):
            failures.append(f"results/ holds {folders}, expected {sorted(done)}")
        if args.skip_default:
            planned = planned_jobs(workdir)
            own = ("results/default/", "data/simulated/default/")
            stray = [p for p in planned if not p.startswith(own)]
            if not planned or stray or "results/default/tables/overall.md" not in planned:
                failures.append(f"default: planned {len(planned)}, outside its folders {stray[:5]}")
            print(
                f"default study planned: {len(planned)} output(s), {len(stray)} outside its folders"
            )
        for line in failures:
            print(f"FAILED {line}")
        print(f"{len(failures)} failure(s)")
    return 1 if failures else 0


if __name__ == "__main__":
    raise SystemExit(main())
