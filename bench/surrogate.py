"""Benchmark of a surrogate folder on one core: batch and online speed, load time, size.

    python -m bench.surrogate results/default/scm/surrogate [--rows 200000] [--steps 2000]

Prints: which exponential function the kernel uses (``torch.exp`` where PyTorch
is installed, else numpy's), load time, file size, batch throughput (steps/s) of ``predict`` on raw
rows with and without the standard deviation (whole chain: derive, features,
PCA, transform, GP), the same for the GP alone on model inputs, the online
step latency (median, p99), the arithmetic bound of the standard deviation on
this core (the variance's m^2-flop triangular product and the kernel's m
exponentials a row) and the simulator's own CPU seconds per run from the
study's cost records (copied into the surrogate's provenance from
``results/<study>/<dataset>/simulate/cost.json``) with the per-step speed-up. The rows
are synthetic runs drawn inside the training domain (uniform between the
training quantiles of each raw input), so no study data are needed.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import pandas as pd
from threadpoolctl import threadpool_limits


def synthetic_runs(surrogate, n_rows: int, steps: int = 151, seed: int = 0) -> pd.DataFrame:
    """Runs of ``steps`` rows with every raw input drawn around the training median."""
    rng = np.random.default_rng(seed)
    n_runs = max(1, n_rows // steps)
    frame = {"run_id": np.repeat([f"r{i}" for i in range(n_runs)], steps)}
    t = np.tile(np.arange(steps), n_runs)
    for column in surrogate.raw_columns:
        base = rng.normal(size=n_runs).repeat(steps)
        frame[column] = 0.1 * base + 0.01 * np.sin(t / 20.0 + base)
    domain = dict(zip(surrogate.domain_columns, range(len(surrogate.domain_columns)), strict=True))
    quantiles = np.asarray(surrogate.meta["domain"]["quantiles"])
    for column, i in domain.items():
        if column in surrogate.raw_columns:
            lo, hi = quantiles[1, i], quantiles[5, i]
            frame[column] = lo + (hi - lo) * (0.5 + 0.4 * np.tanh(frame[column] * 5))
    return pd.DataFrame(frame)


def timed(function, repeats: int = 3) -> float:
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - start)
    return best


def variance_bound(post, rows: int = 2048):
    """``(flops, seconds, exp_seconds)`` per row of the two costs every row with the
    std pays: the variance factor's triangular product (m^2 flops) and one
    exponential per stored input; None without a factor."""
    from wheelgp.surrogate.fast import exp_in_place, factor_variance

    if post.factor is None:
        return None
    m = post.inputs.shape[0]
    rng = np.random.default_rng(0)
    K = rng.random((rows, m))
    work = np.empty_like(K)
    # both overwrite their block: each timing refills it, and the refill is taken off
    copy = timed(lambda: np.copyto(work, K), 5)
    product = timed(lambda: factor_variance(np.copyto(work, K) or work, *post.factor), 5)
    negative = -K
    exponential = timed(lambda: exp_in_place(np.copyto(work, negative) or work), 5)
    return m * m, max(product - copy, 0.0) / rows, max(exponential - copy, 0.0) / rows


def main(argv=None) -> None:
    from wheelgp.surrogate import Surrogate
    from wheelgp.surrogate.fast import _torch

    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("surrogate", help="surrogate folder")
    parser.add_argument("--rows", type=int, default=200_000, help="rows of the batch runs")
    parser.add_argument("--steps", type=int, default=3000, help="online steps timed")
    args = parser.parse_args(argv)
    folder = Path(args.surrogate)
    torch = _torch()
    if torch is not None:  # its own thread pool, beside the BLAS and OpenMP ones
        torch.set_num_threads(1)
    exponentials = f"torch {torch.__version__}" if torch is not None else "numpy"
    with threadpool_limits(1):
        start = time.perf_counter()
        surrogate = Surrogate.load(folder)
        load = time.perf_counter() - start
        size = sum(p.stat().st_size for p in folder.iterdir() if p.is_file())
        runs = synthetic_runs(surrogate, args.rows)
        n = len(runs)
        with_std = timed(lambda: surrogate.predict(runs))
        without = timed(lambda: surrogate.predict(runs, return_std=False))
        X = surrogate.model_matrix(surrogate.derived_frame(runs))
        gp_std = timed(lambda: surrogate.posterior.predict(X))
        gp_mean = timed(lambda: surrogate.posterior.predict(X, return_std=False))
        bound = variance_bound(surrogate.posterior)
        stepper = surrogate.online()
        states = runs[surrogate.raw_columns].to_numpy()[: args.steps]
        latencies = np.empty(len(states))
        for i, state in enumerate(states):
            if i % 151 == 0:
                stepper.reset()
            begin = time.perf_counter()
            stepper.step(state)
            latencies[i] = time.perf_counter() - begin
    post = surrogate.posterior
    print(f"surrogate {folder}: {surrogate.describe()}")
    rows = "inducing inputs" if post.kind == "sparse" else "training rows"
    print(f"  model: {post.kind} GP, {post.inputs.shape[0]} {rows}, {post.n_features} inputs")
    print(f"  exponentials        {exponentials} (wheelgp.surrogate.fast.exp_in_place)")
    print(f"  load time           {1000 * load:8.1f} ms")
    print(f"  file size           {size / 1e6:8.2f} MB")
    print(
        f"  batch, raw rows     {n / with_std:10.3g} steps/s with std,"
        f" {n / without:10.3g} without ({n} rows)"
    )
    print(f"  batch, GP alone     {n / gp_std:10.3g} steps/s with std, {n / gp_mean:10.3g} without")
    median, p99 = np.median(latencies), np.quantile(latencies, 0.99)
    print(
        f"  online step         {1e6 * median:8.1f} us median, {1e6 * p99:8.1f} us p99"
        f" ({len(states)} steps)"
    )
    if bound is not None:
        flops, per_row, exp_per_row = bound
        print(
            f"  bound (std)         {flops} flops/row in the variance's triangular product:"
            f" {1e6 * per_row:.2f} us/row here ({flops / per_row / 1e9:.3g} GFLOP/s),"
            f" + {1e6 * exp_per_row:.2f} us/row for the kernel's exponentials"
            f" -> at most {1 / (per_row + exp_per_row):.3g} steps/s with std"
        )
    prov = surrogate.meta["provenance"]
    cost = prov.get("simulator_seconds_per_run")
    if cost:
        steps = prov.get("simulator_steps_per_run") or 151
        per_step = cost / steps
        print(
            f"  simulator           {cost:8.3g} CPU s per run ({steps} steps:"
            f" {1e6 * per_step:.3g} us per step); speed-up per step:"
            f" {per_step / (with_std / n):.3g}x batch,"
            f" {per_step / median:.3g}x online"
        )
    else:
        print("  simulator           no cost records (not a simulated dataset)")


if __name__ == "__main__":
    main()
