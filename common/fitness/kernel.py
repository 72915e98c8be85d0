"""The compiled CSP fitness of one plan (docs/MODEL.md "How a plan flies", "Constraints", "Objectives").

Pure functions of (`KernelTables`, genome arrays) compiled with numba: the schedule by
difference-constraint propagation, every constraint family counted per instance, and the
seven objectives with the four risk factors on sampled trajectories. `common.fitness.evaluator` is the
Python face of this module.
"""
from __future__ import annotations

import math

import numpy as np

from common.geometry.horizon import horizon_visible
from common.jit import njit, njit_nogil
from common.geometry.terrain import grid_elevation_ft

# Constraint families, in `common.fitness.evaluator.FAMILIES` order.
SENSOR, TEMPORAL, VEHICLE, GCS_TYPE, GCS_CAPACITY, GCS_RANGE = 0, 1, 2, 3, 4, 5
PATH, ALTITUDE, GROUND, SEPARATION, FUEL, FLIGHT_TIME, RANGE = 6, 7, 8, 9, 10, 11, 12
N_FAMILIES = 13
# Objectives, in `common.fitness.evaluator.OBJECTIVES` order.
COST, MAKESPAN, RISK, UAVS, FUEL_KG, FLIGHT_TIME_S, DISTANCE = 0, 1, 2, 3, 4, 5, 6
N_OBJECTIVES = 7
# Allen relations, in `common.mission.model.Relation` order.
BEFORE, MEETS, OVERLAPS, STARTS, DURING, FINISHES, EQUALS = 0, 1, 2, 3, 4, 5, 6
# What a UAV is doing on a trajectory segment.
FLYING, PERFORMING, WAITING = 0, 1, 2

EPS_S = 1e-6  # time tolerance of the schedule (s)
GAP_S = 1.0  # strict inequalities of the Allen relations hold with this gap (docs/MODEL.md)
FEET_PER_NM = 6076.12
# Columns of a violation log row (docs/MODEL.md section 5): one row per violation instance.
# `which`: the dependency's index for temporal relations and vehicle dependencies, -1 for a
# task's window, -2 for a schedule that never settles; -1 elsewhere. Indices are -1 where
# the instance names no task, UAV or GCS (a leg's base end is -1 too).
(LOG_FAMILY, LOG_WHICH, LOG_TASK_A, LOG_TASK_B, LOG_UAV_A, LOG_UAV_B, LOG_GCS, LOG_BOUND, LOG_VALUE,
 LOG_AMOUNT, LOG_AT_S) = range(11)
LOG_COLUMNS = 11
WINDOW, UNSETTLED = -1, -2


@njit
def _add_edge(e_from, e_to, e_w, n, a, b, w):
    e_from[n] = a
    e_to[n] = b
    e_w[n] = w
    return n + 1


@njit
def _relation_holds(rel, sa, ea, sb, eb):
    if rel == BEFORE:
        return sb >= ea - EPS_S
    if rel == MEETS:
        return abs(sb - ea) <= EPS_S
    if rel == OVERLAPS:
        return sb >= sa + GAP_S - EPS_S and ea >= sb + GAP_S - EPS_S and eb >= ea + GAP_S - EPS_S
    if rel == STARTS:
        return abs(sa - sb) <= EPS_S
    if rel == DURING:
        return sa >= sb - EPS_S and eb >= ea - EPS_S
    if rel == FINISHES:
        return abs(ea - eb) <= EPS_S
    return abs(sa - sb) <= EPS_S and abs(ea - eb) <= EPS_S


@njit
def _log(log, n_log, family, which, task_a, task_b, uav_a, uav_b, g, bound, value, amount, at_s):
    """Append one violation instance to `log` (L, LOG_COLUMNS) if it has room; `n_log` (1,)
    counts the instances whether or not they fit. A batch evaluation passes None for both:
    numba then compiles every call away (a call that may write memory, even one that writes
    nothing, kept the plan's hot loops from holding their values: evaluation at half speed)."""
    if log is None:
        return
    i = n_log[0]
    if i < log.shape[0]:
        row = log[i]
        row[LOG_FAMILY] = family
        row[LOG_WHICH] = which
        row[LOG_TASK_A] = task_a
        row[LOG_TASK_B] = task_b
        row[LOG_UAV_A] = uav_a
        row[LOG_UAV_B] = uav_b
        row[LOG_GCS] = g
        row[LOG_BOUND] = bound
        row[LOG_VALUE] = value
        row[LOG_AMOUNT] = amount
        row[LOG_AT_S] = at_s
    n_log[0] = i + 1


@njit
def _relation_shortfall(rel, sa, ea, sb, eb):
    """(s, bound, value) of a relation that does not hold: by how much its worst condition
    fails, and the two instants that condition compares (what it needs, what it has)."""
    if rel == BEFORE or rel == MEETS:
        return abs(ea - sb), ea, sb
    if rel == OVERLAPS:
        worst, bound, value = sa + GAP_S - sb, sa + GAP_S, sb
        if sb + GAP_S - ea > worst:
            worst, bound, value = sb + GAP_S - ea, sb + GAP_S, ea
        if ea + GAP_S - eb > worst:
            worst, bound, value = ea + GAP_S - eb, ea + GAP_S, eb
        return worst, bound, value
    if rel == STARTS:
        return abs(sa - sb), sa, sb
    if rel == DURING:
        if sb - sa >= ea - eb:
            return sb - sa, sb, sa
        return ea - eb, ea, eb
    if rel == FINISHES:
        return abs(ea - eb), ea, eb
    if abs(sa - sb) >= abs(ea - eb):  # EQUALS
        return abs(sa - sb), sa, sb
    return abs(ea - eb), ea, eb


