# Copyright 2026 ride_comfort_ros contributors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
The comfort map: located Cc seconds of one or many runs over a line, cut into cells by place.

Pure: a table of *located seconds* in (``LOCATED_COLUMNS``: a pandas DataFrame, or any
mapping of column name to a sequence), a ``ComfortMap`` out; no file is read or written
here (``map_outputs`` writes the GeoJSON and the PNG). Every rule and threshold is in
``MapSettings`` with its reason, and in docs/fleet.md ("Comfort map"):

* a Cc value is the weighted rms of the 5 s before its stamp, so it is placed where the
  vehicle was in the middle of that window (its stamp less 2.5 s), from the run's own fixes;
* the line is a reference polyline built from the runs' own positions (the run of the
  largest extent, extended at both ends by the others), oriented west to east, and cut
  into cells of ``cell_m`` of its arc length: runs in either direction, starting anywhere,
  land in the same cells;
* a run's value in a cell is the rms of |Cc| = sqrt(Cc_x² + Cc_y² + Cc_z²) over its running
  seconds there (every point of the car); across runs, the median, P95 and maximum;
* a track fault is a cell poor (above ``poor_ratio`` × the run's own median) in most runs
  of several vehicles; a vehicle fault a vehicle above ``vehicle_ratio`` × the others in the
  same cells, in most of them.

May import the base and the science (``comfort``), numpy and scipy; nothing above reports.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
from pathlib import PurePath
from typing import Any, Mapping, Sequence

import numpy as np

from ..comfort.continuous import CC_WINDOW
from ..errors import RideComfortError

NS = 1_000_000_000

# The located seconds: one row per bag, point and Cc second (written by ``fleet`` to
# RESULTS/located/, built in memory by ``report``). The one layout; fleet/located.py makes
# its Arrow schema from it.
LOCATED_COLUMNS = (
    ('content_key', 'string'),      # the bag's content key: one run
    ('bag', 'string'),
    ('vehicle', 'string'),          # nullable
    ('run', 'string'),              # nullable
    ('point', 'string'),
    ('stamp_ns', 'int64'),          # the end of the Cc second
    ('lat', 'float64'),             # degrees WGS84, null where unknown
    ('lon', 'float64'),
    ('distance_m', 'float64'),      # travelled since the bag's start, null where unknown
    ('speed_kmh', 'float64'),       # null where unknown
    ('running', 'bool'),            # the vehicle ran over that second
    ('cc_x', 'float64'),            # m/s², EN 12299 Cc: weighted rms of the last 5 s
    ('cc_y', 'float64'),
    ('cc_z', 'float64'),
    ('n_mv', 'float64'),            # the point's rolling N_MV then; null before it has one
)
LOCATED_NAMES = tuple(name for name, _ in LOCATED_COLUMNS)
REQUIRED = ('content_key', 'bag', 'point', 'stamp_ns', 'lat', 'lon', 'running',
            'cc_x', 'cc_y', 'cc_z')

EARTH_RADIUS = 6_371_008.8      # m, the mean radius (IUGG): the local projection's scale
NO_VEHICLE = '(none)'           # the label of runs without a vehicle id
TRACK, REPEATABLE = 'track', 'repeatable'


@dataclass(frozen=True)
class MapSettings:
    """The map's sizes and thresholds; docs/fleet.md gives each its reason."""

    # m: the cells' length along the line; under the Cc window at 200 km/h (5 s = 278 m),
    # the map's own resolution, so a cell is not finer than what it shows
    cell_m: float = 200.0
    # m: a position further from the line is on another line (or a bad fix); GNSS errs by
    # metres, parallel tracks lie 4-5 m apart, and lines that part are soon hundreds apart
    off_line_m: float = 100.0
    # m: the reference's vertices are at least this far apart (GNSS noise of a few metres
    # then lengthens the line by well under 1 %; curves of railway radii stay within 1 m)
    vertex_m: float = 25.0
    # m: the reference resampled this finely for the nearest-point search (<= 1 m of error)
    resample_m: float = 2.0
    # s: a Cc second is placed only if fixes lie this close before and after its window's
    # middle (GNSS at 1 Hz or faster; a longer gap leaves the place unknown)
    gap_s: float = 3.0
    # a cell is poor in a run at this many times the run's own median over the line: on a
    # homogeneous simulated track the 200-m cells' |Cc| reach 1.30 x their median at P99
    # and 1.41 x at most in one run; every run over a line sees the same track, so its
    # roughest natural stretch is poor in all of them alike: on the 20-km line of
    # bench/study_comfort_map.py 1.48 x (cell 52 of 100, 6 of 10 runs above 1.5 x, in both
    # fleets), where a 300-m section of 6 x the roughness reaches 2.56 x and its two
    # neighbouring cells 1.8 x
    poor_ratio: float = 1.75
    # a run covering fewer cells has no typical level of its own: left out of the calls
    min_run_cells: int = 10
    # track fault: poor in at least this share of the runs over the cell ...
    track_share: float = 0.5
    # ... of at least this many runs ...
    track_min_runs: int = 3
    # ... with at least this many vehicles among the poor runs (one vehicle cannot tell
    # the track from its own response there)
    track_min_vehicles: int = 2
    # vehicle fault: the median over the shared cells of (this vehicle's median / the other
    # vehicles' median in the cell) at least this ...
    # (the model: a 30 % weaker secondary damper raises the pooled |Cc| by 10 %, and
    # bench/study_comfort_map.py measures 1.10 x, above the others in 98 % of 100 cells;
    # 10 % more carbody mass, a full car, lowers it by 6 % at the centre and 1 % above the
    # bogies, and two healthy cars differ by 1.00 x; vehicles of one type are assumed) ...
    vehicle_ratio: float = 1.08
    # ... and this vehicle above the others in at least this share of the shared cells
    # ("everywhere", not a few places: by chance alone 90 % of 10 cells is p = 0.01) ...
    vehicle_share: float = 0.9
    # ... each vehicle compared with at least this many runs ...
    vehicle_min_runs: int = 2
    # ... over at least this many shared cells
    vehicle_min_cells: int = 10
    # vehicles whose median speeds over the shared cells differ by more than this share are
    # not compared (comfort rises with speed: EN 12299's values are for the speed run)
    speed_tolerance: float = 0.10
    # where the Cc window's middle lies before its stamp
    window_s: float = CC_WINDOW / 2

    def __post_init__(self) -> None:
        """Refuse sizes a map cannot have."""
        if not (math.isfinite(self.cell_m) and self.cell_m > 0):
            raise RideComfortError(f'cell size {self.cell_m:g} m: must be a positive number')


@dataclass
class Cell:
    """One cell of the line with its statistics across runs (``cc``: |Cc| in m/s²)."""

    index: int
    start_m: float
    end_m: float
    runs: int
    vehicles: int                       # distinct known vehicles
    cc_median: float
    cc_p95: float
    cc_max: float
    n_mv_median: float                  # context only: N_MV is over the last 5 min
    speed_kmh_median: float
    by_vehicle: dict[str, float]        # vehicle -> median of its runs' values
    worst_vehicle: str | None
    eligible_runs: int                  # runs long enough for the fault calls
    poor_runs: int
    poor_vehicles: int                  # distinct known vehicles among the poor runs
    fault: str | None = None            # TRACK, REPEATABLE (one vehicle) or None


@dataclass
class Run:
    """One run (one bag): what of it was located, placed and mapped."""

    key: str
    bag: str
    label: str
    vehicle: str
    seconds: int = 0                    # running seconds with a Cc value (all points)
    placed: int = 0                     # ... of which with a place
    off_line: int = 0                   # ... of which further than off_line_m from the line
    cells: int = 0
    median: float = math.nan            # its median cell value over the line
    eligible: bool = False


@dataclass
class VehicleComparison:
    """One vehicle against the others in the cells both ran over."""

    vehicle: str
    runs: int
    shared_cells: int
    median_ratio: float
    worse_share: float                  # share of the shared cells where it is above
    speed_kmh: float                    # its median speed over the shared cells
    others_speed_kmh: float
    fault: bool
    why: str


@dataclass
class Pairs:
    """Per run and cell: the run (index into the map's runs), cell, value, speed, vehicle."""

    run: np.ndarray
    cell: np.ndarray
    value: np.ndarray                   # rms of |Cc| over the run's seconds in the cell
    speed: np.ndarray                   # km/h, the mean of its known speeds; NaN if none
    eligible: np.ndarray                # the run takes part in the calls
    vehicle: np.ndarray


@dataclass
class ComfortMap:
    """The map: the line, its cells, the runs and the calls (``reason``: why no map)."""

    settings: MapSettings
    reason: str = ''
    lat0: float = 0.0
    lon0: float = 0.0
    reference_lat: np.ndarray = field(default_factory=lambda: np.zeros(0))
    reference_lon: np.ndarray = field(default_factory=lambda: np.zeros(0))
    reference_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    reference_run: str = ''
    cells: list[Cell] = field(default_factory=list)
    runs: list[Run] = field(default_factory=list)
    vehicles: list[VehicleComparison] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    pairs: Pairs | None = None

    @property
    def length_m(self) -> float:
        """Return the reference line's length (m)."""
        return float(self.reference_s[-1]) if len(self.reference_s) else 0.0

    def worst_first(self) -> list[Cell]:
        """Return the cells by their median across runs, worst first (ties: along the line)."""
        return sorted(self.cells, key=lambda c: (-c.cc_median, c.index))

    def track_faults(self) -> list[Cell]:
        """Return the cells called a track fault, along the line."""
        return [c for c in self.cells if c.fault == TRACK]

    def sections(self, fault: str = TRACK) -> list[list[Cell]]:
        """Return the runs of neighbouring cells with ``fault``, along the line."""
        out: list[list[Cell]] = []
        for c in self.cells:
            if c.fault != fault:
                continue
            if out and out[-1][-1].index == c.index - 1:
                out[-1].append(c)
            else:
                out.append([c])
        return out


# -- the table in ------------------------------------------------------------------------

def _pandas(column: Any) -> bool:
    return hasattr(column, 'isna') and hasattr(column, 'to_numpy')


def _objects(column: Any) -> np.ndarray:
    """Return the values as an object array, None where missing (None, NaN, pandas' NA)."""
    if _pandas(column):
        values = column.to_numpy(dtype=object).copy()
        values[column.isna().to_numpy()] = None
        return values
    raw = column.to_pylist() if hasattr(column, 'to_pylist') else list(column)
    values = np.empty(len(raw), dtype=object)
    for i, v in enumerate(raw):
        values[i] = None if v is None or (isinstance(v, float) and v != v) else v
    return values


def _float(column: Any) -> np.ndarray:
    if _pandas(column):
        return column.to_numpy(dtype=float, na_value=math.nan)
    values = _objects(column)
    return np.where(values == None, math.nan, values).astype(float)  # noqa: E711


def located_columns(located: Any) -> dict[str, np.ndarray]:
    """Return the located table as numpy columns (NaN, or None for strings, where null)."""
    names = set(located.columns) if hasattr(located, 'columns') else set(located)
    missing = [n for n in REQUIRED if n not in names]
    if missing:
        raise RideComfortError(f'located seconds: no column {", ".join(missing)} (the '
                               'layout is LOCATED_COLUMNS, docs/fleet.md)')
    n = len(located[REQUIRED[0]])
    out: dict[str, np.ndarray] = {}
    for name, kind in LOCATED_COLUMNS:
        if name not in names:
            out[name] = np.full(n, math.nan) if kind == 'float64' else np.full(n, None)
        elif kind == 'float64':
            out[name] = _float(located[name])
        else:
            values = _objects(located[name])
            null = values == None  # noqa: E711 (elementwise)
            if kind == 'int64':
                if null.any():
                    raise RideComfortError(f'located seconds: {name} has nulls')
                out[name] = values.astype(np.int64)
            elif kind == 'bool':
                out[name] = np.where(null, False, values).astype(bool)
            else:
                out[name] = np.array([None if v is None else str(v) for v in values],
                                     dtype=object)
    return out


# -- geometry --------------------------------------------------------------------------

def project(lat: np.ndarray, lon: np.ndarray, lat0: float, lon0: float) -> np.ndarray:
    """Project equirectangularly about (lat0, lon0): (n, 2) metres east and north."""
    k = math.pi / 180 * EARTH_RADIUS
    return np.column_stack(((np.asarray(lon) - lon0) * k * math.cos(math.radians(lat0)),
                            (np.asarray(lat) - lat0) * k))


def unproject(xy: np.ndarray, lat0: float, lon0: float) -> tuple[np.ndarray, np.ndarray]:
    """Invert ``project``: (lat, lon) in degrees."""
    k = math.pi / 180 * EARTH_RADIUS
    xy = np.atleast_2d(xy)
    return xy[:, 1] / k + lat0, xy[:, 0] / (k * math.cos(math.radians(lat0))) + lon0


def haversine(lat1, lon1, lat2, lon2) -> np.ndarray:
    """Return the great-circle distance in metres on the mean sphere (vectorised)."""
    p1, p2 = np.radians(lat1), np.radians(lat2)
    a = np.sin((p2 - p1) / 2) ** 2 + np.cos(p1) * np.cos(p2) * \
        np.sin(np.radians(np.asarray(lon2) - np.asarray(lon1)) / 2) ** 2
    return 2 * EARTH_RADIUS * np.arcsin(np.sqrt(np.clip(a, 0.0, 1.0)))


def _nearest(vertices: np.ndarray, p: np.ndarray) -> tuple[float, int, float]:
    """Return the distance of ``p`` from the polyline, its segment, and the parameter on it."""
    if len(vertices) == 1:
        return float(np.hypot(*(p - vertices[0]))), 0, 1.0
    a, b = vertices[:-1], vertices[1:]
    ab = b - a
    length2 = np.maximum(np.sum(ab * ab, axis=1), 1e-12)
    t = np.clip(np.sum((p - a) * ab, axis=1) / length2, 0.0, 1.0)
    d = np.hypot(*(a + t[:, None] * ab - p).T)
    i = int(np.argmin(d))
    return float(d[i]), i, float(t[i])


def _beyond_end(vertices: np.ndarray, p: np.ndarray) -> bool:
    """Tell whether the nearest point of the polyline to ``p`` is its last vertex."""
    _, i, t = _nearest(vertices, p)
    return i == max(len(vertices) - 2, 0) and t >= 1.0


def _extend(vertices: list[np.ndarray], candidates: np.ndarray, spacing: float) -> None:
    """Append ``candidates`` (ordered away from the end) spaced at least ``spacing``."""
    for p in candidates:
        if np.hypot(*(p - vertices[-1])) >= spacing and \
                _beyond_end(np.asarray(vertices), p):
            vertices.append(p)


def _extent(xy: np.ndarray) -> float:
    return float(np.hypot(*(xy.max(axis=0) - xy.min(axis=0)))) if len(xy) else 0.0


def reference_line(tracks: dict[str, np.ndarray], settings: MapSettings
                   ) -> tuple[np.ndarray, str]:
    """
    Return the reference polyline (m, local) from the runs' fixes in time order; its run.

    The run of the largest extent (bounding-box diagonal; ties by key) gives the line,
    a vertex where the run goes on beyond the line's end (a run that turns back adds
    nothing); every other run, largest first, extends it at either end with its fixes
    beyond that end, if they begin within ``off_line_m`` of it. The line is oriented west to
    east (the west end first; ties: south first), so that its cells do not depend on which
    run came first or which way it ran.
    """
    from scipy.spatial import cKDTree
    order = sorted(tracks, key=lambda k: (-_extent(tracks[k]), k))
    first = tracks[order[0]]
    vertices = [first[0]]
    _extend(vertices, first[1:], settings.vertex_m)
    for key in order[1:]:
        xy = tracks[key]
        if len(vertices) < 2 or not len(xy):
            continue
        # the nearest point of the line resampled every resample_m: a fix whose nearest
        # is the line's first or last is beyond that end
        dense, _ = _dense(np.asarray(vertices), np.zeros(len(vertices)), settings.resample_m)
        distance, nearest = cKDTree(dense).query(xy)
        if not np.any(distance <= settings.off_line_m):
            continue                    # another line: it extends nothing
        for end, at in ((True, len(dense) - 1), (False, 0)):
            line = np.asarray(vertices if end else vertices[::-1])
            beyond = (nearest == at) & (distance >= settings.vertex_m)
            if not beyond.any():
                continue
            candidates = xy[beyond]
            # ordered away from the end: a run coming towards the line arrives far first
            if np.hypot(*(candidates[0] - line[-1])) > np.hypot(*(candidates[-1] - line[-1])):
                candidates = candidates[::-1]
            if np.hypot(*(candidates[0] - line[-1])) > settings.off_line_m + \
                    settings.vertex_m:
                continue                # not contiguous with the line
            grown = list(line)
            _extend(grown, candidates, settings.vertex_m)
            vertices = grown if end else grown[::-1]
    line = np.asarray(vertices)
    if (line[0, 0], line[0, 1]) > (line[-1, 0], line[-1, 1]):
        line = line[::-1]
    return line, order[0]


def _dense(line: np.ndarray, s: np.ndarray, step: float) -> tuple[np.ndarray, np.ndarray]:
    """Resample the polyline every ``step`` metres of its local length; with its true s."""
    local = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(line, axis=0).T))))
    at = np.linspace(0.0, local[-1], max(int(np.ceil(local[-1] / step)) + 1, 2))
    xy = np.column_stack((np.interp(at, local, line[:, 0]), np.interp(at, local, line[:, 1])))
    return xy, np.interp(at, local, s)


