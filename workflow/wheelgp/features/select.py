"""Feature filtering (thesis section 3.4): near-zero variance, target leakage, correlation.

The chosen feature list is an output together with the reason each column
went, so a reader can check the choice. The thesis dropped the torques
because TerRA reports torque_y = -r * force_x exactly (the target leaks:
the printed RMSE of ~1e-5 in Tables 3.3-3.8 is that leak), and the other
two forces because a real rover does not observe them as inputs.

The pipeline passes the training split only (every statistic and threshold
below comes from the table given), so validation and test runs make no choice.
"""

from __future__ import annotations

from dataclasses import dataclass

import pandas as pd

from wheelgp.contract import RUN_ID, STEP
from wheelgp.errors import WheelgpError


class FeatureError(WheelgpError):
    """No usable feature, or a features key naming a column the data lacks."""


@dataclass
class FeatureSelection:
    features: list[str]
    target: str
    reasons: pd.DataFrame  # column, std, kept, reason

    def to_json(self) -> dict:
        return {"features": list(self.features), "target": self.target}


def select_features(
    table: pd.DataFrame,
    target: str,
    near_zero_std: float = 0.005,
    leak_columns: list[str] | tuple[str, ...] = (),
    include: list[str] | None = None,
    exclude: list[str] | tuple[str, ...] = (),
    max_abs_correlation: float | None = None,
    where: str = "",
) -> FeatureSelection:
    """Choose the model inputs for ``target``.

    Order of the rules, each recorded as the reason: the target itself;
    ``include`` (if given, only those columns are candidates); ``exclude``;
    leak columns; standard deviation <= ``near_zero_std`` (the thesis dropped
    columns whose std rounds to 0.00, i.e. std < 0.005); then, if
    ``max_abs_correlation`` is set, the later column of any pair of kept
    features correlated above it. ``where`` (the dataset's config key) is
    named in errors.
    """
    at = f" {where}:" if where else ""
    columns = [c for c in table.columns if c not in (RUN_ID, STEP)]
    if target not in columns:
        raise FeatureError(f"features:{at} target column {target!r} is not in the table")
    for key, names in (("include", include or []), ("exclude", exclude)):
        unknown = [c for c in names if c not in columns]
        if unknown:
            raise FeatureError(f"features:{at} features.{key} names {unknown[0]!r}, not a column")
    std = table[columns].std(ddof=1)
    reasons, kept = {}, []
    for column in columns:
        if column == target:
            reasons[column] = "target"
        elif include is not None and column not in include:
            reasons[column] = "not in features.include"
        elif column in exclude:
            reasons[column] = "in features.exclude"
        elif column in leak_columns:
            reasons[column] = "leaks the target (an output of the wheel, features.leak_columns)"
        elif not std[column] > near_zero_std:
            reasons[column] = f"near-zero variance (std {std[column]:.3g} <= {near_zero_std:g})"
        else:
            kept.append(column)
            reasons[column] = "selected"
    if max_abs_correlation is not None and len(kept) > 1:
        corr = table[kept].corr().abs()
        for column in list(kept):
            earlier = kept[: kept.index(column)]
            partners = [c for c in earlier if corr.loc[c, column] > max_abs_correlation]
            if partners:
                kept.remove(column)
                reasons[column] = (
                    f"|correlation| {corr.loc[partners[0], column]:.3f} with {partners[0]}"
                    f" > {max_abs_correlation:g}"
                )
    if not kept:
        raise FeatureError(
            f"features:{at} no column survives the filters; relax features.near_zero_std"
        )
    frame = pd.DataFrame(
        {
            "column": columns,
            "std": [float(std[c]) for c in columns],
            "kept": [c in kept for c in columns],
            "reason": [reasons[c] for c in columns],
        }
    )
    return FeatureSelection(kept, target, frame)


def correlation_matrix(table: pd.DataFrame, columns: list[str]) -> pd.DataFrame:
    """Pearson correlation of ``columns`` (constant columns give NaN rows, kept as such)."""
    corr = table[columns].corr()
    corr.index.name = "column"
    return corr.reset_index()
