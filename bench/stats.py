"""Column statistics of simulated runs beside the thesis's Tables 3.1 and 3.2.

``python -m bench.stats --runs 200 --fidelity both --seed 1``
prints, per fidelity, mean / std / min / max of the 18 kinematic columns of
the simulated runs next to the thesis's published values.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
import pandas as pd

from bench._simulated import add_simulation_arguments, simulated_batches
from wheelgp.contract import KINEMATIC_COLUMNS
from wheelgp.io import markdown_table

STATISTICS = ("mean", "std", "min", "max")

#: The thesis's published numbers (mean, std, min, max), Table 3.1: TerRA data.
THESIS_TABLE_3_1 = {
    "force_x": (-1.68, 8.52, -31.79, 29.77),
    "force_y": (0.42, 5.75, -61.60, 40.58),
    "force_z": (38.64, 9.48, 0.0, 99.43),
    "torque_x": (0.05, 0.72, -7.70, 3.97),
    "torque_y": (0.21, 1.06, -3.72, 3.97),
    "torque_z": (-0.0, 0.0, -0.0, 0.0),
    "coordinate_x": (-0.00, 0.02, -0.06, 0.05),
    "coordinate_y": (0.0, 0.0, -0.0, -0.0),
    "coordinate_z": (0.12, 0.0, 0.11, 0.14),
    "velocity_x": (0.11, 0.08, -0.07, 0.31),
    "velocity_y": (0.0, 0.0, 0.0, 0.0),
    "velocity_z": (0.0, 0.01, -0.04, 0.05),
    "angular_velocity_x": (0.0, 0.0, 0.0, 0.0),
    "angular_velocity_y": (0.98, 0.67, 0.0, 2.0),
    "angular_velocity_z": (0.0, 0.0, 0.0, 0.0),
    "gravity_x": (0.00, 0.14, -0.42, 0.47),
    "gravity_y": (0.0, 0.0, 0.0, 0.0),
    "gravity_z": (-0.99, 0.01, -1.0, -0.88),
}

#: The thesis's published numbers (mean, std, min, max), Table 3.2: SCM data.
#: (coordinate_z std is printed as 0.1 there, likely 0.01.)
THESIS_TABLE_3_2 = {
    "force_x": (0.16, 6.84, -38.60, 39.07),
    "force_y": (0.68, 0.33, -5.07, 14.05),
    "force_z": (38.78, 13.96, -0.21, 120.09),
    "torque_x": (0.08, 0.14, -0.96, 1.56),
    "torque_y": (-1.11, 1.00, -5.64, 4.03),
    "torque_z": (0.02, 0.02, -0.48, 0.39),
    "coordinate_x": (-0.00, 0.02, -0.06, 0.04),
    "coordinate_y": (0.0, 0.0, -0.0, -0.0),
    "coordinate_z": (0.10, 0.1, 0.07, 0.14),
    "velocity_x": (0.11, 0.08, -0.08, 0.33),
    "velocity_y": (0.0, 0.0, -0.1, 0.04),
    "velocity_z": (0.0, 0.02, -0.24, 0.09),
    "angular_velocity_x": (0.0, 0.0, 0.0, 0.0),
    "angular_velocity_y": (0.98, 0.67, 0.0, 2.0),
    "angular_velocity_z": (0.0, 0.0, 0.0, 0.0),
    "gravity_x": (-0.00, 0.16, -0.47, 0.47),
    "gravity_y": (0.0, 0.0, 0.0, 0.0),
    "gravity_z": (-0.99, 0.02, -1.0, -0.88),
}

THESIS_TABLES = {"terra": THESIS_TABLE_3_1, "scm": THESIS_TABLE_3_2}


def column_statistics(kinematics: np.ndarray) -> pd.DataFrame:
    """mean / std / min / max of each kinematic column over all rows of all runs.

    ``kinematics``: ``(n_runs, n_steps, 18)`` -> DataFrame indexed by column.
    """
    rows = kinematics.reshape(-1, len(KINEMATIC_COLUMNS))
    return pd.DataFrame(
        {
            "mean": rows.mean(axis=0),
            "std": rows.std(axis=0),
            "min": rows.min(axis=0),
            "max": rows.max(axis=0),
        },
        index=list(KINEMATIC_COLUMNS),
    )


def comparison_table(stats: pd.DataFrame, fidelity: str) -> pd.DataFrame:
    """Simulated and thesis statistics side by side, one row per column."""
    thesis = pd.DataFrame.from_dict(THESIS_TABLES[fidelity], orient="index", columns=STATISTICS)
    out = pd.DataFrame({"column": stats.index})
    for stat in STATISTICS:
        out[f"sim {stat}"] = stats[stat].to_numpy()
        out[f"thesis {stat}"] = thesis.loc[stats.index, stat].to_numpy()
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.stats", description=__doc__)
    add_simulation_arguments(parser)
    args = parser.parse_args(argv)
    for fidelity, result, seconds in simulated_batches(args):
        table = comparison_table(column_statistics(result.kinematics), fidelity)
        thesis = "Table 3.1 (TerRA)" if fidelity == "terra" else "Table 3.2 (SCM)"
        print(
            f"\n## {fidelity}: {args.runs} runs, seed {args.seed}, soil {args.soil_mode} "
            f"({seconds:.1f} s) vs thesis {thesis}\n"
        )
        print(markdown_table(table, ".3g"))
        rows = result.kinematics.reshape(-1, len(KINEMATIC_COLUMNS))
        fx = rows[:, KINEMATIC_COLUMNS.index("force_x")]
        ty = rows[:, KINEMATIC_COLUMNS.index("torque_y")]
        print(f"corr(force_x, torque_y) = {np.corrcoef(fx, ty)[0, 1]:.3f}")
        for q in (0.001, 0.01, 0.99, 0.999):
            print(f"force_x quantile {q}: {np.quantile(fx, q):.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
