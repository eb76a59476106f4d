"""Choosing among fitted candidates by an information criterion."""

from __future__ import annotations

import math

import numpy as np


def criterion_value(row: dict, criterion: str) -> float:
    """The row's criterion, +inf for a failed fit (so any working candidate beats it)."""
    value = row.get(criterion, np.nan)
    return math.inf if row["status"] != "ok" or not np.isfinite(value) else float(value)


def best_by_criterion(results, criterion: str):
    """The fitted candidate with the lowest criterion; ties go to the earlier candidate."""
    return min(results, key=lambda r: (criterion_value(r.row, criterion), r.row["candidate"]))
