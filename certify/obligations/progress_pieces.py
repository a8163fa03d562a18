"""automaton.progress: one subtree of the progress tree, grown wherever an executor runs it (search, not proof).

`grow_piece` is what `certify run --executor ...` sends out: the spec's bytes, the root box of the subtree, the
boxes E of the critical points, and the box budget and CPU-time cap left.  It rebuilds the System and the kernel's
leaf evaluator from the bytes (once per process and spec), grows the subtree with the same rules as the in-process
search (certify.obligations.progress._Tree, whose node tags depend on the node alone while phi_top stays 1) and
returns the tags in preorder with the numbers of its drive leaves.  Whatever comes back is only a proposal: the
certificate assembled from it is re-checked by the kernel, leaf by leaf, from the spec bytes.
"""

from __future__ import annotations

import hashlib
import tempfile
import time
from pathlib import Path

_MADE: dict[str, tuple] = {}  # spec digest -> (System, kernel spec, Leaves): one per worker process and spec


def _made(spec_bytes: bytes, name: str) -> tuple:
    from certify.kernel.progress import Leaves, thresholds
    from certify.kernel.spec import read_spec
    from certify.system import load_system

    key = hashlib.sha256(spec_bytes).hexdigest()
    if key not in _MADE:
        with tempfile.TemporaryDirectory(prefix="certify-pieces-") as tmp:  # the System keeps no handle on it
            path = Path(tmp) / name
            path.write_bytes(spec_bytes)
            system = load_system(path)
        spec = read_spec(spec_bytes)
        _MADE[key] = (system, spec, Leaves(spec, thresholds(spec)["align_leave"]))
    return _MADE[key]


def grow_piece(payload: dict) -> dict:
    """{"tags", "values", "nodes", "stopped", "lowered"} of the subtree below payload["box"]: tags in preorder (as
    the certificate's tree), the numbers of its drive leaves in the same order, the boxes visited, why it stopped
    (None: it closed) and whether it lowered phi_top (then the caller grows the whole tree itself)."""
    from flint import ctx

    from certify.engines.interval.bnb import Budget
    from certify.kernel import PRECISION
    from certify.obligations.progress import PHI_TOP, _Tree

    system, spec, tool = _made(payload["spec_bytes"], payload["spec_name"])
    budget = Budget(max_boxes=payload["max_boxes"], seconds=max(payload["seconds"], 0.0))
    with ctx.workprec(PRECISION):
        tree = _Tree(system, spec, tool, payload["grown"], payload["powers"], budget, time.process_time(),
                     payload["box"], None, payload["side"])
        tree.root.floats = payload["floats"]
        stopped = tree.grow([tree.root])
    values = [node.values for node in tree.leaves() if isinstance(node.tag, str) and node.tag.startswith("d:")]
    return {"tags": tree.serialise(), "values": values, "nodes": tree.nodes, "stopped": stopped,
            "lowered": tree.phi_top != PHI_TOP}
