"""What each peer model is (:mod:`wheelgp.evaluate.peers` fits them): names and kinds only,
without scikit-learn, for the tables that name the peers."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class PeerKind:
    """What a peer model is: its estimator ``family`` (``hgb``, ``linear`` or ``gp``),
    whether it is the extra fit on the GP's training subsample that
    ``peers.on_subsample`` adds (``on_gp_rows``), and the input transform it fits on
    (trees split raw inputs; ridge and the SE-ARD GP standardise them)."""

    family: str
    input_transform: str
    on_gp_rows: bool = False


#: Peer models, in table order, and what each one is.
PEERS = {
    "hgb": PeerKind("hgb", "none"),
    "linear": PeerKind("linear", "standard"),
    "se_ard": PeerKind("gp", "standard"),
    "hgb_subsample": PeerKind("hgb", "none", on_gp_rows=True),
    "linear_subsample": PeerKind("linear", "standard", on_gp_rows=True),
}
PEER_MODELS = tuple(PEERS)
#: Peers that are Gaussian processes (scored with their own predictive std).
GP_PEERS = tuple(n for n, k in PEERS.items() if k.family == "gp")
#: The input transform each peer fits on, for the tables that say what a result used
#: (``se_ard_exact``: the exact start of a sparse ``se_ard``).
PEER_INPUT_TRANSFORMS = {
    **{n: k.input_transform for n, k in PEERS.items()},
    "se_ard_exact": PEERS["se_ard"].input_transform,
}