@njit
def schedule(tb, assign, prof, order, start, end, seq, seq_len, log, n_log):
    """Earliest start times (T,) written into `start`/`end`; returns (consistent, temporal
    count, temporal amount s), each broken relation and window logged into `log`.

    Lower bounds (take-off at 0 + first leg, window earliest starts) are propagated through
    the difference constraints of the UAVs' sequences and the time dependencies to a fixed
    point, Bellman-Ford style, for at most T + 1 passes (docs/MODEL.md, Times).
    """
    n_t = tb.n_tasks
    n_u = tb.n_uavs
    base = n_t
    k = np.zeros(n_t, np.int64)
    for t in range(n_t):
        for u in range(n_u):
            if assign[t, u]:
                k[t] += 1
    dur = np.empty(n_t)
    for t in range(n_t):
        dur[t] = tb.task_duration_s[t] / max(k[t], 1)
    for u in range(n_u):
        seq_len[u] = 0
    for i in range(n_t):
        t = order[i]
        for u in range(n_u):
            if assign[t, u]:
                seq[u, seq_len[u]] = t
                seq_len[u] += 1
    for t in range(n_t):
        start[t] = max(0.0, tb.task_window_lo_s[t])
    n_dep = tb.dep_a.shape[0]
    max_edges = n_t * n_u + 4 * n_dep + 1
    e_from = np.empty(max_edges, np.int64)
    e_to = np.empty(max_edges, np.int64)
    e_w = np.empty(max_edges)
    n_e = 0
    for u in range(n_u):
        if seq_len[u] == 0:
            continue
        first = seq[u, 0]
        arrival = tb.leg_time_s[u, base, first, prof[first, u]]
        if arrival > start[first]:
            start[first] = arrival
        for i in range(1, seq_len[u]):
            a = seq[u, i - 1]
            b = seq[u, i]
            n_e = _add_edge(e_from, e_to, e_w, n_e, a, b, dur[a] + tb.leg_time_s[u, a, b, prof[b, u]])
    for d in range(n_dep):
        a = tb.dep_a[d]
        b = tb.dep_b[d]
        rel = tb.dep_relation[d]
        da = dur[a]
        db = dur[b]
        if rel == BEFORE:
            n_e = _add_edge(e_from, e_to, e_w, n_e, a, b, da)
        elif rel == MEETS:
            n_e = _add_edge(e_from, e_to, e_w, n_e, a, b, da)
            n_e = _add_edge(e_from, e_to, e_w, n_e, b, a, -da)
        elif rel == OVERLAPS:
            n_e = _add_edge(e_from, e_to, e_w, n_e, a, b, GAP_S)
            n_e = _add_edge(e_from, e_to, e_w, n_e, b, a, GAP_S - da)
            n_e = _add_edge(e_from, e_to, e_w, n_e, a, b, da - db + GAP_S)
        elif rel == STARTS:
            n_e = _add_edge(e_from, e_to, e_w, n_e, a, b, 0.0)
            n_e = _add_edge(e_from, e_to, e_w, n_e, b, a, 0.0)
        elif rel == DURING:
            n_e = _add_edge(e_from, e_to, e_w, n_e, b, a, 0.0)
            n_e = _add_edge(e_from, e_to, e_w, n_e, a, b, da - db)
        elif rel == FINISHES:
            n_e = _add_edge(e_from, e_to, e_w, n_e, a, b, da - db)
            n_e = _add_edge(e_from, e_to, e_w, n_e, b, a, db - da)
        else:  # EQUALS
            n_e = _add_edge(e_from, e_to, e_w, n_e, a, b, 0.0)
            n_e = _add_edge(e_from, e_to, e_w, n_e, b, a, 0.0)
            n_e = _add_edge(e_from, e_to, e_w, n_e, a, b, da - db)
            n_e = _add_edge(e_from, e_to, e_w, n_e, b, a, db - da)
    consistent = n_e == 0
    if not consistent:
        for _ in range(n_t + 1):
            changed = False
            for e in range(n_e):
                candidate = start[e_from[e]] + e_w[e]
                if candidate > start[e_to[e]] + EPS_S:
                    start[e_to[e]] = candidate
                    changed = True
            if not changed:
                consistent = True
                break
    for t in range(n_t):
        end[t] = start[t] + dur[t]
    broken = 0
    amount = 0.0
    for d in range(n_dep):
        a = tb.dep_a[d]
        b = tb.dep_b[d]
        if not _relation_holds(tb.dep_relation[d], start[a], end[a], start[b], end[b]):
            broken += 1
            short, bound, value = _relation_shortfall(tb.dep_relation[d], start[a], end[a], start[b], end[b])
            amount += short
            _log(log, n_log, TEMPORAL, d, a, b, -1, -1, -1, bound, value, short, -1.0)
    for t in range(n_t):
        if end[t] > tb.task_window_hi_s[t] + EPS_S:
            broken += 1
            late = end[t] - tb.task_window_hi_s[t]
            amount += late
            _log(log, n_log, TEMPORAL, WINDOW, t, -1, -1, -1, -1, tb.task_window_hi_s[t], end[t], late, -1.0)
    if not consistent and broken == 0:
        broken = 1  # the UAVs' own sequences contradict each other (a cycle through shared tasks)
        # Its amount: the largest move a further propagation pass would still make (a dry pass).
        moved_s = 0.0
        moved_task = -1
        for e in range(n_e):
            move = start[e_from[e]] + e_w[e] - start[e_to[e]]
            if move > moved_s:
                moved_s = move
                moved_task = e_to[e]
        amount = moved_s
        _log(log, n_log, TEMPORAL, UNSETTLED, moved_task, -1, -1, -1, -1, 0.0, moved_s, moved_s, -1.0)
    return consistent, broken, amount


@njit
def _append_leg(tb, u, a, b, p, t0, wt, wx, wy, wz, wk, wtask, wg, n):
    if n > 0 and t0 < wt[n - 1]:
        t0 = wt[n - 1]  # keeps the trajectory's clock monotone in inconsistent schedules
    first = tb.leg_wp_start[u, a, b, p]
    count = tb.leg_wp_count[u, a, b, p]
    for i in range(count):
        wt[n] = t0 + tb.wp_t[first + i]
        wx[n] = tb.wp_x[first + i]
        wy[n] = tb.wp_y[first + i]
        wz[n] = tb.wp_z[first + i]
        wk[n] = FLYING
        wtask[n] = -1
        wg[n] = not tb.leg_clear[u, a, b, p]
        n += 1
    return n


