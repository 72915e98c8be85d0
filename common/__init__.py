"""The pure mission planning core, one concern per subpackage (dependencies point down the list):

- `mission`: the mission and its plans as data;
- `geometry`: the local plane, no-fly zones, routes, terrain, viewsheds;
- `files`: mission and plan files, validation;
- `search`: the weighted generator, variation, NSGA-II, Pareto and hypervolume;
- `fitness`: leg tables, the compiled CSP kernel, the evaluator, trajectories;
- `bus`: keys, wire messages and Zenoh configurations of the island model;
- `reports`: output files, GeoJSON, statistics, the choice of plans.

At the root: `errors` (the project's exceptions), `arrays` (read-only arrays) and `jit` (numba's
`njit` with a cache keyed on every compiled module). Nothing here imports zenoh or typer
(CONTRIBUTING.md, "Architecture").
"""
