"""Automatic kernel selection: the thesis's methods (Alg. 1-3), their future work, and CKS.

>>> from wheelgp.search import search, METHODS, DEFAULT_SETTINGS, KernelSearchRegressor
>>> result = search("greedy_bic", X_train, y_train, X_val, y_val, {"subsample": 400})
>>> print(result.kernel, result.info["chosen_val_rmse"])
"""

from wheelgp.search.api import (
    DEFAULT_SETTINGS,
    METHODS,
    SearchResult,
    kernel_record,
    search,
    standardise_inputs,
    transform_inputs,
)
from wheelgp.search.estimator import KernelSearchRegressor

__all__ = [
    "DEFAULT_SETTINGS",
    "METHODS",
    "KernelSearchRegressor",
    "SearchResult",
    "kernel_record",
    "search",
    "standardise_inputs",
    "transform_inputs",
]