@njit
def _append_point(wt, wx, wy, wz, wk, wtask, wg, n, t, x, y, z, kind, task, check_ground):
    if n > 0 and t < wt[n - 1]:
        t = wt[n - 1]
    wt[n] = t
    wx[n] = x
    wy[n] = y
    wz[n] = z
    wk[n] = kind
    wtask[n] = task
    wg[n] = check_ground
    return n + 1


@njit
def evaluate_plan(tb, assign, prof, sensor, order, gcs, ret, objectives, violations, amounts, log, n_log,
                  start, end, depart, takeoff, landing, fuel_used, risk_factors):
    """Evaluate one plan into `objectives` (7,), `violations` (13,) counts and `amounts` (13,)
    in each family's unit (docs/MODEL.md section 5); every instance into `log` (L, LOG_COLUMNS)
    as far as it has rows, `n_log` (1,) their number (both None: no log, as in `evaluate_batch`).

    Genes: assign (T, U) bool, prof (T, U), sensor (T, U), order (T,), gcs (U,), ret (U,).
    Detail outputs: start, end (T,) s; depart (T, U) s (-1 where not assigned); takeoff,
    landing (U,) s and fuel_used (U,) kg (0 for unused UAVs); risk_factors (4,) % (low fuel,
    near ground, out of line of sight, near others). Risk is computed for valid plans only and
    is NaN otherwise (docs/MODEL.md: objectives are for valid plans).
    """
    n_t = tb.n_tasks
    n_u = tb.n_uavs
    n_g = tb.n_gcs
    n_s = tb.sensor_ok.shape[2]
    base = n_t
    for f in range(N_FAMILIES):
        violations[f] = 0
        amounts[f] = 0.0
    if n_log is not None:
        n_log[0] = 0
    seq = np.empty((n_u, max(n_t, 1)), np.int64)
    seq_len = np.zeros(n_u, np.int64)
    consistent, broken, late_s = schedule(tb, assign, prof, order, start, end, seq, seq_len, log, n_log)
    violations[TEMPORAL] = broken
    amounts[TEMPORAL] = late_s

    for t in range(n_t):
        nobody = True
        for u in range(n_u):
            depart[t, u] = -1.0
            if not assign[t, u]:
                continue
            nobody = False
            s = sensor[t, u]
            if s < 0 or s >= n_s or not tb.sensor_ok[t, u, s]:
                violations[SENSOR] += 1
                amounts[SENSOR] += 1.0
                _log(log, n_log, SENSOR, s, t, -1, u, -1, -1, 0.0, 0.0, 1.0, -1.0)
            if tb.task_altitude_ft[t, u] > tb.uav_max_altitude_ft[u]:
                violations[ALTITUDE] += 1
                above = tb.task_altitude_ft[t, u] - tb.uav_max_altitude_ft[u]
                amounts[ALTITUDE] += above
                _log(log, n_log, ALTITUDE, -1, t, -1, u, -1, -1, tb.uav_max_altitude_ft[u],
                     tb.task_altitude_ft[t, u], above, -1.0)
        if nobody:
            violations[SENSOR] += 1  # a task nobody performs: no sensor does it
            amounts[SENSOR] += 1.0
            _log(log, n_log, SENSOR, -1, t, -1, -1, -1, -1, 0.0, 0.0, 1.0, -1.0)

    for d in range(tb.vdep_a.shape[0]):
        both = False
        for u in range(n_u):
            if assign[tb.vdep_a[d], u] and assign[tb.vdep_b[d], u]:
                both = True
        if both == (tb.vdep_relation[d] == 1):
            violations[VEHICLE] += 1
            amounts[VEHICLE] += 1.0
            _log(log, n_log, VEHICLE, d, tb.vdep_a[d], tb.vdep_b[d], -1, -1, -1, 0.0, 0.0, 1.0, -1.0)

    per_gcs = np.zeros(max(n_g, 1), np.int64)
    for u in range(n_u):
        if seq_len[u] > 0:
            if not tb.gcs_accepts[u, gcs[u]]:
                violations[GCS_TYPE] += 1
                amounts[GCS_TYPE] += 1.0
                _log(log, n_log, GCS_TYPE, -1, -1, -1, u, -1, gcs[u], 0.0, 0.0, 1.0, -1.0)
            per_gcs[gcs[u]] += 1
    for g in range(n_g):
        if per_gcs[g] > tb.gcs_max_uavs[g]:
            violations[GCS_CAPACITY] += 1
            over = float(per_gcs[g] - tb.gcs_max_uavs[g])
            amounts[GCS_CAPACITY] += over
            _log(log, n_log, GCS_CAPACITY, -1, -1, -1, -1, -1, g, float(tb.gcs_max_uavs[g]), float(per_gcs[g]),
                 over, -1.0)

    # Per-UAV flight: legs, tasks, waits; and the trajectory as time-stamped 3-D waypoints.
    width = 2
    for u in range(n_u):
        need = (seq_len[u] + 1) * tb.max_leg_wp + seq_len[u] * (max(tb.max_task_wp, 2) + 2)
        if need > width:
            width = need
    wt = np.empty((n_u, width))
    wx = np.empty((n_u, width))
    wy = np.empty((n_u, width))
    wz = np.empty((n_u, width))
    wk = np.empty((n_u, width), np.int64)
    wtask = np.empty((n_u, width), np.int64)
    wg = np.zeros((n_u, width), np.bool_)  # the segment from this waypoint may dip under the terrain
    n_wp = np.zeros(n_u, np.int64)
    climb_end = np.zeros(n_u)
    descent_start = np.zeros(n_u)
    cost = 0.0
    total_fuel = 0.0
    total_time = 0.0
    total_dist = 0.0
    makespan = 0.0
    n_used = 0
    for u in range(n_u):
        takeoff[u] = 0.0
        landing[u] = 0.0
        fuel_used[u] = 0.0
        if seq_len[u] == 0:
            continue
        n_used += 1
        first = seq[u, 0]
        p = prof[first, u]
        leg = tb.leg_time_s[u, base, first, p]
        t_off = start[first] - leg
        depart[first, u] = t_off
        fuel = tb.leg_fuel_kg[u, base, first, p]
        dist = tb.leg_dist_nm[u, base, first, p]
        if not tb.leg_ok[u, base, first, p]:
            violations[PATH] += 1
            amounts[PATH] += 1.0
            _log(log, n_log, PATH, -1, -1, first, u, -1, -1, 0.0, 0.0, 1.0, -1.0)
        climb_end[u] = t_off + tb.leg_climb_end_s[u, base, first, p]
        n = _append_leg(tb, u, base, first, p, t_off, wt[u], wx[u], wy[u], wz[u], wk[u], wtask[u], wg[u], 0)
        sensor_cost = 0.0
        for i in range(seq_len[u]):
            t = seq[u, i]
            d_t = end[t] - start[t]
            s = sensor[t, u]
            s_fuel = 0.0
            if 0 <= s < n_s:
                s_fuel = tb.sensor_fuel_kg_h[u, s]
                sensor_cost += tb.sensor_cost_per_h[u, s] * d_t / 3600.0
            fuel += (tb.task_fuel_kg_h[u] + s_fuel) * d_t / 3600.0
            if not tb.task_path_ok[t]:
                violations[PATH] += 1  # the task's own line enters a no-fly zone
            dist += tb.task_speed_kn[u] * d_t / 3600.0
            z_task = tb.task_altitude_ft[t, u]
            p0 = tb.task_path_start[t]
            pc = tb.task_path_count[t]
            if pc == 1:
                n = _append_point(wt[u], wx[u], wy[u], wz[u], wk[u], wtask[u], wg[u], n,
                                  start[t], tb.tp_x[p0], tb.tp_y[p0], z_task, PERFORMING, t, not tb.task_clear[t, u])
                n = _append_point(wt[u], wx[u], wy[u], wz[u], wk[u], wtask[u], wg[u], n,
                                  end[t], tb.tp_x[p0], tb.tp_y[p0], z_task, PERFORMING, t, not tb.task_clear[t, u])
            else:
                for j in range(pc):
                    n = _append_point(wt[u], wx[u], wy[u], wz[u], wk[u], wtask[u], wg[u], n,
                                      start[t] + tb.tp_frac[p0 + j] * d_t, tb.tp_x[p0 + j],
                                      tb.tp_y[p0 + j], z_task, PERFORMING, t, not tb.task_clear[t, u])
            x_exit = tb.tp_x[p0 + pc - 1]
            y_exit = tb.tp_y[p0 + pc - 1]
            if i + 1 < seq_len[u]:
                nxt = seq[u, i + 1]
                p = prof[nxt, u]
                leg = tb.leg_time_s[u, t, nxt, p]
                dep = start[nxt] - leg
                if dep < end[t]:
                    dep = end[t]  # only in an inconsistent schedule
                depart[nxt, u] = dep
                wait = dep - end[t]
                if wait > 0.0:
                    fuel += tb.task_fuel_kg_h[u] * wait / 3600.0
                    n = _append_point(wt[u], wx[u], wy[u], wz[u], wk[u], wtask[u], wg[u], n,
                                      end[t], x_exit, y_exit, z_task, WAITING, t, True)
                fuel += tb.leg_fuel_kg[u, t, nxt, p]
                dist += tb.leg_dist_nm[u, t, nxt, p]
                if not tb.leg_ok[u, t, nxt, p]:
                    violations[PATH] += 1
                    amounts[PATH] += 1.0
                    _log(log, n_log, PATH, -1, t, nxt, u, -1, -1, 0.0, 0.0, 1.0, -1.0)
                n = _append_leg(tb, u, t, nxt, p, dep, wt[u], wx[u], wy[u], wz[u], wk[u], wtask[u], wg[u], n)
            else:
                p = ret[u]
                fuel += tb.leg_fuel_kg[u, t, base, p]
                dist += tb.leg_dist_nm[u, t, base, p]
                if not tb.leg_ok[u, t, base, p]:
                    violations[PATH] += 1
                    amounts[PATH] += 1.0
                    _log(log, n_log, PATH, -1, t, -1, u, -1, -1, 0.0, 0.0, 1.0, -1.0)
                descent_start[u] = end[t] + tb.leg_descent_start_s[u, t, base, p]
                landing[u] = end[t] + tb.leg_time_s[u, t, base, p]
                n = _append_leg(tb, u, t, base, p, end[t], wt[u], wx[u], wy[u], wz[u], wk[u], wtask[u], wg[u], n)
        n_wp[u] = n
        takeoff[u] = t_off
        fuel_used[u] = fuel
        flight_s = landing[u] - t_off
        if fuel > tb.uav_fuel_kg[u]:
            violations[FUEL] += 1
            amounts[FUEL] += fuel - tb.uav_fuel_kg[u]
            _log(log, n_log, FUEL, -1, -1, -1, u, -1, -1, tb.uav_fuel_kg[u], fuel, fuel - tb.uav_fuel_kg[u], -1.0)
        if flight_s > tb.uav_max_flight_time_s[u]:
            violations[FLIGHT_TIME] += 1
            over_s = flight_s - tb.uav_max_flight_time_s[u]
            amounts[FLIGHT_TIME] += over_s
            _log(log, n_log, FLIGHT_TIME, -1, -1, -1, u, -1, -1, tb.uav_max_flight_time_s[u], flight_s, over_s, -1.0)
        if dist > tb.uav_range_nm[u]:
            violations[RANGE] += 1
            amounts[RANGE] += dist - tb.uav_range_nm[u]
            _log(log, n_log, RANGE, -1, -1, -1, u, -1, -1, tb.uav_range_nm[u], dist, dist - tb.uav_range_nm[u], -1.0)
        cost += tb.uav_cost_per_h[u] * flight_s / 3600.0 + sensor_cost
        total_fuel += fuel
        total_time += flight_s
        total_dist += dist
        if landing[u] > makespan:
            makespan = landing[u]

    objectives[COST] = cost
    objectives[MAKESPAN] = makespan
    objectives[UAVS] = n_used
    objectives[FUEL_KG] = total_fuel
    objectives[FLIGHT_TIME_S] = total_time
    objectives[DISTANCE] = total_dist
    objectives[RISK] = np.nan
    _sampled_checks(tb, gcs, seq_len, n_wp, wt, wx, wy, wz, wk, wtask, wg, takeoff, landing,
                    climb_end, descent_start, fuel_used, makespan, violations, amounts, log, n_log,
                    objectives, risk_factors)


