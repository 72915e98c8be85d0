"""The mission and its plans as data: immutable mission records (`wrnsga-mission/1`) and the
six-allele plan encoding of a whole population (docs/MODEL.md, "The mission file", "The plan").
"""

# Each module's __all__ is its public part; the package re-exports them all, each on first use
# (common/lazy.py), so importing one submodule does not import the others.
from common.lazy import reexport

__getattr__, __dir__ = reexport(__name__, (
    "model",
    "encoding",
))
