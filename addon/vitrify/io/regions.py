"""The region codes of an element's tetrahedra, as in element.vtu's cell data
``region``: 0 pore, 1 grain, 2 bond. A tetrahedron is grain when it has a grain id,
else bond when it has a bridge id, else pore."""

from __future__ import annotations

import numpy as np

REGION_PORE, REGION_GRAIN, REGION_BOND = 0, 1, 2


def tet_regions(grain_id: np.ndarray, bridge_id: np.ndarray) -> np.ndarray:
    """Region per tetrahedron from its grain and bridge ids (-1 where none)."""
    return np.where(grain_id >= 0, REGION_GRAIN, np.where(bridge_id >= 0, REGION_BOND, REGION_PORE)).astype(np.int32)
