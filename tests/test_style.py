"""The project's own checks: ruff, snakefmt and snakemake --lint stay clean."""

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
