"""The mission and its plans as data: immutable mission records (`wrnsga-mission/1`) and the
six-allele plan encoding of a whole population (docs/MODEL.md, "The mission file", "The plan").
"""

# Each module's __all__ is its public part; the package re-exports them all.
from . import model as _model
from . import encoding as _encoding
from .model import *  # noqa: F403
from .encoding import *  # noqa: F403

__all__ = [
    *_model.__all__,
    *_encoding.__all__,
]
