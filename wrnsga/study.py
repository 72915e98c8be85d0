"""The configurations of the paper's study (section 4): each of NUS, DUS and DGS with the four
strategies, the other two constant (Tables 2-4), then all-constant against the paper's best
combination (Table 5)."""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from common.search.strategies import StrategyKind, StrategyMix

__all__ = ["STUDIES", "KINDS", "Configuration", "study_configurations", "unique_mixes", "run_values"]

STUDIES = ("NUS", "DUS", "DGS")
KINDS = (StrategyKind.CONSTANT, StrategyKind.ARITHMETIC, StrategyKind.HARMONIC, StrategyKind.GEOMETRIC)


@dataclass(frozen=True, slots=True)
class Configuration:
    """One column of the paper's tables: a study (NUS, DUS, DGS or combination), the strategy
    it varies (for the combination: `combination` or `constant`) and the mix it runs."""

    study: str
    label: str
    mix: StrategyMix


def study_configurations() -> list[Configuration]:
    """Tables 2-4 (each function with the four strategies, others constant) and Table 5."""
    constant = StrategyKind.CONSTANT
    configurations = []
    for position, study in enumerate(STUDIES):
        for kind in KINDS:
            kinds = [constant, constant, constant]
            kinds[position] = kind
            configurations.append(Configuration(study, kind.value, StrategyMix(*kinds)))
    configurations.append(Configuration("combination", "constant", StrategyMix.constant()))
    configurations.append(Configuration("combination", "combination", StrategyMix.paper_best()))
    return configurations


def unique_mixes() -> list[StrategyMix]:
    """The 11 distinct mixes the study runs (all-constant is shared by every table)."""
    seen: dict[str, StrategyMix] = {}
    for configuration in study_configurations():
        seen.setdefault(str(configuration.mix), configuration.mix)
    return list(seen.values())


def run_values(rows: Sequence[Mapping[str, object]], dataset: str, mix: str, key: str) -> list[float]:
    """`key` of every run of `dataset` and `mix` in runs.json's rows, runs without it left out."""
    values = []
    for row in rows:
        if row["dataset"] == dataset and row["mix"] == mix and row.get(key) is not None:
            values.append(float(row[key]))  # type: ignore[arg-type]
    return values
