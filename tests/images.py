"""Checks that a written figure has real content."""
from __future__ import annotations

from pathlib import Path

import matplotlib.image as mpimg
import numpy as np

__all__ = ["assert_not_blank"]


def assert_not_blank(path: Path) -> None:
    """The PNG has real content: pixel variance well above zero, over 1 % of its pixels differ
    from the white background and over 0.3 % are coloured (data, not just black axes and text)."""
    image = mpimg.imread(path)[..., :3]
    assert image.shape[0] > 100 and image.shape[1] > 100
    assert float(image.var()) > 1e-3
    non_background = np.any(np.abs(image - 1.0) > 0.05, axis=-1).mean()
    assert non_background > 0.01, f"{path.name}: only {non_background:.1%} non-white"
    coloured = ((image.max(axis=-1) - image.min(axis=-1)) > 0.2).mean()
    assert coloured > 0.003, f"{path.name}: only {coloured:.2%} coloured"
