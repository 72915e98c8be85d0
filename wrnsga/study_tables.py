"""`DIR/tables.md` of a study: the paper's Tables 2-5 laid out as in the paper, Kruskal-Wallis
p-values and post-hoc tests, the paper's own figures next to ours for its datasets, and the
other figures per configuration."""
from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from common.reports.statistics import ALPHA, kruskal_p, pairwise_holm, sign_test_p, summarise
from wrnsga.paper import COMBINATION, CONSTANT, PaperFigures, paper_dataset
from wrnsga.study import STUDIES, run_values, study_configurations, unique_mixes

__all__ = ["tables_markdown"]


def _number(value: float) -> str:
    """The paper's style: two decimals, small values as 1e-3."""
    if not np.isfinite(value):
        return "–"
    if value == 0:
        return "0"
    if abs(value) >= 100:
        return f"{value:.0f}"
    if abs(value) >= 0.01:
        return f"{value:.2f}"
    return f"{value:.0e}".replace("e-0", "e-")


def _p(value: float) -> str:
    if not np.isfinite(value):
        return "–"
    text = _number(value)
    return f"**{text}**" if value < ALPHA else text


def _mean_std(samples: Sequence[float], bold: bool = False, whole: bool = False) -> str:
    """`mean ± std` (whole: rounded to integers, for generations and sizes), bold if asked."""
    summary = summarise(samples)
    if summary.n == 0:
        return "–"
    if whole:
        text = f"{summary.mean:.0f} ± {summary.std:.0f}"
    else:
        text = f"{_number(summary.mean)} ± {_number(summary.std)}"
    return f"**{text}**" if bold else text


def _unique_best(means: Sequence[float], largest: bool) -> int | None:
    """The index of the best mean, or None when another column ties it (nothing is bold then:
    a function with nothing to choose on a dataset gives identical columns)."""
    values = np.asarray(means, dtype=np.float64)
    if not np.isfinite(values).any():
        return None
    values = np.where(np.isfinite(values), values, -np.inf if largest else np.inf)
    best = values.max() if largest else values.min()
    winners = np.flatnonzero(values == best)
    return int(winners[0]) if len(winners) == 1 else None


