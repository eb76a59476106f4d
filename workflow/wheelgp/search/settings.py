"""Settings every search method accepts, and their validation."""

from __future__ import annotations

from wheelgp.gp.fit import DEFAULT_JITTER
from wheelgp.kernels import base_kernel_name

#: Settings every method accepts, with their defaults.
COMMON_SETTINGS = {
    "subsample": 600,  # training rows the search uses (seeded random subset)
    "n_jobs": 2,  # candidate fits in parallel worker processes
    "blas_threads": 1,  # BLAS threads per candidate fit
    "restarts": 1,  # extra optimiser starts from random hyperparameters
    "max_iter": 100,  # L-BFGS-B iterations per start
    "jitter": list(DEFAULT_JITTER),  # alpha added to K's diagonal, tried in turn
}


def resolve_settings(method: str, defaults: dict, settings: dict | None) -> dict:
    """Defaults overridden by ``settings``; an unknown key is an error naming it."""
    out = {k: (list(v) if isinstance(v, list) else v) for k, v in defaults.items()}
    for key, value in (settings or {}).items():
        if key not in defaults:
            raise ValueError(
                f"search method {method!r}: unknown setting {key!r}; "
                f"known settings: {', '.join(sorted(defaults))}"
            )
        out[key] = value
    if int(out["subsample"]) < 2:
        raise ValueError(f"search method {method!r}: setting 'subsample' must be at least 2")
    if "base_kernels" in out:
        out["base_kernels"] = [base_kernel_name(b) for b in out["base_kernels"]]
    return out
