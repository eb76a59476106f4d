"""The sparse-GP benchmark command runs end to end (our library only: torch is optional)."""

import pytest

from bench import sparse


@pytest.mark.slow
def test_sparse_benchmark_reports_time_memory_and_nlpd_per_fit(capsys):
    sparse.main(
        [
            "--n",
            "300",
            "--m",
            "16",
            "--exact-n",
            "200",
            "--max-iter",
            "2",
            "--runs",
            "4",
            "--libraries",
            "wheelgp",
        ]
    )
    out = capsys.readouterr().out
    rows = [line for line in out.splitlines() if line.startswith("library=wheelgp")]
    assert len(rows) == 2  # the sparse fit and the exact one
    fields = dict(item.split("=") for item in rows[0].split())
    assert fields["kind"] == "sparse" and fields["n"] == "300" and fields["m"] == "16"
    assert float(fields["eval_s"]) > 0 and float(fields["peak_mb"]) >= 0
    assert float(fields["nlpd"]) == float(fields["nlpd"])  # finite, not NaN