# -- the map ---------------------------------------------------------------------------

def _place(t_fix: np.ndarray, xy_fix: np.ndarray, t: np.ndarray, gap_ns: float
           ) -> np.ndarray:
    """Interpolate positions at stamps ``t`` linearly in time between fixes; NaN if none near."""
    out = np.full((len(t), 2), math.nan)
    if len(t_fix) == 0:
        return out
    i = np.searchsorted(t_fix, t)
    exact = (i < len(t_fix)) & (t_fix[np.minimum(i, len(t_fix) - 1)] == t)
    between = (i > 0) & (i < len(t_fix))
    lo, hi = np.clip(i - 1, 0, len(t_fix) - 1), np.clip(i, 0, len(t_fix) - 1)
    near = between & ((t - t_fix[lo]) <= gap_ns) & ((t_fix[hi] - t) <= gap_ns)
    span = np.maximum(t_fix[hi] - t_fix[lo], 1).astype(float)
    w = np.where(near, (t - t_fix[lo]) / span, 0.0)[:, None]
    out[near] = ((1 - w) * xy_fix[lo] + w * xy_fix[hi])[near]
    out[exact] = xy_fix[hi][exact]
    return out


def comfort_map(located: Any, settings: MapSettings = MapSettings()) -> ComfortMap:
    """
    Return the comfort map of the located seconds ``located`` (``LOCATED_COLUMNS``).

    One run gives that run's map and no call; many give the cells' statistics across runs
    and the track- and vehicle-fault calls. A table without positions gives a map whose
    ``reason`` says so (never an error).
    """
    from scipy.spatial import cKDTree
    c = located_columns(located)
    out = ComfortMap(settings)
    n = len(c['stamp_ns'])
    if n == 0:
        out.reason = 'no located seconds'
        return out
    lat, lon = c['lat'], c['lon']
    fix = np.isfinite(lat) & np.isfinite(lon) & (np.abs(lat) <= 90) & (np.abs(lon) <= 180)
    cc2 = c['cc_x'] ** 2 + c['cc_y'] ** 2 + c['cc_z'] ** 2
    valued = c['running'] & np.isfinite(cc2)
    keys = c['content_key']
    # the rows of each run (its content key) together: one sort, then slices
    names, run_of_row = np.unique(keys.astype(str), return_inverse=True)
    by_run = np.argsort(run_of_row, kind='stable')
    bounds = np.searchsorted(run_of_row[by_run], np.arange(len(names) + 1))
    rows_of = {str(k): by_run[bounds[r]:bounds[r + 1]] for r, k in enumerate(names)}
    runs: dict[str, Run] = {}
    for key, rows in rows_of.items():
        if not (valued[rows] | fix[rows]).any():
            continue
        i = rows[0]
        bag = str(c['bag'][i])
        label = c['run'][i] if c['run'][i] is not None else PurePath(bag).name or bag
        runs[key] = Run(key, bag, str(label), c['vehicle'][i] or NO_VEHICLE,
                        seconds=int(valued[rows].sum()))
    out.runs = sorted(runs.values(), key=lambda r: (r.vehicle, r.label, r.key))
    if not fix.any():
        out.reason = ('no located second has a position (no GNSS fix in any run): no '
                      'comfort map')
        return out
    # the local projection about the middle of every fix's bounding box
    out.lat0 = float((lat[fix].min() + lat[fix].max()) / 2)
    out.lon0 = float((lon[fix].min() + lon[fix].max()) / 2)
    tracks, times = {}, {}
    for key in runs:
        mine = rows_of[key][fix[rows_of[key]]]
        stamps, first = np.unique(c['stamp_ns'][mine], return_index=True)
        rows = mine[first]
        times[key] = stamps
        tracks[key] = project(lat[rows], lon[rows], out.lat0, out.lon0)
    line, out.reference_run = reference_line({k: v for k, v in tracks.items() if len(v)},
                                             settings)
    if len(line) < 2:
        out.reason = ('the positions do not make a line (every fix within '
                      f'{settings.vertex_m:g} m of the first): no comfort map')
        return out
    ref_lat, ref_lon = unproject(line, out.lat0, out.lon0)
    s = np.concatenate(([0.0], np.cumsum(haversine(ref_lat[:-1], ref_lon[:-1],
                                                   ref_lat[1:], ref_lon[1:]))))
    out.reference_lat, out.reference_lon, out.reference_s = ref_lat, ref_lon, s
    dense_xy, dense_s = _dense(line, s, settings.resample_m)
    tree = cKDTree(dense_xy)
    # every valued second placed at its window's middle, from its own run's fixes
    where = np.full(n, math.nan)
    offset = np.full(n, math.nan)
    shift = settings.window_s * NS
    for key, run in runs.items():
        mine = rows_of[key][valued[rows_of[key]]]
        if not len(mine):
            continue
        xy = _place(times[key], tracks[key], c['stamp_ns'][mine] - shift,
                    settings.gap_s * NS)
        ok = np.isfinite(xy[:, 0])
        if ok.any():
            d, j = tree.query(xy[ok])
            where[mine[ok]], offset[mine[ok]] = dense_s[j], d
        run.placed = int(ok.sum())
        run.off_line = int(np.sum(d > settings.off_line_m)) if ok.any() else 0
    mapped = valued & np.isfinite(where) & (offset <= settings.off_line_m)
    _notes_on_runs(out, settings)
    if not mapped.any():
        out.reason = ('no Cc second of a running vehicle could be placed on the line: no '
                      'comfort map')
        return out
    _cells(out, c, mapped, where, cc2, settings)
    _calls(out, settings)
    return out


