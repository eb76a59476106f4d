"""``python -m bench.search --pipeline-comparison`` and ``--structure-panel`` on a finished
study's repeat folder: they score the models the evaluation stage reports."""

import numpy as np
import pytest
from evaluate_splits import FAST_SETTINGS, FEATURES, TARGET, one_blas_thread, splits  # noqa: F401
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, DotProduct, WhiteKernel

from wheelgp.evaluate import evaluate_method, evaluate_peers

# every test fits the evaluation models and peers
pytestmark = pytest.mark.slow

SPARSE = {"exact_row_limit": 100, "inducing": 16, "max_iter": 5}
SETTINGS = {**FAST_SETTINGS, "sparse": SPARSE}


def found_kernel():
    return ConstantKernel() * RBF(np.ones(len(FEATURES))) + DotProduct() + WhiteKernel()


def _write_repeat(repeat_dir):
    """The splits and chosen inputs of a finished study's ``results/<dataset>/repeat_<r>``."""
    from wheelgp.io import write_json

    train, validation, test = splits()
    (repeat_dir / "split").mkdir()
    for name, frame in (("train", train), ("validation", validation), ("test", test)):
        frame.to_parquet(repeat_dir / "split" / f"{name}.parquet")
    write_json({"features": FEATURES, "target": TARGET}, repeat_dir / "features" / "features.json")
    return train, validation, test


def test_pipeline_comparison_refits_the_pipelines_final_and_se_ard_models(tmp_path):
    """``bench.search --pipeline-comparison`` scores the models the pipeline reports: its
    test RMSE/NLPD are evaluate_method's (final) and evaluate_peers' (se_ard)."""
    from bench.search import pipeline_comparison
    from wheelgp.io import write_json
    from wheelgp.kernels import KernelExpr

    train, validation, test = _write_repeat(tmp_path)
    expr = KernelExpr.from_sklearn(found_kernel())
    kernel = {**expr.to_json(), "expression": str(expr), "alpha": 1e-10}
    write_json(kernel, tmp_path / "search" / "m" / "kernel.json")

    rows = pipeline_comparison(tmp_path, method="m", evaluation=SETTINGS).set_index("split")
    method, _, _ = evaluate_method(expr, train, validation, test, FEATURES, TARGET, SETTINGS)
    peers, _, _ = evaluate_peers(train, validation, test, FEATURES, TARGET, SETTINGS)
    final = method.set_index("model").loc["final"]
    se_ard = peers.set_index("model").loc["se_ard"]
    assert rows.loc["test", "final_rmse"] == pytest.approx(final["rmse"], rel=1e-6)
    assert rows.loc["test", "final_nlpd"] == pytest.approx(final["nlpd"], rel=1e-6)
    assert rows.loc["test", "se_ard_rmse"] == pytest.approx(se_ard["rmse"], rel=1e-6)
    assert rows.loc["test", "d_rmse"] == pytest.approx(final["rmse"] - se_ard["rmse"], abs=1e-9)
    low, high = rows.loc["validation", ["d_nlpd_low", "d_nlpd_high"]]
    assert low <= rows.loc["validation", "d_nlpd"] <= high


def test_structure_panel_scores_hand_written_structures_against_the_se_ard_peer(tmp_path):
    """``bench.search --structure-panel``: its reference is the evaluation's se_ard peer
    (the same test RMSE), and every structure is deployed sparse past the row limit."""
    from bench.search import structure_panel

    train, validation, test = _write_repeat(tmp_path)
    panel = ("Constant * Matern52(ard) + White", "Constant * RBF(ard) * DotProduct + White")

    rows = structure_panel(tmp_path, panel, evaluation=SETTINGS)
    peers, _, _ = evaluate_peers(train, validation, test, FEATURES, TARGET, SETTINGS)
    se_ard = peers.set_index("model").loc["se_ard"]
    assert list(rows["structure"].unique()) == list(panel)
    assert list(rows["split"]) == ["validation", "test"] * len(panel)
    assert (rows["kind"] == "sparse").all() and (rows["status"] == "ok").all()
    test_rows = rows[rows["split"] == "test"]
    assert np.allclose(test_rows["se_ard_rmse"], se_ard["rmse"], rtol=1e-6)
    assert np.allclose(test_rows["d_rmse"], test_rows["model_rmse"] - test_rows["se_ard_rmse"])
    assert (test_rows["d_rmse_low"] <= test_rows["d_rmse"] + 1e-12).all()
    assert (test_rows["d_rmse"] <= test_rows["d_rmse_high"] + 1e-12).all()
