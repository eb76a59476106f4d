"""Tables a person reads, each written as Parquet + CSV + Markdown.

* :mod:`.evaluation`: per method the basic/found/final RMSE and MAE, and their
  training times in a table of their own (thesis Tables 3.3-3.8), the overall
  comparison with the peers (one per split repeat) and its mean and spread over
  the repeats;
* :mod:`.kernels`: the kernels found by every method with a one-line
  reading (Tables 3.9/3.10);
* :mod:`.benchmarks`: per-rule wall time and memory from Snakemake's
  ``benchmark:`` files;
* :func:`write_table_files`: the three-format writer.
"""

from wheelgp.tables.benchmarks import benchmark_table, read_benchmarks
from wheelgp.tables.evaluation import (
    method_table,
    method_timings,
    overall_table,
    repeats_summary,
)
from wheelgp.tables.kernels import interpret_kernel, kernel_table
from wheelgp.tables.writer import write_table_files

__all__ = [
    "benchmark_table",
    "interpret_kernel",
    "kernel_table",
    "method_table",
    "method_timings",
    "overall_table",
    "read_benchmarks",
    "repeats_summary",
    "write_table_files",
]
