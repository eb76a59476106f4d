"""Stage 4, split: 70/20/10 by run, seeded."""

from wheelgp.split.by_run import SPLITS, SplitError, split_by_run, split_counts

__all__ = ["SPLITS", "SplitError", "split_by_run", "split_counts"]