def tables_markdown(result: Mapping[str, object]) -> str:
    """Tables 2-5 of the paper from runs.json's content, plus p-values, post-hoc tests and
    the other figures (first valid generation, share of runs with a valid plan, wall time)."""
    rows: list[Mapping[str, object]] = result["runs"]  # type: ignore[assignment]
    settings: Mapping[str, object] = result["settings"]  # type: ignore[assignment]
    datasets = list(dict.fromkeys(str(r["dataset"]) for r in rows))
    configurations = study_configurations()
    engine = settings["engine"]
    hv = settings["hypervolume"]
    lines = [
        "# Strategy study (paper section 4)",
        "",
        f"{settings['runs']} runs per dataset and configuration; engine {json.dumps(engine)}; "
        f"hypervolume on objectives normalised per dataset with bounds shared by all its runs, "
        f"reference point {hv['reference_point']} in every objective (a run without a valid plan scores 0; "  # type: ignore[index]
        f"exact up to {hv['exact_up_to_points']} points, else {hv['approximation']}). "  # type: ignore[index]
        f"Mean ± sample standard deviation; best mean per dataset in bold (largest hypervolume, fewest generations). "
        f"p-values: Kruskal-Wallis, bold when < {ALPHA}.",
        "",
    ]
    lines += _claim(rows, datasets)
    titles = {"NUS": "Table 2 (NUS)", "DUS": "Table 3 (DUS)", "DGS": "Table 4 (DGS)"}
    for study in STUDIES:
        columns = [c for c in configurations if c.study == study]
        lines += [f"## {titles[study]}: strategies for {study}, the other functions constant", ""]
        header = "| Id. | " + " | ".join(f"{c.label.capitalize()} HV | {c.label.capitalize()} gen." for c in columns) + " |"
        lines += [header, "|" + "---|" * (1 + 2 * len(columns))]
        for dataset in datasets:
            hvs = [run_values(rows, dataset, str(c.mix), "hypervolume") for c in columns]
            gens = [run_values(rows, dataset, str(c.mix), "generations") for c in columns]
            best_hv = _unique_best([summarise(s).mean for s in hvs], largest=True)
            best_gen = _unique_best([summarise(s).mean for s in gens], largest=False)
            cells = []
            for k in range(len(columns)):
                cells += [_mean_std(hvs[k], k == best_hv), _mean_std(gens[k], k == best_gen, whole=True)]
            lines.append(f"| {dataset} | " + " | ".join(cells) + " |")
        lines += ["", f"Kruskal-Wallis p-values ({study}): all four strategies, and each against constant.", ""]
        others = columns[1:]
        lines += ["| Id. | all HV | all gen. | " + " | ".join(f"{c.label} vs const. HV | gen." for c in others) + " |",
                  "|" + "---|" * (3 + 2 * len(others))]
        posthoc_lines = []
        for dataset in datasets:
            hvs_by = {c.label: run_values(rows, dataset, str(c.mix), "hypervolume") for c in columns}
            gens_by = {c.label: run_values(rows, dataset, str(c.mix), "generations") for c in columns}
            cells = [_p(kruskal_p(*hvs_by.values())), _p(kruskal_p(*gens_by.values()))]
            for c in others:
                cells += [_p(kruskal_p(hvs_by["constant"], hvs_by[c.label])),
                          _p(kruskal_p(gens_by["constant"], gens_by[c.label]))]
            lines.append(f"| {dataset} | " + " | ".join(cells) + " |")
            for metric, groups in (("HV", hvs_by), ("gen.", gens_by)):
                significant = [f"{a}–{b} {_number(p)}" for (a, b), p in pairwise_holm(groups).items() if p < ALPHA]
                if significant:
                    posthoc_lines.append(f"- dataset {dataset}, {metric}: " + ", ".join(significant))
        lines += ["", f"Post-hoc pairwise Mann-Whitney U, Holm-corrected over the 6 pairs, pairs with p < {ALPHA}:", ""]
        lines += posthoc_lines or ["- none"]
        lines.append("")
    combination = [c for c in configurations if c.study == "combination"]
    constant_mix, best_mix = str(combination[0].mix), str(combination[1].mix)
    lines += [f"## Table 5: the combination ({best_mix}) against constant", "",
              "Mean / std / Kruskal-Wallis p-value against all-constant.", "",
              "| Id. | Hypervolume | No. generations | constant HV | constant gen. |", "|---|---|---|---|---|"]
    for dataset in datasets:
        cells = []
        for key in ("hypervolume", "generations"):
            best = run_values(rows, dataset, best_mix, key)
            base = run_values(rows, dataset, constant_mix, key)
            s = summarise(best)
            mean, std = (f"{s.mean:.0f}", f"{s.std:.0f}") if key == "generations" else (_number(s.mean), _number(s.std))
            cells.append(f"{mean} / {std} / {_p(kruskal_p(best, base))}")
        cells += [_mean_std(run_values(rows, dataset, constant_mix, "hypervolume")),
                  _mean_std(run_values(rows, dataset, constant_mix, "generations"), whole=True)]
        lines.append(f"| {dataset} | " + " | ".join(cells) + " |")
    lines += _next_to_the_paper(rows, datasets, constant_mix, best_mix)
    lines += ["", "## Other figures per configuration", "",
              "First valid generation (mean ± std over runs that found one), share of runs with a valid plan, "
              "share of runs that the stopping rule ended before the generation limit, "
              "front size and wall time per run (s).", "",
              "| Id. | mix (nus,dus,dgs) | first valid gen. | valid runs | converged runs | front size | wall time (s) |",
              "|---|---|---|---|---|---|---|"]
    for dataset in datasets:
        for mix in unique_mixes():
            valid = run_values(rows, dataset, str(mix), "valid")
            converged = run_values(rows, dataset, str(mix), "converged")
            lines.append(
                f"| {dataset} | {mix} | {_mean_std(run_values(rows, dataset, str(mix), 'first_valid_generation'), whole=True)} | "
                f"{sum(valid):.0f}/{len(valid)} | {sum(converged):.0f}/{len(converged)} | "
                f"{_mean_std(run_values(rows, dataset, str(mix), 'front_size'), whole=True)} | "
                f"{_mean_std(run_values(rows, dataset, str(mix), 'wall_time_s'))} |"
            )
    lines += _time_to_target(result, rows, datasets, constant_mix)
    machine = result.get("machine", {})
    lines += ["", f"Machine: {json.dumps(machine)}.", ""]
    return "\n".join(lines)


