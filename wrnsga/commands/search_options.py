"""Help texts of the search options that `solve`, `coordinator` and `island` share, said once."""
from __future__ import annotations

__all__ = ["CONSTRAINTS_HELP", "RESTART_AFTER_HELP"]

CONSTRAINTS_HELP = (
    "How invalid plans rank against each other: count (the paper's rule: fewer violations first) or cv "
    "(Deb's rule: the least total violation, amounts over the mission's scales; docs/MODEL.md section 5)."
)
RESTART_AFTER_HELP = (
    "While no valid plan exists, restart after this many generations without a better best: keep the "
    "best tenth of the population and redraw the rest (0: never)."
)
