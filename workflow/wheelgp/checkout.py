"""The library of the checkout that runs: first on ``PYTHONPATH`` for every job.

The Snakefile puts its checkout's ``workflow/`` first on ``sys.path`` and calls
:func:`library_first`, so the workflow and every job it starts import this checkout's
``wheelgp``, whatever other copy is installed (an editable install of another clone
included: ``PYTHONPATH`` comes before site-packages and its finders).
"""

from __future__ import annotations

import os
from pathlib import Path

from wheelgp.errors import WheelgpError


class OtherCheckout(WheelgpError):
    """The wheelgp that would run is not the one of this checkout."""


def library_first(root: str | os.PathLike) -> None:
    """``root`` (a checkout's ``workflow/``) first on ``PYTHONPATH``; this module from it."""
    root = str(Path(root).resolve())
    here = Path(__file__).resolve().parent
    if here != Path(root) / "wheelgp":
        raise OtherCheckout(
            f"wheelgp: this checkout's library is {root}/wheelgp, but {here} runs; uninstall"
            " that one (pip uninstall wheelgp) or start Snakemake in its own checkout"
        )
    rest = [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p and p != root]
    os.environ["PYTHONPATH"] = os.pathsep.join([root, *rest])
