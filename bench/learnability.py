"""Is the simulated force_x learnable from the thesis's features, but not trivially?

``python -m bench.learnability [--fidelity both] [--runs 200]``
simulates runs, splits them 70/30 by run, and prints the test R^2 and RMSE of

* the quasi-static baseline ``force_x = -M g gravity_x`` (slope load only),
* a linear regression,
* ``HistGradientBoostingRegressor`` on all training rows,
* a Gaussian process ``C * RBF(ARD) + White`` on 1500 training rows,

with the inputs coordinate_x, coordinate_z, velocity_x, velocity_z,
angular_velocity_y, gravity_x, gravity_z (standardised).
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings

import numpy as np

from bench._simulated import add_simulation_arguments, simulated_batches
from wheelgp.contract import KINEMATIC_COLUMNS
from wheelgp.simulate.scenario import TESTBED

FEATURES = (
    "coordinate_x",
    "coordinate_z",
    "velocity_x",
    "velocity_z",
    "angular_velocity_y",
    "gravity_x",
    "gravity_z",
)


def _scores(y, pred) -> tuple[float, float]:
    from sklearn.metrics import r2_score

    from wheelgp.evaluate.metrics import rmse

    return r2_score(y, pred), rmse(y, pred)


def evaluate(
    kinematics: np.ndarray, *, seed: int = 0, gp_rows: int = 1500, gp: bool = True
) -> dict[str, tuple[float, float]]:
    """Test-set (R^2, RMSE) per model for ``kinematics`` ``(n_runs, n_steps, 18)``."""
    from sklearn.ensemble import HistGradientBoostingRegressor
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel
    from sklearn.linear_model import LinearRegression
    from sklearn.preprocessing import StandardScaler
    from threadpoolctl import threadpool_limits

    rng = np.random.default_rng(seed)
    n_runs = kinematics.shape[0]
    order = rng.permutation(n_runs)
    n_train = int(round(0.7 * n_runs))
    cols = [KINEMATIC_COLUMNS.index(c) for c in FEATURES]
    target = KINEMATIC_COLUMNS.index("force_x")

    def rows(ids):
        block = kinematics[ids].reshape(-1, len(KINEMATIC_COLUMNS))
        return block[:, cols], block[:, target]

    x_train, y_train = rows(order[:n_train])
    x_test, y_test = rows(order[n_train:])
    scaler = StandardScaler().fit(x_train)
    xs_train, xs_test = scaler.transform(x_train), scaler.transform(x_test)

    gx = FEATURES.index("gravity_x")
    out = {
        "baseline -M g gravity_x": _scores(y_test, -TESTBED.mass * TESTBED.gravity * x_test[:, gx])
    }
    out["linear"] = _scores(y_test, LinearRegression().fit(xs_train, y_train).predict(xs_test))
    # One OpenMP thread: on a shared 2-core machine HGB's spinning threads made
    # a 0.1 s fit take 25 s.
    with threadpool_limits(limits=1):
        hgb = HistGradientBoostingRegressor(random_state=seed).fit(xs_train, y_train)
        out["hist gradient boosting"] = _scores(y_test, hgb.predict(xs_test))
    if gp:
        pick = rng.choice(len(y_train), size=min(gp_rows, len(y_train)), replace=False)
        kernel = ConstantKernel() * RBF(length_scale=np.ones(len(FEATURES))) + WhiteKernel()
        model = GaussianProcessRegressor(kernel, normalize_y=True, random_state=seed)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            model.fit(xs_train[pick], y_train[pick])
        out[f"GP C*RBF-ARD+White ({len(pick)} rows)"] = _scores(y_test, model.predict(xs_test))
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.learnability", description=__doc__)
    add_simulation_arguments(parser)
    parser.add_argument("--gp-rows", type=int, default=1500)
    parser.add_argument("--no-gp", action="store_true")
    args = parser.parse_args(argv)
    for fidelity, result, _ in simulated_batches(args):
        std = result.kinematics[..., KINEMATIC_COLUMNS.index("force_x")].std()
        print(
            f"\n{fidelity}: {args.runs} runs, seed {args.seed}, soil {args.soil_mode}, "
            f"split 70/30 by run; force_x std {std:.2f} N"
        )
        start = time.perf_counter()
        scores = evaluate(
            result.kinematics, seed=args.seed, gp_rows=args.gp_rows, gp=not args.no_gp
        )
        for name, (r2, rmse) in scores.items():
            print(f"  {name:40s} R2 {r2:6.3f}  RMSE {rmse:6.2f} N")
        print(f"  ({time.perf_counter() - start:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