REFERENCES = (
    ("ttt", "reference_hypervolume", "Time to target",
     "the union of every run's final front, on the shared bounds (docs/MODEL.md)"),
    ("ttt_median", "median_run_hypervolume", "Time to a reachable target",
     "the median of the final hypervolumes of the dataset's runs, on the shared bounds: about half the runs "
     "end at or above it, where the union is out of every run's reach on larger datasets (docs/MODEL.md)"),
)


def _time_to_target(result: Mapping[str, object], rows: Sequence[Mapping[str, object]], datasets: Sequence[str],
                    constant_mix: str) -> list[str]:
    """For each reference hypervolume: generations to 90, 95 and 99 % of it per configuration
    (runs that reached it; how many did), with Kruskal-Wallis against constant on the 95 % figure."""
    ttt = result.get("time_to_target")
    if not isinstance(ttt, Mapping):
        return []
    lines: list[str] = []
    for name, ttt_key, title, reference in REFERENCES:
        if isinstance(ttt.get(ttt_key), Mapping) and any(row.get(f"{name}_90_generation") is not None for row in rows):
            lines += _targets_table(rows, datasets, constant_mix, name, title, reference, str(ttt.get("method", "")))
    return lines


def _targets_table(rows: Sequence[Mapping[str, object]], datasets: Sequence[str], constant_mix: str, name: str,
                   title: str, reference: str, method: str) -> list[str]:
    lines = ["", f"## {title}", "",
             f"First generation at which a run's archive reaches 90 %, 95 % and 99 % of the dataset's reference "
             f"hypervolume ({reference}): mean ± std over the runs that reached it, and how many did; p: "
             f"Kruskal-Wallis against constant on the 95 % generations, a run that never reached it counting as "
             f"later than any that did (bold when < {ALPHA}). {method}.", "",
             "| Id. | mix (nus,dus,dgs) | gen. to 90 % | gen. to 95 % | gen. to 99 % | evaluations to 95 % | p (95 %) |",
             "|---|---|---|---|---|---|---|"]
    for dataset in datasets:
        base = _censored(rows, dataset, constant_mix, f"{name}_95_generation")
        for mix in unique_mixes():
            total = len(run_values(rows, dataset, str(mix), "hypervolume"))
            cells = []
            for target in (90, 95, 99):
                values = run_values(rows, dataset, str(mix), f"{name}_{target}_generation")
                cells.append(f"{_mean_std(values, whole=True)} ({len(values)}/{total})")
            evaluations = run_values(rows, dataset, str(mix), f"{name}_95_evaluations")
            mine = _censored(rows, dataset, str(mix), f"{name}_95_generation")
            p_value = "" if str(mix) == constant_mix else _p(kruskal_p(base, mine))
            lines.append(f"| {dataset} | {mix} | " + " | ".join(cells) + f" | {_mean_std(evaluations, whole=True)} | {p_value} |")
    return lines


def _censored(rows: Sequence[Mapping[str, object]], dataset: str, mix: str, key: str) -> list[float]:
    """`key` of every run of `dataset` and `mix`, infinity for a run that never reached it: a
    rank test then puts the runs that never got there behind every run that did."""
    return [math.inf if row.get(key) is None else float(row[key])  # type: ignore[arg-type]
            for row in rows if row["dataset"] == dataset and row["mix"] == mix]


