"""The island model's transport contract: Zenoh key expressions, msgpack messages and Zenoh
configurations (docs/PROTOCOL.md). Nothing here opens a session.
"""

# Each module's __all__ is its public part; the package re-exports them all.
from . import keys as _keys
from . import wire as _wire
from . import zenoh_config as _zenoh_config
from .keys import *  # noqa: F403
from .wire import *  # noqa: F403
from .zenoh_config import *  # noqa: F403

__all__ = [
    *_keys.__all__,
    *_wire.__all__,
    *_zenoh_config.__all__,
]
