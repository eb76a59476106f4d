"""GPyTorch's stochastic variational GP beside the pipeline's models: ``python -m bench.svgp``.

::

    python -m bench.svgp results/<study>/<dataset>/repeat_<r> [...] [--inducing 512]
        [--steps 3000] [--batch 1024] [--lr 0.01] [--rows N] [--out rows.csv]

The scalable-GP peer of the thesis-scale comparison. For each finished result folder
it fits an SVGP (Hensman, Fusi and Lawrence 2013; GPyTorch's ``ApproximateGP`` with a
whitened ``VariationalStrategy``, learned inducing inputs and a full-covariance
Cholesky variational distribution) with the pipeline's peer kernel, a scaled SE with
one length scale per input and a constant mean, under a Gaussian likelihood. It sees
the inputs and every training row the pipeline's models see (``features/features.json``,
``split/train.parquet``; ``--rows N``: N seeded rows), inputs and target standardised
on those rows; the inducing inputs start at seeded training rows. Adam maximises the
minibatch ELBO for ``--steps`` steps (minibatches drawn by seeded passes over the
rows, whatever their number). The model then predicts every
test row, its std including the likelihood noise as the pipeline's GPs' does, and is
scored against every method's final model, the SE-ARD peer and tuned HGB from the
pipeline's own test predictions, with the pipeline's paired by-run intervals
(:mod:`bench.compare`). The negative ELBO per row over each tenth of the steps is
printed, so a run whose optimiser had not settled is visible.

torch and GPyTorch are benchmark-only requirements (``bench/requirements.txt``): only
:func:`fit_svgp` imports them. It runs on ``--threads`` CPU threads (default 1).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pandas as pd

from bench.compare import (
    comparison,
    pipeline_predictions,
    pipeline_rows,
    repeat_inputs,
    report,
    training_rows,
)
from wheelgp.evaluate.intervals import predictions_frame

#: Label of the SVGP entry: ``svgp_<inducing>``.
ENTRY = "svgp"
#: The pipeline's peers scored beside every method's final model.
PEERS = ("se_ard", "hgb")
#: Rows per prediction block.
CHUNK = 4096


def _standardise(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    centre = values.mean(axis=0)
    scale = values.std(axis=0)
    return centre, np.where(scale > 0, scale, 1.0)


def fit_svgp(X, y, inducing=512, steps=3000, batch=1024, lr=0.01, seed=0, log=print):
    """An SVGP on ``(X, y)`` (see the module): returns ``(predict, info)``.

    ``predict(X_new) -> (mean, std)`` in the target's units, the std with the
    likelihood noise; ``info``: ``seconds`` of the fit, the final ``neg_elbo`` per
    row and the standardised likelihood ``noise``.
    """
    import gpytorch
    import torch

    torch.manual_seed(seed)
    x_centre, x_scale = _standardise(X)
    y_centre, y_scale = _standardise(y)
    X_t = torch.as_tensor((X - x_centre) / x_scale, dtype=torch.float32)
    y_t = torch.as_tensor((y - y_centre) / y_scale, dtype=torch.float32)
    start_rows = np.random.default_rng(seed).choice(len(y), min(inducing, len(y)), replace=False)

    class SVGP(gpytorch.models.ApproximateGP):
        def __init__(self, Z):
            distribution = gpytorch.variational.CholeskyVariationalDistribution(len(Z))
            strategy = gpytorch.variational.VariationalStrategy(
                self, Z, distribution, learn_inducing_locations=True
            )
            super().__init__(strategy)
            self.mean_module = gpytorch.means.ConstantMean()
            self.covar_module = gpytorch.kernels.ScaleKernel(
                gpytorch.kernels.RBFKernel(ard_num_dims=Z.shape[1])
            )

        def forward(self, x):
            return gpytorch.distributions.MultivariateNormal(
                self.mean_module(x), self.covar_module(x)
            )

    model = SVGP(X_t[start_rows].clone())
    likelihood = gpytorch.likelihoods.GaussianLikelihood()
    model.train()
    likelihood.train()
    optimizer = torch.optim.Adam([*model.parameters(), *likelihood.parameters()], lr=lr)
    elbo = gpytorch.mlls.VariationalELBO(likelihood, model, num_data=len(y))
    generator = torch.Generator().manual_seed(seed)
    t0 = time.perf_counter()
    losses = []
    report_every = max(steps // 10, 1)
    while len(losses) < steps:
        for rows in torch.randperm(len(y), generator=generator).split(batch):
            optimizer.zero_grad()
            loss = -elbo(model(X_t[rows]), y_t[rows])
            loss.backward()
            optimizer.step()
            losses.append(float(loss.detach()))
            if len(losses) % report_every == 0 or len(losses) == steps:
                recent = np.mean(losses[-report_every:])
                log(f"  step {len(losses)}/{steps}: -ELBO per row {recent:.4f}")
            if len(losses) == steps:
                break
    seconds = time.perf_counter() - t0
    model.eval()
    likelihood.eval()

    def predict(X_new):
        X_new = torch.as_tensor((X_new - x_centre) / x_scale, dtype=torch.float32)
        means, stds = [], []
        with torch.no_grad():
            for block in X_new.split(CHUNK):
                out = likelihood(model(block))
                means.append(out.mean.numpy())
                stds.append(out.variance.clamp_min(0).sqrt().numpy())
        mean = np.concatenate(means).astype(float) * y_scale + y_centre
        return mean, np.concatenate(stds).astype(float) * y_scale

    info = {
        "seconds": seconds,
        "neg_elbo": float(np.mean(losses[-report_every:])),
        "noise": float(likelihood.noise.detach()),
    }
    return predict, info


def run(repeat_dir, rows=None, log=print, fit=fit_svgp, inducing=512, **options) -> pd.DataFrame:
    """The comparison of :func:`bench.compare.comparison` for one result folder.

    ``rows``: the seeded training rows of the fit (None: every row); ``inducing`` and
    ``options`` go to ``fit`` (``steps``, ``batch``, ``lr``).
    """
    data = repeat_inputs(repeat_dir)
    chosen = training_rows(len(data["y_train"]), rows, data["seed"])
    predict, info = fit(
        data["X_train"][chosen],
        data["y_train"][chosen],
        inducing=inducing,
        seed=data["seed"],
        log=log,
        **options,
    )
    mean, std = predict(data["X_test"])
    label = f"{ENTRY}_{inducing}"
    ours = predictions_frame(label, data["test"], data["target"], mean, std)
    columns = ["model", "run_id", "step", "y", "mean", "std"]
    methods = data["methods"]
    predictions = pd.concat(
        [pipeline_predictions(repeat_dir, methods, PEERS), ours[columns]], ignore_index=True
    )
    n_train = {**pipeline_rows(repeat_dir, methods, PEERS), label: len(chosen)}
    table = comparison(predictions, n_train, ENTRY)
    mine = table["entry"] == label
    table.loc[mine, "fit_seconds"] = info["seconds"]
    table.loc[mine, "neg_elbo"] = info["neg_elbo"]
    table.loc[mine, "noise"] = info["noise"]
    table.insert(0, "repeat_dir", str(repeat_dir))
    return table


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m bench.svgp", description=__doc__)
    parser.add_argument("repeat_dirs", nargs="+", metavar="REPEAT_DIR")
    parser.add_argument("--inducing", type=int, default=512, help="inducing inputs")
    parser.add_argument("--steps", type=int, default=3000, help="Adam steps")
    parser.add_argument("--batch", type=int, default=1024, help="rows per Adam step")
    parser.add_argument("--lr", type=float, default=0.01, help="Adam's step size")
    parser.add_argument("--rows", type=int, help="seeded training rows (default: every row)")
    parser.add_argument("--threads", type=int, default=1, help="torch's CPU threads")
    parser.add_argument("--out", help="CSV of the comparison rows")
    args = parser.parse_args(argv)
    import torch

    torch.set_num_threads(args.threads)
    options = {"inducing": args.inducing, "steps": args.steps, "batch": args.batch}
    tables = []
    for repeat_dir in args.repeat_dirs:
        print(f"\n== {repeat_dir}: SVGP, {args.inducing} inducing inputs ==")
        table = run(repeat_dir, args.rows, lr=args.lr, **options)
        mine = table[table["entry"].str.startswith(ENTRY)].iloc[0]
        print(
            f"fit {mine['fit_seconds']:.0f} s, -ELBO per row {mine['neg_elbo']:.4f},"
            f" standardised noise {mine['noise']:.3g};"
            f" {table.attrs.get('n_test_runs', '?')} test runs"
        )
        print(report(table))
        tables.append(table)
    if args.out:
        pd.concat(tables, ignore_index=True).to_csv(args.out, index=False)


if __name__ == "__main__":
    main()