@njit
def _airborne_samples(takeoff, landing, dt):
    """First and last sample index strictly between take-off and landing."""
    return int(math.floor(takeoff / dt)) + 1, int(math.ceil(landing / dt)) - 1


@njit
def _locate(wt_u, n_wp, ptr, tau):
    """Advance `ptr` to the segment [wt[ptr], wt[ptr + 1]) that holds instant tau."""
    while ptr < n_wp - 2 and wt_u[ptr + 1] <= tau:
        ptr += 1
    return ptr


@njit
def _state(wt_u, wx_u, wy_u, wz_u, wk_u, wtask_u, ptr, tau):
    """(x, y, z, activity, task) at instant tau on segment ptr.

    At the instant a task or a wait ends the UAV still counts as doing it."""
    span = wt_u[ptr + 1] - wt_u[ptr]
    f = 0.0
    if span > 0.0:
        f = min(1.0, max(0.0, (tau - wt_u[ptr]) / span))
    x = wx_u[ptr] + f * (wx_u[ptr + 1] - wx_u[ptr])
    y = wy_u[ptr] + f * (wy_u[ptr + 1] - wy_u[ptr])
    z = wz_u[ptr] + f * (wz_u[ptr + 1] - wz_u[ptr])
    label = ptr
    if tau == wt_u[ptr] and ptr > 0 and wk_u[ptr - 1] != FLYING:
        label = ptr - 1
    return x, y, z, wk_u[label], wtask_u[label]