def _notes_on_runs(out: ComfortMap, settings: MapSettings) -> None:
    for run in out.runs:
        if run.seconds and not run.placed:
            out.notes.append(f'run {run.label} ({run.vehicle}): no position for its '
                             f'{run.seconds} running Cc seconds: not on the map')
        elif run.placed and run.off_line == run.placed:
            out.notes.append(f'run {run.label} ({run.vehicle}): every placed second is more '
                             f'than {settings.off_line_m:g} m from the reference line: '
                             'another line, not on this map')
        elif run.off_line:
            out.notes.append(f'run {run.label} ({run.vehicle}): {run.off_line} of its '
                             f'{run.placed} placed seconds are more than '
                             f'{settings.off_line_m:g} m from the reference line (another '
                             'line, or bad fixes): left out')


def _cells(out: ComfortMap, c: dict[str, np.ndarray], mapped: np.ndarray, where: np.ndarray,
           cc2: np.ndarray, settings: MapSettings) -> None:
    """Make per run and cell the rms of |Cc|, per cell the statistics across runs."""
    rows = np.flatnonzero(mapped)
    cells = max(int(math.ceil(out.length_m / settings.cell_m)), 1)
    cell = np.clip(np.floor(where[rows] / settings.cell_m).astype(np.int64), 0, cells - 1)
    run_index = {r.key: i for i, r in enumerate(out.runs)}
    names, inverse = np.unique(c['content_key'][rows].astype(str), return_inverse=True)
    run_of = np.array([run_index[str(k)] for k in names], dtype=np.int64)[inverse]
    pair, inverse = np.unique(run_of * cells + cell, return_inverse=True)
    count = np.bincount(inverse)
    value = np.sqrt(np.bincount(inverse, cc2[rows]) / count)
    speed = c['speed_kmh'][rows]
    known = np.isfinite(speed)
    speed_n = np.bincount(inverse, known.astype(float))
    pair_speed = np.where(speed_n > 0, np.bincount(inverse, np.where(known, speed, 0.0))
                          / np.maximum(speed_n, 1), math.nan)
    pair_run, pair_cell = pair // cells, pair % cells
    # per run: its cells, its median over the line, whether it takes part in the calls
    ratio = np.full(len(pair), math.nan)
    for i, run in enumerate(out.runs):
        mine = pair_run == i
        run.cells = int(mine.sum())
        if run.cells:
            run.median = float(np.median(value[mine]))
            if run.median > 0:
                ratio[mine] = value[mine] / run.median
        run.eligible = run.cells >= settings.min_run_cells
    eligible = np.array([out.runs[i].eligible for i in pair_run], dtype=bool)
    poor = eligible & (ratio > settings.poor_ratio)
    vehicle = np.array([out.runs[i].vehicle for i in pair_run], dtype=object)
    out.pairs = Pairs(pair_run, pair_cell, value, pair_speed, eligible, vehicle)
    n_mv = c['n_mv'][rows]
    by_cell = np.argsort(cell, kind='stable')
    pairs_by_cell = np.argsort(pair_cell, kind='stable')
    present = np.unique(cell)
    row_bounds = np.searchsorted(cell[by_cell], np.append(present, cells))
    pair_bounds = np.searchsorted(pair_cell[pairs_by_cell], np.append(present, cells))
    for j, k in enumerate(present):
        mine = pairs_by_cell[pair_bounds[j]:pair_bounds[j + 1]]
        n_mv_here = n_mv[by_cell[row_bounds[j]:row_bounds[j + 1]]]
        n_mv_here = n_mv_here[np.isfinite(n_mv_here)]
        v, vehicles, speeds = value[mine], vehicle[mine], pair_speed[mine]
        speeds = speeds[np.isfinite(speeds)]
        by_vehicle = {str(name): float(np.median(v[vehicles == name]))
                      for name in sorted(set(vehicles))}
        out.cells.append(Cell(
            index=int(k), start_m=float(k * settings.cell_m),
            end_m=float(min((k + 1) * settings.cell_m, out.length_m)),
            runs=len(mine), vehicles=len(set(vehicles) - {NO_VEHICLE}),
            cc_median=float(np.median(v)), cc_p95=float(np.percentile(v, 95)),
            cc_max=float(v.max()),
            n_mv_median=float(np.median(n_mv_here)) if len(n_mv_here) else math.nan,
            speed_kmh_median=float(np.median(speeds)) if len(speeds) else math.nan,
            by_vehicle=by_vehicle,
            worst_vehicle=max(by_vehicle, key=lambda x: (by_vehicle[x], x)),
            eligible_runs=int(eligible[mine].sum()), poor_runs=int(poor[mine].sum()),
            poor_vehicles=len(set(vehicles[poor[mine]]) - {NO_VEHICLE})))


