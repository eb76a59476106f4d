"""The compositional search on draws of the recovery benchmark (:mod:`bench.synthetic`)."""

import json

import pytest

from bench.synthetic import sample_benchmark_case
from wheelgp.kernels import KernelExpr
from wheelgp.search import search, standardise_inputs


@pytest.mark.slow
def test_compositional_never_chooses_an_unresolved_periodic():
    """On a benchmark draw where the search fits comb-like Periodic(d1) kernels, the search
    without the check keeps them as ordinary candidates; with it, the comb fits are marked
    ``unresolved`` in the trace, and neither the choice nor any kernel of the path is a
    comb."""
    from wheelgp.search.compositional import unresolved_periodic
    from wheelgp.search.starts import sample_spacing

    d = sample_benchmark_case("se_d0_x_linear_d1_2d", 160, 8)
    args = (d["X_train"], d["y_train"], d["X_val"], d["y_val"])
    result = search("compositional", *args, {"n_jobs": 1}, 8)
    X = standardise_inputs(d["X_train"], result.info)
    spacings = [sample_spacing(X[:, j]) for j in range(2)]

    def combs(trace):
        kernels = trace["kernel_json"].dropna()
        return [
            i
            for i, text in kernels.items()
            if unresolved_periodic(KernelExpr.from_json(json.loads(text)), spacings)
        ]

    unchecked = search("compositional", *args, {"n_jobs": 1, "periodic_resolution": False}, 8)
    assert not (unchecked.trace["status"] == "unresolved").any()
    assert combs(unchecked.trace), "the draw no longer fits a comb"
    assert (unchecked.trace.loc[combs(unchecked.trace), "status"] == "ok").all()
    trace = result.trace
    flagged = trace[trace["status"] == "unresolved"]
    assert len(flagged) > 0 and flagged["message"].str.contains("median spacing").all()
    assert not flagged["chosen"].any()
    assert unresolved_periodic(result.kernel, spacings) is None
    for candidate in result.info["path_candidates"]:
        kernel = KernelExpr.from_json(json.loads(trace.loc[candidate, "kernel_json"]))
        assert unresolved_periodic(kernel, spacings) is None
