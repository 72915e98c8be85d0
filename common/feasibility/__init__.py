"""CP-SAT over the plan's combinatorial core: whether any plan can be valid, and seed plans for
generation 0 (issue 20 item 4; docs/MODEL.md, "The constraint-programming seed"). OR-Tools is
imported only when a check or a seed runs."""
from common.feasibility.check import Feasibility, FeasibilityReport, check_feasibility
from common.feasibility.seed import SeedResult, seed_plans

__all__ = ["Feasibility", "FeasibilityReport", "SeedResult", "check_feasibility", "seed_plans"]