@njit
def _sample_span(wt_u, n_wp, i, k0, k1, dt):
    """The samples ka..kb that segment i of a trajectory owns (none when ka > kb)."""
    # int(): integer types fixed under numba
    ka = max(k0, int(math.ceil(wt_u[i] / dt)))  # noqa: RUF046
    if i == n_wp - 2:
        kb = min(k1, int(math.floor(wt_u[i + 1] / dt)))  # noqa: RUF046
    else:
        kb = min(k1, int(math.ceil(wt_u[i + 1] / dt)) - 1)  # noqa: RUF046
    return ka, kb


@njit
def _uav_sample_worst(tb, g, wt_u, wx_u, wy_u, wz_u, wk_u, wtask_u, wg_u, n_wp, k0, k1, dt, worst):
    """GCS range and ground over the airborne samples k0..k1 of one UAV, decided and measured
    in one walk of its segments: into worst (7,) the GCS range's (broken 0/1, furthest
    distance NM, its instant s) and the ground's (broken 0/1, ft below the terrain at the
    deepest sample, terrain ft, altitude ft); returns the deepest sample's instant s.

    The distance to the GCS along a straight segment is convex, so its largest value over the
    segment's samples is at the first or the last of them; the range is broken when that
    furthest sample is beyond it. A segment not checked for the ground (`wg_u`), or lying above
    the highest terrain, needs no terrain look-up; once the ground is broken, neither does one
    that cannot hold a deeper sample than the deepest so far. A horizontally still segment is
    read at one sample; when it owns none (ka > kb) that sample, its next segment's, counts
    for the depth only (as the kernel has always measured it), not for the count.
    """
    gx = tb.gcs_x[g]
    gy = tb.gcs_y[g]
    far = -1.0
    far_s = -1.0
    ground_broken = False
    deepest = 0.0
    terrain_at = 0.0
    z_at = 0.0
    deep_s = -1.0
    for i in range(n_wp - 1):
        if wt_u[i + 1] <= wt_u[i]:
            continue
        ka, kb = _sample_span(wt_u, n_wp, i, k0, k1, dt)
        if ka <= kb:
            for k in (ka, kb):
                x, y, _, _, _ = _state(wt_u, wx_u, wy_u, wz_u, wk_u, wtask_u, i, k * dt)
                distance = math.hypot(x - gx, y - gy)
                if distance > far:
                    far = distance
                    far_s = k * dt
        if not wg_u[i] or tb.terrain_max_ft - min(wz_u[i], wz_u[i + 1]) <= (deepest if ground_broken else 0.0):
            continue
        still = wx_u[i] == wx_u[i + 1] and wy_u[i] == wy_u[i + 1] and wz_u[i] == wz_u[i + 1]
        last = ka if still else kb
        for k in range(ka, last + 1):
            x, y, z, _, _ = _state(wt_u, wx_u, wy_u, wz_u, wk_u, wtask_u, i, k * dt)
            if z >= tb.terrain_max_ft:
                continue
            terrain = grid_elevation_ft(tb.terrain_grid_ft, tb.terrain_x0, tb.terrain_y0, tb.terrain_dx,
                                        tb.terrain_dy, x, y)
            if z < terrain - 1e-6:
                if ka <= kb:
                    ground_broken = True
                if terrain - z > deepest:
                    deepest = terrain - z
                    terrain_at = terrain
                    z_at = z
                    deep_s = k * dt
    worst[0] = 1.0 if far > tb.gcs_range_nm[g] else 0.0
    worst[1] = far
    worst[2] = far_s
    worst[3] = 1.0 if ground_broken else 0.0
    worst[4] = deepest
    worst[5] = terrain_at
    worst[6] = z_at
    return deep_s


