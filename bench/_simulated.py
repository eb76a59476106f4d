"""What the simulator report commands share: their options and the simulated batches."""

from __future__ import annotations

import argparse
import time
from collections.abc import Iterator

from wheelgp.simulate.dataset import FIDELITIES, simulate_runs
from wheelgp.simulate.scenario import SOIL_MODES


def add_simulation_arguments(parser: argparse.ArgumentParser) -> None:
    """``--fidelity --runs --seed --soil-mode --workers``."""
    parser.add_argument("--fidelity", choices=[*FIDELITIES, "both"], default="both")
    parser.add_argument("--runs", type=int, default=200)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--soil-mode", choices=SOIL_MODES, default="narrow")
    parser.add_argument("--workers", type=int, default=2)


def simulated_batches(args: argparse.Namespace) -> Iterator[tuple[str, object, float]]:
    """``(fidelity, runs without height maps, seconds)`` for each requested fidelity."""
    fidelities = FIDELITIES if args.fidelity == "both" else (args.fidelity,)
    for fidelity in fidelities:
        start = time.perf_counter()
        result = simulate_runs(
            fidelity=fidelity,
            n_runs=args.runs,
            seed=args.seed,
            soil_mode=args.soil_mode,
            height_maps=False,
            workers=args.workers,
        )
        yield fidelity, result, time.perf_counter() - start
