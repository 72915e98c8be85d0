"""Plans the global archive has already judged, so that a resent plan is not judged again
(docs/PROTOCOL.md, "The run", step 5).

Islands resend their whole front every 20 reports, and migration spreads plans over many
islands' fronts, so most plans that reach the coordinator have been seen before. Once the
global front holds a valid plan, a plan it refused, or that left it, can never enter it again:
both archives only improve (epsilon: a box leaves or is refused only for a box that dominates
it, and a plan loses its box only to one that beats it, which then beats whatever it beat;
full: a plan leaves or is refused only for one that dominates it), so whatever refused a plan
is itself beaten only by what refuses it too. A plan still in the front is recognised by its
key. The entry holds the plan's genes and the figures it came with: a plan sent with false
figures settles that claim only, never the truthful one.
"""
from __future__ import annotations

from typing import cast

import numpy as np

from common.mission.encoding import PlanBatch
from common.search.pareto import plan_keys

__all__ = ["SettledPlans"]

#: Python's own cost of one bytes object in a set, besides its contents (for the memory bound).
_ENTRY_OVERHEAD_BYTES = 100


class SettledPlans:
    """A set of (genes, objectives, violations) keys, emptied when it would exceed `max_bytes`
    (a cache: forgetting costs only a check). `max_bytes` 0: remember nothing."""

    def __init__(self, max_bytes: int) -> None:
        self.max_bytes = max_bytes
        self._keys: set[bytes] = set()
        #: Plans let through without a check because they were settled.
        self.skipped = 0

    def __len__(self) -> int:
        return len(self._keys)

    @staticmethod
    def keys_of(batch: PlanBatch) -> list[bytes]:
        """(N,) keys: each plan's `plan_keys` key followed by its objectives (f8) and violations (i4)."""
        n = len(batch)
        if n == 0:
            return []
        genes = np.frombuffer(b"".join(plan_keys(batch.genomes)), dtype=np.uint8).reshape(n, -1)
        objectives = np.ascontiguousarray(batch.objectives, dtype="<f8").view(np.uint8).reshape(n, -1)
        violations = np.ascontiguousarray(batch.violations, dtype="<i4").view(np.uint8).reshape(n, -1)
        rows = np.ascontiguousarray(np.concatenate([genes, objectives, violations], axis=1))
        return cast(list[bytes], rows.view(np.dtype((np.void, rows.shape[1]))).reshape(n).tolist())

    def unsettled(self, batch: PlanBatch, keys: list[bytes]) -> PlanBatch:
        """The plans of `batch` (with `keys` from `keys_of(batch)`) not settled yet."""
        if not self._keys:
            return batch
        keep = [i for i, key in enumerate(keys) if key not in self._keys]
        self.skipped += len(batch) - len(keep)
        return batch if len(keep) == len(batch) else batch.take(np.asarray(keep, dtype=np.int64))

    def settle(self, keys: list[bytes]) -> None:
        """Remember `keys`: plans that the archive has judged (they entered it, or were refused)."""
        if not keys or self.max_bytes <= 0:
            return
        entry_bytes = len(keys[0]) + _ENTRY_OVERHEAD_BYTES
        if (len(self._keys) + len(keys)) * entry_bytes > self.max_bytes:
            self._keys.clear()
        self._keys.update(keys)
