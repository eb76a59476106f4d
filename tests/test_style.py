"""The project's own checks: ruff, snakefmt and snakemake --lint stay clean."""

import re
import subprocess
import sys

import pytest
from conftest import REPO


def run(*command):
    return subprocess.run(command, cwd=REPO, capture_output=True, text=True)


def test_ruff_check_is_clean():
    result = run(sys.executable, "-m", "ruff", "check", ".")
    assert result.returncode == 0, result.stdout[-4000:]


def test_ruff_format_is_clean():
    result = run(sys.executable, "-m", "ruff", "format", "--check", ".")
    assert result.returncode == 0, result.stdout[-4000:]


def test_snakefmt_is_clean():
    result = run(sys.executable, "-m", "snakefmt", "--check", "Snakefile", "workflow")
    assert result.returncode == 0, (result.stdout + result.stderr)[-4000:]


@pytest.mark.slow
def test_snakemake_lint_is_clean():
    result = run(sys.executable, "-m", "snakemake", "--lint", "--configfile", "config/smoke.yaml")
    assert result.returncode == 0 and "Lints for" not in result.stdout, result.stdout[-6000:]


def test_conda_environment_pins_equal_environment_txt():
    import yaml

    def pins(lines):
        return sorted(line.strip() for line in lines if "==" in line and not line.startswith("#"))

    txt = pins((REPO / "environment.txt").read_text().splitlines())
    env = yaml.safe_load((REPO / "workflow" / "envs" / "wheelgp.yaml").read_text())
    pip = next(d["pip"] for d in env["dependencies"] if isinstance(d, dict))
    assert pins(pip) == txt


def test_report_categories_are_numbered_once_each():
    """The report's sidebar lists its categories by number: one name per number."""
    import re

    names = set()
    for rules in sorted((REPO / "workflow" / "rules").glob("*.smk")):
        names |= set(re.findall(r'category="(\d+) ([^"]+)"', rules.read_text()))
    numbers = sorted(int(number) for number, _ in names)
    assert len(names) >= 7 and numbers == list(range(1, len(names) + 1)), sorted(names)


@pytest.mark.parametrize(
    "path", ["report.html", "results/smoke/report.html", "data/simulated/smoke/terra/x.parquet"]
)
def test_what_the_studies_and_their_reports_write_is_ignored_by_git(path):
    if not (REPO / ".git").exists():
        pytest.skip("not a git checkout")
    done = subprocess.run(["git", "check-ignore", "-q", path], cwd=REPO)
    assert done.returncode == 0, f"{path} is not ignored by .gitignore"


def test_result_paths_in_the_docs_name_their_study_folder():
    """Every study writes under results/<study>/: a documented path without it leads nowhere.

    A study is the default, a shipped study file, one the documents introduce by its file
    (``config/mine.yaml``), or a placeholder (``<study>``, ``{study}``)."""
    documents = [REPO / "README.md", *(REPO / "docs").glob("*.md"), *(REPO / "bench").glob("*.py")]
    texts = {document: document.read_text() for document in documents}
    studies = {p.stem for p in (REPO / "config").glob("*.yaml")} | {"default", "<study>", "{study}"}
    studies |= {name for text in texts.values() for name in re.findall(r"config/(\w+)\.yaml", text)}
    stray = []
    for document in documents:
        for number, line in enumerate(texts[document].splitlines(), 1):
            for folder in re.findall(r"(?<![\w./-])results/([^/`'\"\s)]+)/", line):
                if folder not in studies:
                    stray.append(f"{document.relative_to(REPO)}:{number}: results/{folder}/")
    assert stray == []
