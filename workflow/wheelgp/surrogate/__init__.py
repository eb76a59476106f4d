"""The deployable surrogate: one study's chosen GP as a self-contained folder.

``Surrogate.load(path)`` then ``predict(runs)`` (raw run rows of the ingest
contract) or ``online().step(state)`` (one time step at a time);
docs/surrogate.md describes the folder's format field by field.
"""

from wheelgp.surrogate.model import FORMAT, Surrogate, SurrogateError

__all__ = ["FORMAT", "Surrogate", "SurrogateError"]
