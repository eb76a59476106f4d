"""The GPyTorch SVGP side-by-side benchmark: its data plumbing (no GPyTorch needed), and
one small real fit where GPyTorch is installed."""

import numpy as np
import pytest
from pipeline_result import RUNS, STEPS, write_repeat_dir

from bench.compare import repeat_inputs, report
from bench.svgp import run
from wheelgp.gp.fit import subsample_rows


@pytest.fixture
def repeat_dir(tmp_path):
    return write_repeat_dir(tmp_path)


def least_squares_fit(seen):
    def fit(X, y, seed, log, **options):
        seen.append((X.copy(), seed, options))
        slope = np.linalg.lstsq(X, y, rcond=None)[0]
        predict = lambda X_new: (X_new @ slope, np.full(len(X_new), 0.1))  # noqa: E731
        return predict, {"seconds": 2.0, "neg_elbo": -1.0, "noise": 0.01}

    return fit


def test_run_fits_every_training_row_and_scores_against_finals_and_both_peers(repeat_dir):
    seen = []
    table = run(repeat_dir, log=lambda *_: None, fit=least_squares_fit(seen), inducing=64)
    ((X, seed, options),) = seen
    assert np.array_equal(X, repeat_inputs(repeat_dir)["X_train"]) and seed == 7
    assert options == {"inducing": 64}
    own = table[table["reference"] == ""].set_index("entry")
    # every method's final model, the SE-ARD peer and tuned HGB, with the rows each fitted
    assert list(own.index) == ["m1", "m2", "se_ard", "hgb", "svgp_64"]
    assert own["n_train"].to_dict() == {
        "m1": 50,
        "m2": 50,
        "se_ard": 50,
        "hgb": RUNS * STEPS,
        "svgp_64": RUNS * STEPS,
    }
    assert own.loc["svgp_64", "rmse"] == pytest.approx(0.0, abs=1e-9)
    assert own.loc["svgp_64", "fit_seconds"] == 2.0
    diffs = table[table["entry"] == "svgp_64"].set_index("reference")
    assert set(diffs.index) == {"", "m1", "m2", "se_ard", "hgb"}
    assert diffs.loc["m1", "rmse_high"] < 0  # exact against an error of scale 1: better
    assert "svgp_64" in report(table) and "better" in report(table)


def test_rows_fits_the_seeded_training_rows(repeat_dir):
    seen = []
    run(repeat_dir, rows=40, log=lambda *_: None, fit=least_squares_fit(seen))
    rows = subsample_rows(RUNS * STEPS, 40, 7)
    assert np.array_equal(seen[0][0], repeat_inputs(repeat_dir)["X_train"][rows])


@pytest.mark.slow
def test_svgp_learns_a_smooth_function_and_its_std_holds_the_noise():
    pytest.importorskip("gpytorch")
    from bench.svgp import fit_svgp

    rng = np.random.default_rng(0)
    X = rng.uniform(-2, 2, size=(600, 2))
    y = np.sin(2 * X[:, 0]) + 0.5 * X[:, 1] + 0.1 * rng.normal(size=600)
    lines = []
    predict, info = fit_svgp(X, y, inducing=32, steps=300, batch=200, lr=0.05, log=lines.append)
    X_new = rng.uniform(-2, 2, size=(200, 2))
    mean, std = predict(X_new)
    truth = np.sin(2 * X_new[:, 0]) + 0.5 * X_new[:, 1]
    assert np.sqrt(np.mean((mean - truth) ** 2)) < 0.2 * np.std(truth)
    # the predictive std includes the likelihood noise (0.1 here, in the target's units)
    assert np.all(std > 0.05) and np.median(std) < 0.4
    assert len(lines) == 10 and info["neg_elbo"] < 1.0
