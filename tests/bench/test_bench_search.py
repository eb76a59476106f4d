"""The benchmark command's pieces run and compare against sklearn."""

from bench.search import likelihood_timings, main


def test_likelihood_timings_report_ratios_and_agreement_with_sklearn():
    table = likelihood_timings(sizes=(60,), kernels=["Constant * RBF(ard) + White"], repeats=1)
    row = table.iloc[0]
    assert row["n"] == 60 and row["k"] == 9
    assert row["max_rel_diff"] < 1e-8
    assert row["ours/chol"] > 0 and row["sklearn/ours"] > 0
    assert row["floor_ms"] > 0 and row["floor/chol"] > 0


def test_a_section_flag_runs_that_section_only(capsys):
    main(["--likelihood", "--sizes", "40", "--repeats", "1"])
    out = capsys.readouterr().out
    assert "== one log-likelihood + gradient evaluation" in out and "n=   40" in out
    for other in ("parallel candidates", "== methods on", "structure recovery"):
        assert other not in out
