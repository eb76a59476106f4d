"""A finished pipeline result in miniature, for the tests of the side-by-side benchmark
commands (``bench.autoemulate``, ``bench.svgp``)."""

import json

import numpy as np
import pandas as pd

FEATURES = ["a", "b"]
RUNS, STEPS = 6, 30


def split_frame(prefix, seed):
    rng = np.random.default_rng(seed)
    frame = pd.DataFrame(
        {
            "run_id": np.repeat([f"{prefix}{i}" for i in range(RUNS)], STEPS),
            "step": np.tile(np.arange(STEPS), RUNS),
            "a": rng.normal(size=RUNS * STEPS),
            "b": rng.normal(size=RUNS * STEPS),
            "unused": rng.normal(size=RUNS * STEPS),
        }
    )
    frame["force_x"] = 2.0 * frame["a"] - frame["b"]
    return frame


def write_repeat_dir(tmp_path):
    """A finished pipeline result in miniature: split, features, two methods and the peers."""
    root = tmp_path / "results" / "scm" / "repeat_0"
    for folder in ("split", "features", "peers", "evaluate/m1", "evaluate/m2"):
        (root / folder).mkdir(parents=True)
    train, test = split_frame("tr", 0), split_frame("te", 1)
    train.to_parquet(root / "split" / "train.parquet", index=False)
    test.to_parquet(root / "split" / "test.parquet", index=False)
    (root / "features" / "features.json").write_text(
        json.dumps({"features": FEATURES, "target": "force_x"})
    )
    y = test["force_x"].to_numpy()
    error = np.random.default_rng(2).normal(size=len(y))

    def predictions(model, scale, **extra):
        return pd.DataFrame(
            dict(
                model=model,
                run_id=test["run_id"],
                step=test["step"],
                y=y,
                mean=y + scale * error,
                std=scale,
                **extra,
            )
        )

    for method, scale in (("m1", 1.0), ("m2", 2.0)):
        pd.concat(
            [predictions("basic", 3.0), predictions("final", scale)], ignore_index=True
        ).to_parquet(root / "evaluate" / method / "predictions.parquet", index=False)
        (root / "evaluate" / method / "fitted.json").write_text(
            json.dumps({"train_subsample": 50, "random_state": 7})
        )
        metrics = pd.DataFrame({"model": ["basic", "final"], "n_train": [50, 50]})
        metrics.to_parquet(root / "evaluate" / method / "metrics.parquet", index=False)
    pd.concat([predictions("se_ard", 1.5), predictions("hgb", 0.5)], ignore_index=True).to_parquet(
        root / "peers" / "predictions.parquet", index=False
    )
    peers = pd.DataFrame({"model": ["se_ard", "hgb"], "n_train": [50, RUNS * STEPS]})
    peers.to_parquet(root / "peers" / "metrics.parquet", index=False)
    return root