@njit
def _position(wt_u, wx_u, wy_u, wz_u, seg, tau):
    span = wt_u[seg + 1] - wt_u[seg]
    f = 0.0
    if span > 0.0:
        f = min(1.0, max(0.0, (tau - wt_u[seg]) / span))
    return (wx_u[seg] + f * (wx_u[seg + 1] - wx_u[seg]), wy_u[seg] + f * (wy_u[seg + 1] - wy_u[seg]),
            wz_u[seg] + f * (wz_u[seg + 1] - wz_u[seg]))


CHUNK_SEGMENTS = 4  # segments per bounding box in the pairwise separation check


@njit
def _chunk_boxes(wt_u, wx_u, wy_u, n_wp, boxes):
    """Bounding box and time span of every CHUNK_SEGMENTS consecutive segments of a
    trajectory, into boxes (C, 6): x_min, x_max, y_min, y_max, t_start, t_end. Returns C."""
    n_seg = n_wp - 1
    n_chunks = (n_seg + CHUNK_SEGMENTS - 1) // CHUNK_SEGMENTS
    for c in range(n_chunks):
        first = c * CHUNK_SEGMENTS
        last = min(first + CHUNK_SEGMENTS, n_seg)  # last waypoint of the chunk
        x_min = x_max = wx_u[first]
        y_min = y_max = wy_u[first]
        for w in range(first + 1, last + 1):
            x_min = min(x_min, wx_u[w])
            x_max = max(x_max, wx_u[w])
            y_min = min(y_min, wy_u[w])
            y_max = max(y_max, wy_u[w])
        boxes[c, 0] = x_min
        boxes[c, 1] = x_max
        boxes[c, 2] = y_min
        boxes[c, 3] = y_max
        boxes[c, 4] = wt_u[first]
        boxes[c, 5] = wt_u[last]
    return n_chunks


@njit
def _pair_closest(closest, dt, k_start, k_end, boxes_i, n_ci, boxes_j, n_cj,
                  wt_i, wx_i, wy_i, wz_i, wk_i, wtask_i, n_i, wt_j, wx_j, wy_j, wz_j, wk_j, wtask_j, n_j):
    """Into closest (2,), set by the caller to (threshold NM, -1): the 3-D distance NM and
    instant s of two UAVs at their closest common airborne sample in k_start..k_end under the
    threshold (unchanged if none is under it), leaving out the samples at which both perform,
    or both wait after, the same task.

    Chunks of a few segments whose bounding boxes lie further apart than the closest distance
    so far over overlapping times are skipped whole; the rest go to `_windows_closest`. The
    threshold shrinks to the closest sample found so far, so the result is the smallest
    distance over every sample, and the pair breaks the separation exactly when one is found.
    """
    t_lo = k_start * dt
    t_hi = k_end * dt
    ci = 0
    cj = 0
    while ci < n_ci and cj < n_cj:
        s0 = max(max(boxes_i[ci, 4], boxes_j[cj, 4]), t_lo)
        s1 = min(min(boxes_i[ci, 5], boxes_j[cj, 5]), t_hi)
        if s0 > t_hi:
            break
        limit = closest[0]
        apart = (boxes_i[ci, 0] - boxes_j[cj, 1] >= limit or boxes_j[cj, 0] - boxes_i[ci, 1] >= limit
                 or boxes_i[ci, 2] - boxes_j[cj, 3] >= limit or boxes_j[cj, 2] - boxes_i[ci, 3] >= limit)
        if s0 <= s1 and not apart:
            a = _locate(wt_i, n_i, ci * CHUNK_SEGMENTS, s0)
            b = _locate(wt_j, n_j, cj * CHUNK_SEGMENTS, s0)
            _windows_closest(closest, dt, s0, s1, a, b, wt_i, wx_i, wy_i, wz_i, wk_i, wtask_i, n_i,
                             wt_j, wx_j, wy_j, wz_j, wk_j, wtask_j, n_j)
        if boxes_i[ci, 5] <= boxes_j[cj, 5]:
            ci += 1
        else:
            cj += 1


