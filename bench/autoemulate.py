"""AutoEmulate's default flow beside the pipeline's models: ``python -m bench.autoemulate``.

::

    python -m bench.autoemulate results/<study>/<dataset>/repeat_<r> [...] [--cap 2000]
        [--out rows.csv]

For each finished pipeline result ``results/<study>/<dataset>/repeat_<r>`` the command fits
AutoEmulate (``autoemulate.AutoEmulate`` with its defaults: every emulator it ships,
hyperparameters tuned and compared by its cross-validation) on the inputs and the
training rows the pipeline's GPs use (``features/features.json``'s inputs, the
split's training rows, the same seeded subsample of ``train_subsample`` rows that the
evaluation stage fitted, read from ``evaluate/<method>/fitted.json``), predicts every
test row, and scores it against every method's final model and the SE-ARD peer from
the pipeline's own test predictions, with the same by-run bootstrap intervals as the
pipeline's tables (:class:`wheelgp.evaluate.intervals.RunBootstrap`, the study's
``evaluate.intervals`` defaults). ``--cap N`` adds a second AutoEmulate fit on N
seeded training rows (every training row when the split has fewer).

AutoEmulate's default flow holds out a random part of the rows it is given as its own
test set and fits the chosen emulator on the rest; the report states the rows given.
The predictive standard deviation of a GP includes its fitted likelihood noise
(AutoEmulate's default prediction is that of the latent function); an emulator
without a predictive distribution gets no NLPD or coverage.

AutoEmulate and its torch are benchmark-only requirements (``bench/requirements.txt``):
only :func:`fit_autoemulate` imports them.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
import pandas as pd

from bench.compare import (
    PEER,
    comparison,
    pipeline_predictions,
    repeat_inputs,
    report,
    training_rows,
)
from wheelgp.evaluate.intervals import predictions_frame
from wheelgp.io import write_parquet

#: Label of the AutoEmulate entries: ``autoemulate_<rows>``.
ENTRY = "autoemulate"


def fit_autoemulate(X, y, seed: int, log=print):
    """AutoEmulate's default flow on ``(X, y)``: returns ``(predict, info)``.

    ``predict(X_new) -> (mean, std)`` of the best emulator of AutoEmulate's own
    comparison, as AutoEmulate fitted it; ``std`` is NaN where the emulator has no
    predictive distribution, and includes the fitted likelihood noise of a GP.
    ``info``: the chosen emulator's name, AutoEmulate's summary table and the
    seconds the flow took.
    """
    import torch
    from autoemulate import AutoEmulate

    torch.manual_seed(seed)
    t0 = time.perf_counter()
    ae = AutoEmulate(
        torch.as_tensor(X, dtype=torch.float32),
        torch.as_tensor(y, dtype=torch.float32).reshape(-1, 1),
        random_seed=seed,
    )
    seconds = time.perf_counter() - t0
    best = ae.best_result()
    summary = ae.summarise()
    log(f"AutoEmulate on {len(y)} rows: {seconds:.0f} s; best {best.model_name}")
    log(summary.to_string())
    emulator = best.model
    inner = getattr(emulator, "model", emulator)
    if hasattr(inner, "posterior_predictive"):
        # a GP predicts the latent function by default: the noise joins the std here
        inner.posterior_predictive = True

    def predict(X_new):
        out = emulator.predict(torch.as_tensor(X_new, dtype=torch.float32))
        if hasattr(out, "mean") and hasattr(out, "variance"):
            mean = out.mean.detach().numpy().reshape(-1).astype(float)
            var = out.variance.detach().numpy().reshape(-1).astype(float)
            return mean, np.sqrt(np.maximum(var, 1e-300))
        mean = torch.as_tensor(out).detach().numpy().reshape(-1).astype(float)
        return mean, np.full(len(mean), np.nan)

    info = {"model": best.model_name, "summary": summary, "seconds": seconds}
    return predict, info


def run(
    repeat_dir, cap: int | None = None, log=print, fit=fit_autoemulate, cache=None
) -> pd.DataFrame:
    """The comparison of :func:`comparison` for one result folder (one or two AutoEmulate fits).

    ``cache``: a Parquet file of AutoEmulate's test predictions (with ``n_train``,
    ``chosen`` and ``fit_seconds`` columns). Where it exists and holds a fit of each
    size, those predictions are scored and nothing is refitted; otherwise the fits
    run and it is written. The pipeline's predictions are read after the fits, so a
    study that finished meanwhile is compared whole.
    """
    data = repeat_inputs(repeat_dir)
    sizes = [data["train_subsample"]]
    if cap is not None:
        sizes.append(min(cap, len(data["y_train"])))
    sizes = [len(training_rows(len(data["y_train"]), s, data["seed"])) for s in sizes]
    ours = _cached(cache, sizes)
    if ours is None:
        frames = []
        for size in dict.fromkeys(sizes):
            rows = training_rows(len(data["y_train"]), size, data["seed"])
            predict, info = fit(data["X_train"][rows], data["y_train"][rows], data["seed"], log)
            mean, std = predict(data["X_test"])
            label = f"{ENTRY}_{len(rows)}"
            frame = predictions_frame(label, data["test"], data["target"], mean, std)
            frames.append(
                frame.assign(n_train=len(rows), chosen=info["model"], fit_seconds=info["seconds"])
            )
        ours = pd.concat(frames, ignore_index=True)
        if cache:
            write_parquet(ours, cache)
    methods = repeat_inputs(repeat_dir)["methods"]
    n_train = {m: data["train_subsample"] or len(data["y_train"]) for m in methods}
    n_train[PEER] = n_train[methods[0]]
    no_std = []
    for label, block in ours.groupby("model", sort=False):
        n_train[label] = int(block["n_train"].iloc[0])
        if not np.isfinite(block["std"]).all():
            no_std.append(label)
    # a placeholder std where an emulator gave none: its NLPD and coverage are blanked below
    scored = ours.assign(std=ours["std"].where(~ours["model"].isin(no_std), 1.0))
    columns = ["model", "run_id", "step", "y", "mean", "std"]
    predictions = pd.concat(
        [pipeline_predictions(repeat_dir, methods), scored[columns]], ignore_index=True
    )
    table = comparison(predictions, n_train, ENTRY)
    for label, block in ours.groupby("model", sort=False):
        table.loc[table["entry"] == label, "chosen"] = block["chosen"].iloc[0]
        table.loc[table["entry"] == label, "fit_seconds"] = float(block["fit_seconds"].iloc[0])
    blank = table["entry"].isin(no_std) | table["reference"].isin(no_std)
    for metric in ("nlpd", "coverage95"):
        table.loc[blank, [metric, f"{metric}_low", f"{metric}_high"]] = np.nan
    table.insert(0, "repeat_dir", str(repeat_dir))
    return table


def _cached(path, sizes):
    """The cached AutoEmulate predictions when they hold a fit of every size, else None."""
    if not path or not os.path.exists(path):
        return None
    frame = pd.read_parquet(path)
    return frame if set(sizes) <= set(frame["n_train"]) else None


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m bench.autoemulate", description=__doc__)
    parser.add_argument("repeat_dirs", nargs="+", metavar="REPEAT_DIR")
    parser.add_argument(
        "--cap",
        type=int,
        help="also fit AutoEmulate on this many seeded training rows (every row if fewer)",
    )
    parser.add_argument("--out", help="CSV of the comparison rows")
    parser.add_argument(
        "--cache",
        nargs="+",
        metavar="PARQUET",
        help="one file per REPEAT_DIR for AutoEmulate's test predictions: read where it "
        "holds every fit (nothing refitted), written otherwise",
    )
    args = parser.parse_args(argv)
    caches = args.cache or [None] * len(args.repeat_dirs)
    if len(caches) != len(args.repeat_dirs):
        parser.error("--cache needs one file per REPEAT_DIR")
    tables = []
    for repeat_dir, cache in zip(args.repeat_dirs, caches, strict=True):
        table = run(repeat_dir, args.cap, cache=cache)
        print(f"\n== {repeat_dir}: {table.attrs.get('n_test_runs', '?')} test runs ==")
        print(report(table))
        tables.append(table)
    if args.out:
        pd.concat(tables, ignore_index=True).to_csv(args.out, index=False)


if __name__ == "__main__":
    main()
