"""Graph helpers shared by the layers: connected components without scipy.sparse (its import alone
costs more than the equivalence classes of a small solve, or the distinctness count of certificates)."""

from __future__ import annotations

import numpy as np


def connected_components(m: int, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """Connected components of the graph on m nodes with edges (rows, cols), labelled in order of first
    appearance.  Hooking of roots onto the smaller root plus pointer jumping, vectorised: O(log m)
    rounds of O(m + edges) work (no scipy.sparse: its import alone cost more than the classes)."""
    parent = np.arange(m)
    rows, cols = np.asarray(rows, dtype=np.int64), np.asarray(cols, dtype=np.int64)
    while len(rows):
        ra, rb = parent[rows], parent[cols]  # roots (every tree is a star after the jumping below)
        differ = ra != rb
        if not differ.any():
            break
        rows, cols, ra, rb = rows[differ], cols[differ], ra[differ], rb[differ]
        np.minimum.at(parent, np.maximum(ra, rb), np.minimum(ra, rb))  # hook: no cycles, roots only
        while True:  # pointer jumping until every node points at its root
            grand = parent[parent]
            if np.array_equal(grand, parent):
                break
            parent = grand
    return first_seen_labels(parent)


def first_seen_labels(labels: np.ndarray) -> np.ndarray:
    """Renumber labels in order of first appearance (deterministic output order)."""
    _, first, inverse = np.unique(labels, return_index=True, return_inverse=True)
    rank = np.empty(len(first), dtype=int)
    rank[np.argsort(first, kind="stable")] = np.arange(len(first))
    return rank[inverse]
