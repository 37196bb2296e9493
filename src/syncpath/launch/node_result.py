"""What a node hands back to its launcher: one ``.npz`` file, written whole or not at all.

A node writes its file when it ends, however it ends (done, failed, interrupted), with what
it has computed up to then: a controller its output rows and counters, a plant its
integrator counters. The file is written under a temporary name and renamed, so the
launcher never reads half a file; a node killed before that leaves none, and the launcher
says so.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import SpecError

__all__ = ["NodeResult", "read_result", "write_result"]


@dataclass
class NodeResult:
    """A node's outcome.

    Attributes
    ----------
    role : {"controller", "plant"}
    agent : str
    status : int
        A :mod:`syncpath.sim.status` code (OK when the node reached the horizon).
    message : str
        Why it stopped, when it did not reach the horizon ("" otherwise).
    ticks : int
        Ticks completed.
    arrays : dict of str to ndarray
        A controller's rows (``rows``, ``meas``, ``v``, ``fallback``, ``msg_age``) or a
        plant's integrator counters (``stats``).
    counts : dict of str to int
        ``messages_sent``, ``messages_rejected``, ``peer_losses``, ``deadline_misses``, ...
    """

    role: str
    agent: str
    status: int = 0
    message: str = ""
    ticks: int = 0
    arrays: dict[str, np.ndarray] = field(default_factory=dict)
    counts: dict[str, Any] = field(default_factory=dict)


def write_result(result: NodeResult, path: str | os.PathLike[str]) -> Path:
    """Write ``result`` to ``path`` atomically (temporary file, then rename)."""
    path = Path(path)
    part = path.with_name(f".{path.name}.{os.getpid()}.part")
    meta = {"role": result.role, "agent": result.agent, "status": int(result.status),
            "message": result.message, "ticks": int(result.ticks), "counts": result.counts}
    with open(part, "wb") as f:
        np.savez(f, _meta=np.array(json.dumps(meta)), **result.arrays)
    os.replace(part, path)
    return path


def read_result(path: str | os.PathLike[str]) -> NodeResult:
    """Read a node's result file."""
    try:
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["_meta"]))
            arrays = {k: data[k] for k in data.files if k != "_meta"}
    except (OSError, ValueError, KeyError) as exc:
        raise SpecError(f"node result {str(path)!r}: cannot be read ({exc})") from None
    return NodeResult(meta["role"], meta["agent"], meta["status"], meta["message"],
                      meta["ticks"], arrays, meta["counts"])