@njit
def _windows_closest(closest, dt, t_lo, t_hi, a, b, wt_i, wx_i, wy_i, wz_i, wk_i, wtask_i, n_i,
                     wt_j, wx_j, wy_j, wz_j, wk_j, wtask_j, n_j):
    """`_pair_closest` over the instants t_lo..t_hi, from segments a and b: lowers closest[0]
    (NM) to every closer sample it meets, with closest[1] its instant s.

    The two trajectories are walked segment against segment: on a time window where both move
    along straight segments their offset moves along a straight line, so its smallest length
    over the window's samples is found exactly; only windows where that length is under
    closest[0] have their samples checked one by one."""
    p_i = a
    p_j = b
    while True:
        s0 = max(max(wt_i[a], wt_j[b]), t_lo)
        s1 = min(min(wt_i[a + 1], wt_j[b + 1]), t_hi)
        if s0 > t_hi:
            return
        ka = int(math.ceil(s0 / dt))  # noqa: RUF046
        kb = int(math.floor(s1 / dt))  # noqa: RUF046
        if ka <= kb:
            # Both doing the same task (or waiting after it) all along: exempt, but for an
            # instant at a segment's very start, which may still belong to the previous one.
            exempt = wk_i[a] != FLYING and wk_i[a] == wk_j[b] and wtask_i[a] == wtask_j[b]
            if exempt:
                if ka * dt != wt_i[a] and ka * dt != wt_j[b]:
                    ka = kb + 1
                else:
                    kb = ka
        if ka <= kb:
            xa_i, ya_i, za_i = _position(wt_i, wx_i, wy_i, wz_i, a, ka * dt)
            xa_j, ya_j, za_j = _position(wt_j, wx_j, wy_j, wz_j, b, ka * dt)
            xb_i, yb_i, zb_i = _position(wt_i, wx_i, wy_i, wz_i, a, kb * dt)
            xb_j, yb_j, zb_j = _position(wt_j, wx_j, wy_j, wz_j, b, kb * dt)
            r0x, r0y, r0z = xa_i - xa_j, ya_i - ya_j, (za_i - za_j) / FEET_PER_NM
            dx, dy = (xb_i - xb_j) - r0x, (yb_i - yb_j) - r0y
            dz = (zb_i - zb_j) / FEET_PER_NM - r0z
            length2 = dx * dx + dy * dy + dz * dz
            f = 0.0
            if length2 > 0.0:
                f = min(1.0, max(0.0, -(r0x * dx + r0y * dy + r0z * dz) / length2))
            gx, gy, gz = r0x + f * dx, r0y + f * dy, r0z + f * dz
            if math.sqrt(gx * gx + gy * gy + gz * gz) < closest[0]:
                for k in range(ka, kb + 1):
                    tau = k * dt
                    p_i = _locate(wt_i, n_i, p_i, tau)
                    p_j = _locate(wt_j, n_j, p_j, tau)
                    xi, yi, zi, kind_i, task_i = _state(wt_i, wx_i, wy_i, wz_i, wk_i, wtask_i, p_i, tau)
                    xj, yj, zj, kind_j, task_j = _state(wt_j, wx_j, wy_j, wz_j, wk_j, wtask_j, p_j, tau)
                    dh = math.hypot(xi - xj, yi - yj)
                    vz = (zi - zj) / FEET_PER_NM
                    distance = math.sqrt(dh * dh + vz * vz)
                    if distance < closest[0] and not (kind_i != FLYING and kind_i == kind_j and task_i == task_j):
                        closest[0] = distance
                        closest[1] = tau
        last_i = a >= n_i - 2
        last_j = b >= n_j - 2
        if last_i and last_j:
            return
        if last_j or (not last_i and wt_i[a + 1] <= wt_j[b + 1]):
            a += 1
        else:
            b += 1