def _claim(rows: Sequence[Mapping[str, object]], datasets: Sequence[str]) -> list[str]:
    """The paper's claim on every dataset at a glance: the combination against constant in
    generations to stop, in generations to 95 % of the reachable target (when the runs have
    it) and in hypervolume, with a count of where it is sooner, later or level."""
    combination = [c for c in study_configurations() if c.study == "combination"]
    constant_mix, best_mix = str(combination[0].mix), str(combination[1].mix)
    timed = any(row.get("ttt_median_95_generation") is not None for row in rows)
    lines = ["## The paper's claim: the combination against constant", "",
             f"The combination ({best_mix}) against constant ({constant_mix}): mean generations to stop, "
             + ("median generation reaching 95 % of the reachable target (a run that never did counts as "
                "infinitely late; 'never' when half the runs or more never did), " if timed else "")
             + f"mean hypervolume; p: Kruskal-Wallis, bold when < {ALPHA}.", ""]
    header = "| Id. | gen. to stop: constant | combination | p |"
    header += " gen. to 95 % reachable: constant | combination | p |" if timed else ""
    header += " HV: constant | combination | p |"
    lines += [header, "|" + "---|" * (header.count("|") - 1)]
    stops, reaches = _Tally(), _Tally()
    for dataset in datasets:
        base, best = (run_values(rows, dataset, m, "generations") for m in (constant_mix, best_mix))
        mean_base, mean_best = summarise(base).mean, summarise(best).mean
        p_stop = kruskal_p(base, best)
        stops.add(dataset, mean_best, mean_base, p_stop)
        cells = [f"{mean_base:.0f}", f"{mean_best:.0f}", _p(p_stop)]
        if timed:
            base_t, best_t = (_censored(rows, dataset, m, "ttt_median_95_generation") for m in (constant_mix, best_mix))
            median_base, median_best = float(np.median(base_t)), float(np.median(best_t))
            p_target = kruskal_p(base_t, best_t)
            reaches.add(dataset, median_best, median_base, p_target)
            cells += [_generation(median_base), _generation(median_best), _p(p_target)]
        hv_base, hv_best = (run_values(rows, dataset, m, "hypervolume") for m in (constant_mix, best_mix))
        cells += [_number(summarise(hv_base).mean), _number(summarise(hv_best).mean), _p(kruskal_p(hv_base, hv_best))]
        lines.append(f"| {dataset} | " + " | ".join(cells) + " |")
    lines += ["", stops.summary(f"Stops sooner on {len(stops.sooner)} of {len(datasets)} datasets")]
    if timed:
        lines.append(reaches.summary(f"Reaches 95 % of the reachable target sooner (median) on {len(reaches.sooner)} "
                                     f"of {len(datasets)}"))
    return lines + _any_mix(rows, datasets, constant_mix, timed) + [""]


def _any_mix(rows: Sequence[Mapping[str, object]], datasets: Sequence[str], constant_mix: str, timed: bool) -> list[str]:
    """Every mix that differs from constant at p < ALPHA, per dataset: in generations to stop
    (means) and, when the runs have it, in generations to 95 % of the reachable target (medians)."""
    measures = [("generations to stop", "generations", False)]
    if timed:
        measures.append(("generations to 95 % of the reachable target", "ttt_median_95_generation", True))
    lines = []
    for title, key, censored in measures:
        sooner: list[str] = []
        later: list[str] = []
        tests = 0
        for dataset in datasets:
            def values(mix: str) -> list[float]:
                return _censored(rows, dataset, mix, key) if censored else run_values(rows, dataset, mix, key)

            base = values(constant_mix)
            for mix in unique_mixes():
                if str(mix) == constant_mix:
                    continue
                mine = values(str(mix))
                p_value = kruskal_p(base, mine)
                tests += 1
                if p_value < ALPHA:
                    centre = np.median if censored else np.mean
                    ahead = float(centre(mine)) < float(centre(base))
                    (sooner if ahead else later).append(f"{dataset}: {mix} ({_number(p_value)})")
        lines.append(f"- Any mix against constant, {title}: significantly sooner on "
                     f"{'; '.join(sooner) or 'none'}; significantly later on {'; '.join(later) or 'none'} "
                     f"({tests} tests, uncorrected: about {tests * ALPHA:.0f} would fall below {ALPHA} by chance alone).")
    return lines


