"""The mission's furniture placed around the known plan: no-fly zones across its legs, ground
stations that cover its trajectories, and vehicle dependencies its assignment keeps."""
from __future__ import annotations

import math

import numpy as np
import shapely

from common.geometry.projection import geodesic_nm

from .catalog import RESTRICTED_AREAS, UAV_TYPES, Site
from .designer import Designer, irregular_ring, slug
from .documents import DesignTask, DesignUav, Json, lonlat_list

__all__ = ["NFZ_MARGIN_NM", "place_no_fly_zones", "ground_stations", "vehicle_dependencies"]

NFZ_MARGIN_NM = 0.5


def place_no_fly_zones(d: Designer, legs_straight: list[shapely.LineString],
                        protected: list[shapely.Geometry]) -> list[tuple[str, np.ndarray]] | None:
    """Restricted areas of the catalog that lie across a leg of the plan, then temporary reserved
    areas across random legs, all clear of `protected` by the margin + 1.5 NM; (id, ring NM)."""
    nfz_rings: list[tuple[str, np.ndarray]] = []
    catalog = [s for s in RESTRICTED_AREAS if float(geodesic_nm(np.array(s.lonlat), d.centre)) < d.radius_nm + 10]
    d.rng.shuffle(catalog)  # type: ignore[arg-type]

    def fits(ring: np.ndarray) -> bool:
        polygon = shapely.Polygon(ring)
        if not polygon.is_valid:
            return False
        grown = polygon.buffer(NFZ_MARGIN_NM + 1.5)
        if any(grown.intersects(p) for p in protected):
            return False
        return all(not polygon.buffer(1.5).intersects(shapely.Polygon(other)) for _, other in nfz_rings)

    for site in catalog:
        if len(nfz_rings) >= d.row.nfz:
            break
        ring = irregular_ring(d.rng, d.xy(np.array(site.lonlat)), site.radius_nm, 8)
        polygon = shapely.Polygon(ring)
        if any(polygon.intersects(leg) for leg in legs_straight) and fits(ring):
            nfz_rings.append((f"nfz-{slug(site.name)}", ring))
    tries = 0
    while len(nfz_rings) < d.row.nfz and tries < 300:
        tries += 1
        if not legs_straight:
            return None
        leg = legs_straight[int(d.rng.integers(len(legs_straight)))]
        centre = np.asarray(leg.interpolate(d.rng.uniform(0.3, 0.7), normalized=True).coords[0])
        centre = centre + d.rng.normal(0.0, 1.0, 2)
        ring = irregular_ring(d.rng, centre, d.rng.uniform(2.5, 3.5 + 3.0 * d.level), int(d.rng.integers(6, 9)))
        if shapely.Polygon(ring).intersects(leg) and fits(ring):
            nfz_rings.append((f"nfz-tra-{len(nfz_rings) + 1}", ring))
    return nfz_rings if len(nfz_rings) == d.row.nfz else None


def ground_stations(d: Designer, uavs: list[DesignUav], sites: list[Site], used: list[int],
                     trajectories: dict[int, list[np.ndarray]]) -> tuple[list[Json], dict[int, int]]:
    """Each used UAV under the station that covers its whole trajectory best; each station's
    types, capacity and range fitted to what it was given. Returns the documents and UAV -> station."""
    n_u = len(uavs)
    required = np.zeros((n_u, len(sites)))
    for u in range(n_u):
        pts = np.array(trajectories[u])
        for g, site in enumerate(sites):
            gxy = d.xy(np.array(site.lonlat))
            required[u, g] = float(np.hypot(*(pts - gxy).T).max())
    cap_limit = math.ceil(len(used) / len(sites)) + 1
    gcs_of: dict[int, int] = {}
    counts = np.zeros(len(sites), dtype=int)
    for u in sorted(used, key=lambda u: (-required[u].min(), u)):
        choices = sorted((required[u, g] + d.rng.uniform(0, 8.0), g) for g in range(len(sites)) if counts[g] < cap_limit)
        g = choices[0][1]
        gcs_of[u] = g
        counts[g] += 1
    stations: list[Json] = []
    type_names = list(UAV_TYPES)
    for g, site in enumerate(sites):
        mine = [u for u in used if gcs_of[u] == g]
        types = {uavs[u].kind.name for u in mine}
        if not mine:
            types = {type_names[int(i)] for i in d.rng.choice(len(type_names), size=2, replace=False)}
            range_nm = float(d.rng.integers(12, 19) * 5)
            capacity = 1 + int(d.rng.integers(0, 2))
        else:
            if d.rng.random() < 0.6 - 0.4 * d.level:
                extra = type_names[int(d.rng.integers(len(type_names)))]
                types.add(extra)
            need = max(required[u, g] for u in mine)
            range_nm = float(math.ceil((need + 12.0 + 10.0 * (1 - d.level)) / 5.0) * 5.0)
            capacity = len(mine) + (1 if d.rng.random() < 0.7 - 0.6 * d.level else 0)
        stations.append({
            "id": f"gcs-{slug(site.name)}",
            "position": lonlat_list(np.array(site.lonlat)),
            "max_uavs": int(capacity),
            "uav_types": sorted(types),
            "range_nm": range_nm,
            "antenna_ft": float(d.rng.integers(3, 11) * 10),
        })

    return stations, gcs_of


def vehicle_dependencies(d: Designer, tasks: list[DesignTask], assigned: list[list[int]]) -> list[Json]:
    """`different` between tasks of disjoint UAVs and `same` between single-UAV tasks of one UAV,
    alternately, from dataset 4 on."""
    n_t = len(tasks)
    n_vehicle = d.spec.vehicle_dependencies
    vehicle: list[Json] = []
    seen_pairs: set[tuple[int, int]] = set()
    for i in range(n_vehicle):
        want_same = i % 2 == 1
        pairs = [(a, b) for a in range(n_t) for b in range(a + 1, n_t) if (a, b) not in seen_pairs]
        d.rng.shuffle(pairs)  # type: ignore[arg-type]
        for a, b in pairs:
            if want_same and len(assigned[a]) == 1 and assigned[a] == assigned[b]:
                relation = "same"
            elif not want_same and not set(assigned[a]) & set(assigned[b]):
                relation = "different"
            else:
                continue
            vehicle.append({"a": tasks[a].id, "b": tasks[b].id, "relation": relation})
            seen_pairs.add((a, b))
            break

    return vehicle