@njit
def _sampled_checks(tb, gcs, seq_len, n_wp, wt, wx, wy, wz, wk, wtask, wg, takeoff, landing,
                    climb_end, descent_start, fuel_used, makespan, violations, amounts, log, n_log,
                    objectives, risk_factors):
    """GCS range, ground and separation on the airborne samples; the risk of valid plans.

    Each UAV (pair) is walked once: the walk that finds the worst sample, for the amount,
    also decides the count, and skips what cannot hold a worse sample than the worst so far."""
    n_u = tb.n_uavs
    dt = tb.sample_s
    k_first = np.zeros(n_u, np.int64)
    k_last = np.full(n_u, -1, np.int64)
    v_max = np.zeros(n_u)
    boxes = np.empty((n_u, wt.shape[1] // CHUNK_SEGMENTS + 1, 6))
    n_chunks = np.zeros(n_u, np.int64)
    worst = np.empty(7)
    closest = np.empty(2)
    for u in range(n_u):
        if seq_len[u] == 0:
            continue
        nw = n_wp[u]
        n_chunks[u] = _chunk_boxes(wt[u], wx[u], wy[u], nw, boxes[u])
        for i in range(nw - 1):
            span = wt[u, i + 1] - wt[u, i]
            if span > 0.0:
                speed = math.hypot(wx[u, i + 1] - wx[u, i], wy[u, i + 1] - wy[u, i]) / span * 3600.0
                if speed > v_max[u]:
                    v_max[u] = speed
        k_first[u], k_last[u] = _airborne_samples(takeoff[u], landing[u], dt)
        deep_s = _uav_sample_worst(tb, gcs[u], wt[u], wx[u], wy[u], wz[u], wk[u], wtask[u], wg[u], nw,
                                   k_first[u], k_last[u], dt, worst)
        if worst[0] > 0.0:
            violations[GCS_RANGE] += 1
            beyond = max(0.0, worst[1] - tb.gcs_range_nm[gcs[u]])
            amounts[GCS_RANGE] += beyond
            _log(log, n_log, GCS_RANGE, -1, -1, -1, u, -1, gcs[u], tb.gcs_range_nm[gcs[u]], worst[1], beyond,
                 worst[2])
        if worst[3] > 0.0:
            violations[GROUND] += 1
            amounts[GROUND] += worst[4]
            _log(log, n_log, GROUND, -1, -1, -1, u, -1, -1, worst[5], worst[6], worst[4], deep_s)
    for i in range(n_u):
        for j in range(i + 1, n_u):
            k_start = max(k_first[i], k_first[j])
            k_end = min(k_last[i], k_last[j])
            if seq_len[i] == 0 or seq_len[j] == 0 or k_start > k_end:
                continue
            # One walk decides and measures: a first-breach check and then this walk for the
            # amount made random plans of dataset 16 0.85-0.9x as fast.
            closest[0] = tb.min_separation_nm
            closest[1] = -1.0
            _pair_closest(closest, dt, k_start, k_end, boxes[i], n_chunks[i], boxes[j], n_chunks[j],
                          wt[i], wx[i], wy[i], wz[i], wk[i], wtask[i], n_wp[i],
                          wt[j], wx[j], wy[j], wz[j], wk[j], wtask[j], n_wp[j])
            if closest[0] < tb.min_separation_nm:
                violations[SEPARATION] += 1
                short = max(0.0, tb.min_separation_nm - closest[0])
                amounts[SEPARATION] += short
                _log(log, n_log, SEPARATION, -1, -1, -1, i, j, -1, tb.min_separation_nm, closest[0], short,
                     closest[1])

    for f in range(4):
        risk_factors[f] = np.nan
    total = 0
    for f in range(N_FAMILIES):
        total += violations[f]
    if total > 0:
        return
    _risk(tb, gcs, seq_len, n_wp, wt, wx, wy, wz, wk, wtask, k_first, k_last, v_max, climb_end,
          descent_start, fuel_used, makespan, objectives, risk_factors)


@njit
def _risk(tb, gcs, seq_len, n_wp, wt, wx, wy, wz, wk, wtask, k_first, k_last, v_max, climb_end,
          descent_start, fuel_used, makespan, objectives, risk_factors):
    """The four risk factors of a valid plan, each the mean over used UAVs of a percentage."""
    n_u = tb.n_uavs
    dt = tb.sample_s
    n_samples = int(makespan // dt) + 2
    # Only the airborne samples of used UAVs are written, and only those are read.
    px = np.empty((n_u, n_samples))
    py = np.empty((n_u, n_samples))
    pz = np.empty((n_u, n_samples))
    kind = np.empty((n_u, n_samples), np.int64)
    task = np.empty((n_u, n_samples), np.int64)
    for u in range(n_u):
        if seq_len[u] == 0:
            continue
        ptr = 0
        for k in range(k_first[u], min(k_last[u], n_samples - 1) + 1):
            tau = k * dt
            ptr = _locate(wt[u], n_wp[u], ptr, tau)
            px[u, k], py[u, k], pz[u, k], kind[u, k], task[u, k] = _state(
                wt[u], wx[u], wy[u], wz[u], wk[u], wtask[u], ptr, tau)
    close = np.zeros((n_u, n_samples), np.bool_)
    for i in range(n_u):
        for j in range(i + 1, n_u):
            if seq_len[i] > 0 and seq_len[j] > 0:
                _mark_close(tb.risk_separation_nm, dt, i, j, k_first, k_last, v_max, px, py, pz,
                            kind, task, close)
    low_fuel = 0.0
    near_ground = 0.0
    out_of_sight = 0.0
    near_others = 0.0
    highest = max(tb.terrain_max_ft, 0.0)
    n_used = 0
    for u in range(n_u):
        if seq_len[u] == 0:
            continue
        n_used += 1
        threshold = tb.low_fuel_fraction * tb.uav_fuel_kg[u]
        left = tb.uav_fuel_kg[u] - fuel_used[u]
        if threshold > 0.0:
            low_fuel += 100.0 * min(1.0, max(0.0, (threshold - left) / threshold))
        g = gcs[u]
        # Looked up once per UAV: per sample, the views cost a tenth of the whole risk.
        horizon = tb.horizon_slope[g]
        envelope = tb.horizon_envelope[g]
        gx = tb.gcs_x[g]
        gy = tb.gcs_y[g]
        gz = tb.gcs_antenna_ft[g]
        airborne = 0
        cruise_samples = 0
        low = 0
        blocked = 0
        crowded = 0
        for k in range(k_first[u], k_last[u] + 1):
            airborne += 1
            x = px[u, k]
            y = py[u, k]
            z = pz[u, k]
            tau = k * dt
            if climb_end[u] <= tau <= descent_start[u]:
                cruise_samples += 1
                # Clear of the highest terrain (0 off the grid) is clear of the terrain below.
                if z - highest < tb.risk_ground_clearance_ft:
                    terrain = grid_elevation_ft(tb.terrain_grid_ft, tb.terrain_x0, tb.terrain_y0,
                                                tb.terrain_dx, tb.terrain_dy, x, y)
                    if z - terrain < tb.risk_ground_clearance_ft:
                        low += 1
            if not horizon_visible(horizon, envelope, tb.horizon_dr_nm, gx, gy, gz, x, y, z):
                blocked += 1
            if close[u, k]:
                crowded += 1
        if cruise_samples > 0:
            near_ground += 100.0 * low / cruise_samples
        if airborne > 0:
            out_of_sight += 100.0 * blocked / airborne
            near_others += 100.0 * crowded / airborne
    scale = 1.0 / n_used if n_used > 0 else 0.0
    risk_factors[0] = low_fuel * scale
    risk_factors[1] = near_ground * scale
    risk_factors[2] = out_of_sight * scale
    risk_factors[3] = near_others * scale
    objectives[RISK] = (risk_factors[0] + risk_factors[1] + risk_factors[2] + risk_factors[3]) / 4.0


@njit
def _mark_close(threshold_nm, dt, i, j, k_first, k_last, v_max, px, py, pz, kind, task, close):
    """Flag in `close` every common airborne sample at which UAVs i and j are closer than
    `threshold_nm` (3-D), with the exemption of `_pair_closest`."""
    step = (v_max[i] + v_max[j]) * dt / 3600.0 + 1e-9
    k = max(k_first[i], k_first[j])
    k_end = min(k_last[i], k_last[j], px.shape[1] - 1)
    while k <= k_end:
        dh = math.hypot(px[i, k] - px[j, k], py[i, k] - py[j, k])
        if dh >= threshold_nm:
            skip = int((dh - threshold_nm) / step)
            k += max(1, skip)
            continue
        dz = (pz[i, k] - pz[j, k]) / FEET_PER_NM
        if math.sqrt(dh * dh + dz * dz) < threshold_nm:
            exempt = (kind[i, k] != FLYING and kind[i, k] == kind[j, k] and task[i, k] == task[j, k])
            if not exempt:
                close[i, k] = True
                close[j, k] = True
        k += 1


@njit_nogil
def evaluate_batch(tb, assign, prof, sensor, order, gcs, ret, objectives, violations, amounts):
    """Evaluate N plans: genes with a leading N axis; outputs (N, 7), (N, 13) counts and (N, 13)
    amounts (no instance log)."""
    n = assign.shape[0]
    n_t = tb.n_tasks
    n_u = tb.n_uavs
    start = np.empty(n_t)
    end = np.empty(n_t)
    depart = np.empty((n_t, n_u))
    takeoff = np.empty(n_u)
    landing = np.empty(n_u)
    fuel_used = np.empty(n_u)
    risk_factors = np.empty(4)
    for i in range(n):
        evaluate_plan(tb, assign[i], prof[i], sensor[i], order[i], gcs[i], ret[i], objectives[i],
                      violations[i], amounts[i], None, None, start, end, depart, takeoff, landing, fuel_used,
                      risk_factors)
