"""Read-only numpy arrays: mission data is built once and never written again (CONTRIBUTING.md, "Architecture")."""
from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, DTypeLike

__all__ = ["read_only"]


def read_only(values: ArrayLike, dtype: DTypeLike | None = None) -> np.ndarray:
    """`values` as a C-contiguous array (of `dtype` if given) that refuses writes."""
    array = np.ascontiguousarray(values, dtype=dtype)
    array.setflags(write=False)
    return array