@dataclass
class _Tally:
    """The datasets where the combination is sooner than constant and where later (ties in
    neither), and where significantly so."""

    sooner: list[str] = field(default_factory=list)
    later: list[str] = field(default_factory=list)
    significantly_sooner: list[str] = field(default_factory=list)
    significantly_later: list[str] = field(default_factory=list)

    def add(self, dataset: str, mine: float, base: float, p_value: float) -> None:
        if mine != base:
            (self.sooner if mine < base else self.later).append(dataset)
        if p_value < ALPHA:
            (self.significantly_sooner if mine < base else self.significantly_later).append(dataset)

    def summary(self, head: str) -> str:
        """`- head (later on k; sign test p = ...); significantly sooner on ..., later on ...`:
        the sign test over datasets takes each dataset as one independent trial."""
        sign = _number(sign_test_p(len(self.sooner), len(self.later)))
        return (f"- {head} (later on {len(self.later)}; sign test p = {sign}); significantly sooner on "
                f"{_datasets(self.significantly_sooner)}, significantly later on {_datasets(self.significantly_later)}.")


def _generation(value: float) -> str:
    return "never" if math.isinf(value) else f"{value:.0f}"


def _datasets(ids: Sequence[str]) -> str:
    return ("dataset " if len(ids) == 1 else "datasets ") + ", ".join(ids) if ids else "none"


def _paper(figures: PaperFigures, key: str) -> str:
    if key == "generations":
        return f"{figures.generations:.0f} ± {figures.generations_std:.0f}"
    return f"{_number(figures.hypervolume)} ± {_number(figures.hypervolume_std)}"


def _next_to_the_paper(rows: Sequence[Mapping[str, object]], datasets: Sequence[str], constant_mix: str,
                       best_mix: str) -> list[str]:
    """Table 5 with the paper's figures beside ours, for the bundled datasets (the paper's ids)."""
    ids = {}
    for row in rows:
        number = paper_dataset(str(row["dataset"]), str(row.get("mission_file", "")))
        if number is not None:
            ids[str(row["dataset"])] = number
    if not ids:
        return []
    lines = ["", "## Next to the paper (its Tables 2 and 5)", "",
             "The paper's figures are on its own missions, fronts and normalisation: compare directions "
             "(which mix is ahead, by how much in its spread), not values. p: Kruskal-Wallis, combination against "
             "constant (ours).", "",
             "| Id. | HV const. (paper) | HV const. (ours) | HV comb. (paper) | HV comb. (ours) | p HV "
             "| gen. const. (paper) | gen. const. (ours) | gen. comb. (paper) | gen. comb. (ours) | p gen. "
             "| first valid gen. const. / comb. (ours) |",
             "|" + "---|" * 12]
    for dataset in datasets:
        if dataset not in ids:
            continue
        cells = []
        for key in ("hypervolume", "generations"):
            base, best = (run_values(rows, dataset, mix, key) for mix in (constant_mix, best_mix))
            whole = key == "generations"
            cells += [_paper(CONSTANT[ids[dataset]], key), _mean_std(base, whole=whole),
                      _paper(COMBINATION[ids[dataset]], key), _mean_std(best, whole=whole), _p(kruskal_p(base, best))]
        first = [_mean_std(run_values(rows, dataset, mix, "first_valid_generation"), whole=True)
                 for mix in (constant_mix, best_mix)]
        lines.append(f"| {ids[dataset]} | " + " | ".join(cells) + f" | {first[0]} / {first[1]} |")
    return lines
