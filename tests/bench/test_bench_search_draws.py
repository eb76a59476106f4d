"""The compositional search on draws of the recovery benchmark (:mod:`bench.synthetic`)."""

import json

import pytest

from bench.synthetic import sample_benchmark_case
from wheelgp.kernels import KernelExpr
from wheelgp.search import search, standardise_inputs


@pytest.mark.slow
def test_compositional_never_chooses_an_unresolved_periodic():
    """On the benchmark draw where BIC chose a comb-like Periodic(d1), the search without
    the check chooses the comb; with it, the comb fits are marked ``unresolved`` in the
    trace, and neither the choice nor any kernel of the path is a comb."""
    from wheelgp.search.compositional import unresolved_periodic
    from wheelgp.search.starts import sample_spacing

    d = sample_benchmark_case("se_d0_x_linear_d1_2d", 160, 8)
    args = (d["X_train"], d["y_train"], d["X_val"], d["y_val"])
    result = search("compositional", *args, {"n_jobs": 1}, 8)
    X = standardise_inputs(d["X_train"], result.info)
    spacings = [sample_spacing(X[:, j]) for j in range(2)]
    unchecked = search("compositional", *args, {"n_jobs": 1, "periodic_resolution": False}, 8)
    assert not (unchecked.trace["status"] == "unresolved").any()
    assert unresolved_periodic(unchecked.kernel, spacings), str(unchecked.kernel)
    trace = result.trace
    flagged = trace[trace["status"] == "unresolved"]
    assert len(flagged) > 0 and flagged["message"].str.contains("median spacing").all()
    assert not flagged["chosen"].any()
    assert unresolved_periodic(result.kernel, spacings) is None
    for candidate in result.info["path_candidates"]:
        kernel = KernelExpr.from_json(json.loads(trace.loc[candidate, "kernel_json"]))
        assert unresolved_periodic(kernel, spacings) is None
