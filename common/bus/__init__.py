"""The island model's transport contract: Zenoh key expressions, msgpack messages and Zenoh
configurations (docs/PROTOCOL.md). Nothing here opens a session.
"""

# Each module's __all__ is its public part; the package re-exports them all, each on first use
# (common/lazy.py), so importing one submodule does not import the others.
from common.lazy import reexport

__getattr__, __dir__ = reexport(__name__, (
    "keys",
    "wire",
    "zenoh_config",
    "session",
))
