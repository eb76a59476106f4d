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

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from wheelgp.contract import RUN_ID, STEP
from wheelgp.errors import WheelgpError
from wheelgp.evaluate.compare import paired_evidence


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


#: Folds (whole training runs) of :func:`choose_alternatives`' cross-validation.
ALTERNATIVE_FOLDS = 3
#: Boosting iterations of its trees (a fixed, modest model: it ranks inputs, it is not tuned).
ALTERNATIVE_TREE_ITERATIONS = 200


def choose_alternatives(
    table: pd.DataFrame,
    selection: FeatureSelection,
    groups: Mapping[str, Sequence[str]],
    z: float = 2.0,
    random_state: int = 0,
) -> FeatureSelection:
    """Keep one column of each group of alternatives, chosen on the training runs by run-wise CV.

    Every group (e.g. relaxed slips of several relaxation lengths, reference
    first) is scored by out-of-fold predictions of gradient-boosted trees on
    the other kept features plus one member, with whole runs as folds
    (``ALTERNATIVE_FOLDS``, so no run is predicted from its own rows). The
    reference stays unless a member's per-run mean squared error is lower by
    more than ``z`` standard errors of the paired per-run difference; among
    such members the lowest CV error wins. Every member's CV RMSE and its
    difference from the reference are written into ``reasons``. ``table`` is
    the training split (``run_id`` gives the folds).
    """
    from sklearn.model_selection import GroupKFold

    from wheelgp.evaluate.peers import hgb_regressor

    kept = list(selection.features)
    reasons = selection.reasons.set_index("column")
    runs = table[RUN_ID].astype(str).to_numpy()
    folds = min(ALTERNATIVE_FOLDS, len(np.unique(runs)))
    y = table[selection.target].to_numpy(dtype=float)
    for group, members in groups.items():
        present = [c for c in members if c in kept]
        if len(present) < 2 or folds < 2:
            continue
        others = [c for c in kept if c not in present]
        per_run = {}
        for column in present:
            X = table[[*others, column]].to_numpy(dtype=float)
            predicted = np.empty_like(y)
            for train, held in GroupKFold(folds).split(X, groups=runs):
                model = hgb_regressor(
                    ALTERNATIVE_TREE_ITERATIONS, random_state, early_stopping=False
                )
                predicted[held] = model.fit(X[train], y[train]).predict(X[held])
            per_run[column] = pd.Series((y - predicted) ** 2).groupby(runs).mean()
        reference = present[0]
        winner, scores = reference, {}
        for column in present:
            mean, se, _ = paired_evidence((per_run[column] - per_run[reference]).to_numpy())
            scores[column] = (float(np.sqrt(per_run[column].mean())), mean, se)
            better = column != reference and mean + z * se < 0
            if better and per_run[column].mean() < per_run[winner].mean():
                winner = column
        for column in present:
            cv, diff, se = scores[column]
            detail = (
                f"run-wise {folds}-fold CV RMSE {cv:.4g}; MSE minus the reference's"
                f" {diff:+.4g} (standard error {se:.3g})"
            )
            if column == winner:
                role = "the reference" if column == reference else "significantly better"
                reasons.loc[column, "reason"] = f"selected ({group} alternative, {role}; {detail})"
            else:
                kept.remove(column)
                reasons.loc[column, "kept"] = False
                reasons.loc[column, "reason"] = f"{group} alternative, {winner} kept ({detail})"
    return FeatureSelection(kept, selection.target, reasons.reset_index())


def correlation_matrix(table: pd.DataFrame, columns: list[str]) -> pd.DataFrame:
    """Pearson correlation of ``columns`` (constant columns give NaN rows, kept as such)."""
    corr = table[columns].corr()
    corr.index.name = "column"
    return corr.reset_index()
