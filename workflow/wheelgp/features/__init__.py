"""Describe and filter: positional statistics (all rows), and the feature choice and
correlation computed by the pipeline on each split's training runs."""

from wheelgp.features.describe import STATISTICS, positional_statistics
from wheelgp.features.select import (
    FeatureError,
    FeatureSelection,
    choose_alternatives,
    correlation_matrix,
    select_features,
)

__all__ = [
    "STATISTICS",
    "FeatureError",
    "FeatureSelection",
    "choose_alternatives",
    "correlation_matrix",
    "positional_statistics",
    "select_features",
]