def _calls(out: ComfortMap, settings: MapSettings) -> None:
    """Flag the track faults of the cells, compare the vehicles; with their notes."""
    eligible = [r for r in out.runs if r.eligible]
    known = sorted({r.vehicle for r in eligible if r.vehicle != NO_VEHICLE})
    if sum(1 for r in out.runs if r.cells) == 1:
        out.notes.append('one run: the map of this run; a track fault is told from a vehicle '
                         'fault over several runs of several vehicles (fleet-report)')
        return
    if len(eligible) < settings.track_min_runs:
        out.notes.append(f'{len(eligible)} run(s) of at least {settings.min_run_cells} cells: '
                         f'too few to tell a track fault (at least {settings.track_min_runs} '
                         'runs over a cell)')
    for cell in out.cells:
        if cell.eligible_runs < settings.track_min_runs or \
                cell.poor_runs < settings.track_share * cell.eligible_runs:
            continue
        if cell.poor_vehicles >= settings.track_min_vehicles:
            cell.fault = TRACK
        elif len(known) < settings.track_min_vehicles:
            cell.fault = REPEATABLE
    if len(eligible) >= settings.track_min_runs and len(known) < settings.track_min_vehicles:
        out.notes.append(f'{len(known)} known vehicle(s): a place poor in most runs cannot be '
                         "told from that vehicle's own response there; no track-fault call "
                         f'(flagged "{REPEATABLE}")')
    _compare_vehicles(out, settings, known)


