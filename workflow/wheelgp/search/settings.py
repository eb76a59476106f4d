"""Settings every search method accepts, and their validation."""

from __future__ import annotations

from wheelgp.gp.fit import DEFAULT_JITTER
from wheelgp.kernels import base_kernel_name

#: Settings every method accepts, with their defaults.
COMMON_SETTINGS = {
    "subsample": 600,  # training rows the search uses (seeded random subset)
    # candidate fits in parallel worker processes; 1: with `snakemake -j2` on two cores,
    # one process per search packs the cores better than two (config/README.md)
    "n_jobs": 1,
    "blas_threads": 1,  # BLAS threads per candidate fit
    "restarts": 1,  # extra optimiser starts from random hyperparameters
    "max_iter": 100,  # L-BFGS-B iterations per start
    "jitter": list(DEFAULT_JITTER),  # alpha added to K's diagonal, tried in turn
    # inputs' transform, fitted on the subsample: standard | rank_gauss | auto (the one
    # whose SE-ARD probe has the lower validation NLPD, see wheelgp.search.api)
    "input_transform": "auto",
}

#: Base kernels of the thesis's methods (halving, greedy): every base but Periodic and
#: White. On several inputs the only valid periodic summand is a product of one-input
#: factors (ExpSineSquared on the Euclidean distance is not positive semi-definite): on
#: 9-10 inputs 19-21 hyperparameters, most of a greedy search's time, removed by its first
#: backward step anyway. The compositional search keeps Periodic on single inputs.
THESIS_METHOD_BASES = (
    "RBF",
    "Matern12",
    "Matern32",
    "Matern52",
    "RationalQuadratic",
    "DotProduct",
    "Constant",
)

#: Values of the ``input_transform`` setting.
INPUT_TRANSFORM_SETTINGS = ("standard", "rank_gauss", "auto")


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
    if out.get("input_transform", "standard") not in INPUT_TRANSFORM_SETTINGS:
        raise ValueError(
            f"search method {method!r}: setting 'input_transform' must be one of "
            f"{', '.join(INPUT_TRANSFORM_SETTINGS)}, got {out['input_transform']!r}"
        )
    if "base_kernels" in out:
        out["base_kernels"] = [base_kernel_name(b) for b in out["base_kernels"]]
    return out
