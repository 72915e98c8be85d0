"""The paper's Table 1: for each of the 16 datasets, how many tasks (and of them multi-UAV), UAVs,
ground stations, no-fly zones and time dependencies the generator must produce."""
from __future__ import annotations

from dataclasses import dataclass

__all__ = ["TableRow", "TABLE_1"]


@dataclass(frozen=True, slots=True)
class TableRow:
    """One row of the paper's Table 1."""

    tasks: int
    multi_uav: int
    uavs: int
    gcs: int
    nfz: int
    time_dependencies: int


TABLE_1: dict[int, TableRow] = {
    1: TableRow(5, 0, 3, 1, 0, 0),
    2: TableRow(6, 1, 3, 1, 1, 0),
    3: TableRow(6, 1, 4, 2, 2, 1),
    4: TableRow(7, 1, 5, 2, 1, 2),
    5: TableRow(8, 2, 5, 2, 3, 1),
    6: TableRow(9, 2, 5, 2, 0, 2),
    7: TableRow(9, 2, 6, 2, 2, 2),
    8: TableRow(10, 2, 6, 2, 3, 3),
    9: TableRow(11, 3, 6, 2, 3, 2),
    10: TableRow(12, 3, 7, 3, 0, 2),
    11: TableRow(12, 3, 8, 3, 2, 3),
    12: TableRow(13, 4, 7, 3, 4, 4),
    13: TableRow(14, 4, 8, 3, 0, 3),
    14: TableRow(15, 4, 9, 3, 5, 4),
    15: TableRow(16, 4, 9, 3, 4, 4),
    16: TableRow(16, 5, 10, 3, 5, 5),
}
