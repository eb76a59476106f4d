"""Stage 3, describe and filter: positional statistics, feature choice, correlation."""

from wheelgp.features.describe import STATISTICS, positional_statistics
from wheelgp.features.select import FeatureSelection, correlation_matrix, select_features

__all__ = [
    "STATISTICS",
    "FeatureSelection",
    "correlation_matrix",
    "positional_statistics",
    "select_features",
]
