# The wheelgp library of this checkout (workflow/ beside this folder) comes first on sys.path
# and on the PYTHONPATH that every job inherits, whatever else is installed.

import importlib.util
import os
import sys

LIBRARY_ROOT = os.path.abspath(os.path.join(workflow.basedir, "workflow"))
if sys.path[:1] != [LIBRARY_ROOT]:
    sys.path.insert(0, LIBRARY_ROOT)
os.environ["PYTHONPATH"] = os.pathsep.join(
    [LIBRARY_ROOT]
    + [
        p
        for p in os.environ.get("PYTHONPATH", "").split(os.pathsep)
        if p and p != LIBRARY_ROOT
    ]
)
_wheelgp = sys.modules.get("wheelgp")
_found = _wheelgp.__file__ if _wheelgp else importlib.util.find_spec("wheelgp").origin
if not os.path.abspath(_found).startswith(LIBRARY_ROOT + os.sep):
    raise WorkflowError(
        f"wheelgp: this checkout's library is {LIBRARY_ROOT}/wheelgp, but {_found} would run;"
        " uninstall that one (pip uninstall wheelgp) or start Snakemake in its own checkout"
    )

from wheelgp.study import study_config