def _compare_vehicles(out: ComfortMap, settings: MapSettings, known: list[str]) -> None:
    pairs = out.pairs
    assert pairs is not None, 'the cells are made before the calls'
    runs_of = {v: sum(r.eligible and r.vehicle == v for r in out.runs) for v in known}
    compared = [v for v in known if runs_of[v] >= settings.vehicle_min_runs]
    if len(known) < 2:
        out.notes.append(f'{len(known)} known vehicle(s): no vehicle comparison')
        return
    if len(compared) < 2:
        out.notes.append(f'fewer than two vehicles with {settings.vehicle_min_runs} runs of '
                         f'at least {settings.min_run_cells} cells: too few runs to compare '
                         'vehicles')
        return
    use = pairs.eligible & np.isin(pairs.vehicle, compared)
    for v in compared:
        mine_all = use & (pairs.vehicle == v)
        other_all = use & (pairs.vehicle != v)
        shared = np.intersect1d(pairs.cell[mine_all], pairs.cell[other_all])
        ratios, speeds, others = [], [], []
        for k in shared:
            mine = mine_all & (pairs.cell == k)
            other = other_all & (pairs.cell == k)
            ratios.append(np.median(pairs.value[mine]) / np.median(pairs.value[other]))
            speeds.append(pairs.speed[mine])
            others.append(pairs.speed[other])
        ratio = np.asarray(ratios)
        speed = np.concatenate(speeds) if speeds else np.zeros(0)
        other_speed = np.concatenate(others) if others else np.zeros(0)
        mine_speed = float(np.median(speed[np.isfinite(speed)])) \
            if np.isfinite(speed).any() else math.nan
        their_speed = float(np.median(other_speed[np.isfinite(other_speed)])) \
            if np.isfinite(other_speed).any() else math.nan
        median_ratio = float(np.median(ratio)) if len(ratio) else math.nan
        worse = float(np.mean(ratio > 1.0)) if len(ratio) else math.nan
        fault, why = False, ''
        if len(shared) < settings.vehicle_min_cells:
            why = (f'{len(shared)} shared cells: too few (at least '
                   f'{settings.vehicle_min_cells})')
        elif math.isfinite(mine_speed) and math.isfinite(their_speed) and \
                abs(mine_speed - their_speed) > settings.speed_tolerance * their_speed:
            why = (f'ran at {mine_speed:.0f} km/h, the others at {their_speed:.0f}: speeds '
                   f'differ by more than {settings.speed_tolerance:.0%}, not compared')
        elif median_ratio >= settings.vehicle_ratio and worse >= settings.vehicle_share:
            fault = True
            why = (f'{median_ratio:.2f} x the others (>= {settings.vehicle_ratio:g}), above '
                   f'them in {worse:.0%} of the shared cells (>= {settings.vehicle_share:.0%})'
                   ': vehicle fault')
        elif median_ratio >= settings.vehicle_ratio:
            why = (f'{median_ratio:.2f} x the others but above them in only {worse:.0%} of '
                   f'the shared cells (< {settings.vehicle_share:.0%}): not everywhere')
        else:
            why = f'{median_ratio:.2f} x the others (< {settings.vehicle_ratio:g}): no fault'
        out.vehicles.append(VehicleComparison(v, runs_of[v], len(shared), median_ratio, worse,
                                              mine_speed, their_speed, fault, why))


