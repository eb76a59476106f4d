"""The project's expected failures: bad input or configuration, reported as one line.

Every error the pipeline raises on purpose (a bad run file, a config key, too few
runs for the split, no feature left) derives from :class:`WheelgpError`, and its
message names the file, row and column, or the config key. Rule scripts turn
these into one line on the terminal (``wheelgp.logs.log_to``); anything else is
a bug and keeps its traceback.
"""


class WheelgpError(ValueError):
    """An expected failure; ``str(error)`` is one line naming where the problem is."""
