"""The evaluation rule scripts, chained on a tiny study with a stand-in ``snakemake`` object.

The scripts run in one subprocess (their logging setup is process-wide), in
DAG order: evaluate -> peers -> learning curve -> tables -> figures -> benchmarks.
"""

import json
import os
import subprocess
import sys
import textwrap

import pandas as pd
import pytest
from conftest import REPO
from evaluate_splits import FAST_SETTINGS, FEATURES, TARGET, splits

# every test runs the evaluation scripts in a subprocess
pytestmark = pytest.mark.slow

kernels = pytest.importorskip("wheelgp.kernels")

DRIVER = textwrap.dedent(
    """
    import json, runpy, sys
    from types import SimpleNamespace as NS

    for job in json.load(open(sys.argv[1])):
        snakemake = NS(
            input=NS(**job["input"]), output=NS(**job["output"]), params=NS(**job["params"]),
            wildcards=NS(**job["wildcards"]), log=[job["log"]], threads=1,
        )
        runpy.run_path(job["script"], init_globals={"snakemake": snakemake})
    """
)


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    root = tmp_path_factory.mktemp("study")
    data = {}
    for name, frame in zip(("train", "validation", "test"), splits(), strict=True):
        data[name] = str(root / f"{name}.parquet")
        frame.to_parquet(data[name], index=False)
    data["features"] = str(root / "features.json")
    (root / "features.json").write_text(json.dumps({"features": FEATURES, "target": TARGET}))
    found = {
        "halving": "DotProduct + White",
        "greedy_bic": "Constant * RBF(d0) + DotProduct + White",
    }
    # greedy_bic's search ran under rank-Gauss inputs; halving's kernel.json predates transforms
    transform = {"greedy_bic": "rank_gauss"}
    for method, text in found.items():
        kernel = kernels.parse_kernel(text).to_json()
        if method in transform:
            kernel["input_transform"] = transform[method]
        (root / f"{method}.json").write_text(json.dumps(kernel))
        info = {"fell_back": method == "halving", "fallback": "every candidate failed; ..."}
        info["input_transform"] = transform.get(method, "standard")
        (root / f"{method}_info.json").write_text(json.dumps(info))
    # the last feature is a derived input
    (root / "derived.csv").write_text(f"column,kind,from,skipped\n{FEATURES[-1]},slip,x,\n")
    bench = root / "benchmarks" / "evaluate" / "scm"
    bench.mkdir(parents=True)
    (bench / "halving.tsv").write_text(
        "s\th:m:s\tmax_rss\tmax_vms\tmax_uss\tmax_pss\tio_in\tio_out\tmean_load\tcpu_time\n"
        "2.5\t0:00:02\t300\t400\t280\t290\t0\t1\t90\t2.2\n"
    )

    def tables(stem):
        return {
            k: str(root / f"{stem}.{ext}")
            for k, ext in (("parquet", "parquet"), ("csv", "csv"), ("markdown", "md"))
        }

    settings, seed, methods = FAST_SETTINGS, 0, sorted(found)
    splits_in = {k: data[k] for k in ("train", "validation", "test", "features")}
    jobs = []
    for method in methods:
        wc = {"dataset": "scm", "repeat": "0", "method": method}
        jobs.append(
            dict(
                script="evaluate.py",
                wildcards=wc,
                params={"settings": settings, "seed": seed},
                input={**splits_in, "kernel": str(root / f"{method}.json")},
                output={
                    k: str(root / f"{method}_{k}.{e}")
                    for k, e in (
                        ("metrics", "parquet"),
                        ("timings", "parquet"),
                        ("fitted", "json"),
                        ("predictions", "parquet"),
                        ("posterior", "json"),
                        ("posterior_arrays", "npz"),
                    )
                },
            )
        )
    jobs += [
        dict(
            script="evaluate_peers.py",
            wildcards={"dataset": "scm", "repeat": "0"},
            params={"settings": settings, "seed": seed},
            input=splits_in,
            output={
                k: str(root / f"peers_{k}.{e}")
                for k, e in (
                    ("metrics", "parquet"),
                    ("timings", "parquet"),
                    ("fitted", "json"),
                    ("predictions", "parquet"),
                    ("runs", "parquet"),
                    ("posterior", "json"),
                    ("posterior_arrays", "npz"),
                )
            },
        ),
        dict(
            script="table_dataset.py",
            wildcards={"dataset": "scm", "repeat": "0"},
            params={"methods": methods, "label": "SCM"},
            input={
                **{
                    k: [str(root / f"{m}_{k}.{e}") for m in methods]
                    for k, e in (("metrics", "parquet"), ("timings", "parquet"), ("fitted", "json"))
                },
                "kernels": [str(root / f"{m}.json") for m in methods],
                "infos": [str(root / f"{m}_info.json") for m in methods],
                "features": data["features"],
            },
            output={
                **{k: [tables(f"{m}_table")[k] for m in methods] for k in tables("x")},
                "times_csv": [str(root / f"{m}_times.csv") for m in methods],
                "times_markdown": [str(root / f"{m}_times.md") for m in methods],
                **{f"kernels_{k}": v for k, v in tables("kernels").items()},
            },
        ),
        dict(
            script="table_overall.py",
            wildcards={},
            params={
                "repeats": [0],
                "links": ["repeat_0/overall.md"],
                "intervals": {"resamples": 500, "seed": 0, "level": 0.95},
                "labels": {"scm": "SCM"},
                "units": {"scm": "run"},
                "runs_keys": [["scm", 0]],
                "fitted_keys": [["scm", m, 0] for m in methods],
                "features_keys": [["scm", 0]],
                "datasets": ["scm"],
                "model_inputs": "features",
            },
            input={
                "metrics": [str(root / f"{m}_metrics.parquet") for m in methods],
                "peers": [str(root / "peers_metrics.parquet")],
                "predictions": [str(root / f"{m}_predictions.parquet") for m in methods],
                "peer_predictions": [str(root / "peers_predictions.parquet")],
                "runs": [str(root / "peers_runs.parquet")],
                "fitted": [str(root / f"{m}_fitted.json") for m in methods],
                "peer_fitted": [str(root / "peers_fitted.json")],
                "features": [data["features"]],
                "derived": [str(root / "derived.csv")],
            },
            output={
                **{k: [v] for k, v in tables("overall").items()},
                **{f"summary_{k}": v for k, v in tables("summary").items()},
                "calibration": [str(root / "calibration.parquet")],
                **{f"runs_{k}": [v] for k, v in tables("runs").items()},
                "pooled_parquet": str(root / "pooled.parquet"),
                "pooled_csv": str(root / "pooled.csv"),
            },
        ),
        dict(
            script="learning_curve.py",
            wildcards={"dataset": "scm", "repeat": "0"},
            params={
                "methods": methods,
                "settings": settings,
                "seed": seed,
                "label": "SCM",
                "score": "fraction_of_full",
            },
            input={
                "train": data["train"],
                "test": data["test"],
                "features": data["features"],
                "kernels": [str(root / f"{m}.json") for m in methods],
                "fitted": [str(root / f"{m}_fitted.json") for m in methods],
            },
            output={
                "curves": [str(root / f"{m}_curve.parquet") for m in methods],
                "png": str(root / "curves.png"),
                "svg": str(root / "curves.svg"),
            },
        ),
        dict(
            script="plot_comparison.py",
            wildcards={"dataset": "scm", "repeat": "0"},
            params={"label": "SCM"},
            input={
                "overall": str(root / "overall.parquet"),
                "calibration": str(root / "calibration.parquet"),
            },
            output={
                "png": str(root / "comparison.png"),
                "svg": str(root / "comparison.svg"),
                "calibration_png": str(root / "calibration.png"),
                "calibration_svg": str(root / "calibration.svg"),
            },
        ),
        dict(
            script="benchmark_table.py",
            wildcards={},
            params={},
            input={"benchmarks": [str(bench / "halving.tsv")]},
            output=tables("benchmarks"),
        ),
    ]
    for i, job in enumerate(jobs):
        job["script"] = str(REPO / "workflow" / "scripts" / job["script"])
        job["log"] = str(root / f"job{i}.log")
    (root / "jobs.json").write_text(json.dumps(jobs))
    (root / "driver.py").write_text(DRIVER)
    result = subprocess.run(
        [sys.executable, str(root / "driver.py"), str(root / "jobs.json")],
        capture_output=True,
        text=True,
        env={**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"},
    )
    assert result.returncode == 0, result.stderr[-4000:]
    return root


def test_evaluate_script_labels_rows_with_dataset_repeat_and_method(study):
    metrics = pd.read_parquet(study / "greedy_bic_metrics.parquet")
    assert list(metrics["model"]) == ["basic", "found", "final"]
    assert set(metrics["dataset"]) == {"scm"} and set(metrics["method"]) == {"greedy_bic"}
    assert set(metrics["repeat"]) == {0}
    assert "train_seconds" in pd.read_parquet(study / "greedy_bic_timings.parquet")


def test_learning_curve_script_uses_the_final_model(study):
    curve = pd.read_parquet(study / "halving_curve.parquet")
    assert sorted(set(curve["size"])) == [10, 30, 60]
    assert set(curve["method"]) == {"halving"}


def test_table_scripts_write_all_three_formats(study):
    for stem in (
        "halving_table",
        "greedy_bic_table",
        "kernels",
        "overall",
        "summary",
        "benchmarks",
    ):
        for ext in ("parquet", "csv", "md"):
            assert (study / f"{stem}.{ext}").stat().st_size > 0, f"{stem}.{ext}"
    kernels_table = pd.read_parquet(study / "kernels.parquet")
    assert list(kernels_table["Method"]) == ["greedy_bic", "halving"]
    assert list(kernels_table["Fallback"]) == ["", "every candidate failed; ..."]
    assert "Training time" not in pd.read_csv(study / "halving_table.csv").columns
    method = pd.read_csv(study / "greedy_bic_table.csv").set_index("Model")
    kernel = json.loads((study / "greedy_bic.json").read_text())["expression"]
    assert method.loc["Found model", "Kernel"] == method.loc["Final model", "Kernel"] == kernel
    assert method.loc["Basic model", "Kernel"] == "Constant × RBF + White"
    assert list(pd.read_csv(study / "halving_times.csv").columns) == ["Model", "Training time [s]"]
    overall = pd.read_parquet(study / "overall.parquet")
    assert list(overall["entry"]) == [
        "basic",
        "greedy_bic",
        "halving",
        "hgb",
        "linear",
        "se_ard",
        "hgb_subsample",
        "linear_subsample",
    ]
    assert {"rmse_low", "rmse_high", "rmse_vs_se_ard_high", "meets_goal"} <= set(overall.columns)
    assert "**Verdict:**" in (study / "overall.md").read_text()


def test_the_tables_say_which_inputs_and_input_transform_a_result_used(study):
    overall = pd.read_parquet(study / "overall.parquet").set_index("entry")
    assert set(overall["inputs"]) == {f"thesis inputs + derived: {FEATURES[-1]}"}
    # the found model starts under its search's transform; the basic model stays standard
    assert overall.loc["greedy_bic", "search_transform"] == "rank_gauss"
    assert overall.loc["halving", "search_transform"] == "standard"
    assert overall.loc["basic", "input_transform"] == "standard"
    assert overall.loc["hgb", "input_transform"] == "none"
    fitted = json.loads((study / "greedy_bic_fitted.json").read_text())
    assert fitted["models"]["found"]["config"]["input_scaling"] == "rank_gauss"
    assert overall.loc["greedy_bic", "input_transform"] == fitted["chosen"]["input_scaling"]
    page = (study / "overall.md").read_text()
    assert f"**Inputs:** thesis inputs + derived: {FEATURES[-1]}." in page
    kernels_table = pd.read_parquet(study / "kernels.parquet").set_index("Method")
    assert kernels_table.loc["greedy_bic", "Input transform"] == "rank_gauss"


def test_per_run_table_has_one_row_per_test_run_and_its_regime(study):
    runs = pd.read_parquet(study / "runs.parquet")
    assert sorted(runs["run_id"]) == [f"run_{i:04d}" for i in range(5)]
    assert {"rows", "force_x_std", "rmse_basic", "coverage95_basic"} <= set(runs.columns)


def test_evaluate_scripts_write_predictions_of_every_test_row(study):
    predictions = pd.read_parquet(study / "peers_predictions.parquet")
    assert len(predictions) == 5 * 50
    assert list(predictions.columns[:3]) == ["dataset", "repeat", "model"]


def test_figure_scripts_write_png_and_svg(study):
    for stem in ("curves", "comparison", "calibration"):
        assert (study / f"{stem}.png").read_bytes().startswith(b"\x89PNG")
        assert b"<svg" in (study / f"{stem}.svg").read_bytes()[:2000]


def test_summary_over_one_repeat_is_that_repeat_with_no_spread_and_links_it(study):
    overall = pd.read_parquet(study / "overall.parquet")
    summary = pd.read_parquet(study / "summary.parquet")
    assert list(summary["entry"]) == list(overall["entry"])
    pd.testing.assert_series_equal(
        summary["rmse_mean"], overall["rmse"], check_names=False, check_exact=True
    )
    assert summary["rmse_std"].isna().all() and (summary["repeats"] == 1).all()
    assert "[repeat 0](repeat_0/overall.md)" in (study / "summary.md").read_text()