# -- GeoJSON -----------------------------------------------------------------------------

COORDINATE_DIGITS = 7       # degrees: 1.1 cm of latitude (RFC 7946 11.2: enough, not more)


def _finite(x: float, digits: int = 4) -> float | None:
    return round(float(x), digits) if math.isfinite(x) else None


def cell_coordinates(cmap: ComfortMap, cell: Cell) -> list[list[float]]:
    """Return the cell's part of the line as RFC 7946 positions: [lon, lat], west to east."""
    s = cmap.reference_s
    inside = (s > cell.start_m) & (s < cell.end_m)
    at = np.concatenate(([cell.start_m], s[inside], [cell.end_m]))
    lat = np.interp(at, s, cmap.reference_lat)
    lon = np.interp(at, s, cmap.reference_lon)
    return [[round(float(x), COORDINATE_DIGITS), round(float(y), COORDINATE_DIGITS)]
            for x, y in zip(lon, lat)]


def geojson(cmap: ComfortMap) -> dict[str, Any]:
    """
    Return the map as an RFC 7946 FeatureCollection: a LineString per cell.

    The statistics are its properties (|Cc| in m/s²; null where none); the positions WGS84
    longitude, latitude.
    """
    rank = {c.index: i + 1 for i, c in enumerate(cmap.worst_first())}
    features: list[dict[str, Any]] = []
    for cell in cmap.cells:
        features.append({
            'type': 'Feature',
            'geometry': {'type': 'LineString', 'coordinates': cell_coordinates(cmap, cell)},
            'properties': {
                'cell': cell.index, 'start_m': round(cell.start_m, 1),
                'end_m': round(cell.end_m, 1), 'rank': rank[cell.index],
                'runs': cell.runs, 'vehicles': cell.vehicles,
                'cc_median': _finite(cell.cc_median), 'cc_p95': _finite(cell.cc_p95),
                'cc_max': _finite(cell.cc_max), 'n_mv_median': _finite(cell.n_mv_median, 3),
                'speed_kmh_median': _finite(cell.speed_kmh_median, 1),
                'worst_vehicle': cell.worst_vehicle,
                'worst_vehicle_cc_median': _finite(cell.by_vehicle[cell.worst_vehicle])
                if cell.worst_vehicle else None,
                'poor_runs': cell.poor_runs, 'eligible_runs': cell.eligible_runs,
                'fault': cell.fault}})
    collection: dict[str, Any] = {'type': 'FeatureCollection', 'features': features}
    if features:
        lons = [p[0] for f in features for p in f['geometry']['coordinates']]
        lats = [p[1] for f in features for p in f['geometry']['coordinates']]
        collection['bbox'] = [min(lons), min(lats), max(lons), max(lats)]
    return collection


def run_values(cmap: ComfortMap) -> Sequence[tuple[str, int, float]]:
    """Return per run and cell (run label, cell, |Cc| rms): the values under the statistics."""
    pairs = cmap.pairs
    if pairs is None:
        return []
    return [(cmap.runs[int(r)].label, int(k), float(v))
            for r, k, v in zip(pairs.run, pairs.cell, pairs.value)]


def vehicles_of(cmap: ComfortMap) -> Mapping[str, int]:
    """Count the runs per vehicle on the map."""
    out: dict[str, int] = {}
    for r in cmap.runs:
        if r.cells:
            out[r.vehicle] = out.get(r.vehicle, 0) + 1
    return out
