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
A fleet's bags as rows: the one pure function every engine runs (``bag_rows``).

A bag gives one row per (point, evaluation period) (``kind = "period"``) and one per point
over the whole record (``kind = "bag"``, the values ``replay --json`` prints); a bag that
cannot be evaluated gives one row with its error. A seat's N_VA (EN 12299, seated) is on
the rows of its seat-pan point (``seat``, ``n_va``, ``seat_valid_blocks``): a seat pan is
one seat's (``interface.seats``), and its periods are on the grid of every point's, so a
seat needs no rows (and no ``kind``) of its own. Rows are plain dicts of Python values,
so that any engine (a process pool, Dask, a user's Spark or Ray job) can carry them; the
columns and their types are ``COLUMNS``, the one layout of the results table.

Which files are bags (``find_bags``): a directory holding ``metadata.yaml`` is one rosbag2
bag (split or not); every other bag file (.mcap, .db3, .bag, optionally .zstd) is a bag of
its own, wherever it is found. Which bag is which (``content_key``): SHA-256 over every
storage file's name, size, first and last MiB (an MCAP file's last MiB holds its summary,
with a CRC per chunk), so that a rerun recognises a bag without reading it whole.
"""

from __future__ import annotations

from dataclasses import dataclass
import fnmatch
import hashlib
import math
import os
from pathlib import Path
from typing import Any, Iterable, Sequence

from ..bags.reader import bag_files, SUFFIXES
from ..comfort.estimator import DataIncident
from ..comfort.weighting import AXES
from ..errors import RideComfortError
from ..pipeline.records import EstimatorSettings, located_seconds
from ..pipeline.replay import replay

NS = 1_000_000_000
# column prefix -> where its per-axis values are in a summary (replay --json's layout)
METHOD_COLUMNS = {'iso_a_w_rms': ('iso2631', 'a_w_rms'), 'vdv': ('iso2631', 'vdv'),
                  'mtvv': ('iso2631', 'mtvv'), 'crest_factor': ('iso2631', 'crest_factor'),
                  'wz': ('sperling_wz',)}
KEY_SPAN = 1 << 20              # bytes hashed at each end of a storage file
PERIOD, BAG = 'period', 'bag'   # the values of the ``kind`` column
# (name, type) of every column, in order; types are pyarrow's names (fleet_results)
COLUMNS = (
    ('bag', 'string'),                  # the path as given or found
    ('content_key', 'string'),
    ('vehicle', 'string'),              # from the bag's custom_data or --vehicles; or null
    ('run', 'string'),                  # from the bag's custom_data; or null
    ('point', 'string'),                # null only in a failed bag's row
    ('kind', 'string'),                 # PERIOD or BAG
    ('period_start', 'int64'),          # ns of stamp time; a bag row: its first block's start
    ('period_end', 'int64'),            # ns; a bag row: its last block's end
    ('n_mv_en12299', 'float64'),        # null without a valid block
    ('n_mv_vertical_en12299', 'float64'),
    ('n_mv_gaussian', 'float64'),
    ('a_p95_x', 'float64'),             # m/s^2, weighted, 95th percentile of 5-s block rms
    ('a_p95_y', 'float64'),
    ('a_p95_z', 'float64'),
    ('valid_blocks', 'int64'),
    ('evaluation_blocks', 'int64'),     # blocks a whole period has (60: 5 min of 5-s blocks)
    ('messages', 'int64'),              # IMU messages read for the point (bag rows)
    ('sample_rate', 'float64'),         # Hz, as used for the point (bag rows)
    ('warning_count', 'int64'),
    ('warnings', 'list<string>'),
    ('error', 'string'),                # null, or the one-line reason the bag failed
    ('package_version', 'string'),
    ('weighting', 'string'),
    # the other methods (issue 22), over the same valid blocks; appended, so that the
    # columns above keep their places; null without a valid block, and null in a file
    # written before them (read_results fills them in)
    ('n_vd', 'float64'),                # EN 12299 N_VD, standing (comfort index, no unit)
    # then per axis: ISO 2631-1 (W_d x, y; ISO 2631-4 W_b z) iso_a_w_rms_* m/s^2, vdv_*
    # m/s^1.75, mtvv_* m/s^2 (the largest 1-s running rms), crest_factor_* (peak / rms, no
    # unit); wz_*: Sperling's Wz (no unit)
) + tuple((f'{column}_{axis}', 'float64') for column in METHOD_COLUMNS for axis in AXES) + (
    # a seat's N_VA, on its seat-pan point's rows (null on every other row): over the blocks
    # valid on its floor, seat pan and backrest alike, in the period (or the whole record)
    ('seat', 'string'),                 # the seat whose seat pan the point is
    ('n_va', 'float64'),                # EN 12299 N_VA, seated (comfort index, no unit)
    ('seat_valid_blocks', 'int64'),     # blocks valid on all three of the seat's sensors
    # where and how fast (issue 28), null where the bag has no GNSS (positions) or no speed:
    # at the row's first block start and last block end, deg WGS84 and m travelled since
    # the bag's first speed sample; the mean speed over the row's span (km/h), and the
    # seconds in it that did not count because the vehicle stood (the running rule)
    ('start_lat', 'float64'), ('start_lon', 'float64'),
    ('end_lat', 'float64'), ('end_lon', 'float64'),
    ('start_distance_m', 'float64'), ('end_distance_m', 'float64'),
    ('mean_speed_kmh', 'float64'),
    ('excluded_seconds', 'float64'),    # not counted by the running rule: stood, no speed
    # the running rule the row was evaluated with (auto, speed or all) and its threshold
    # (km/h): results of different rules are not to be mixed
    ('running', 'string'), ('min_speed_kmh', 'float64'),
)
COLUMN_NAMES = tuple(name for name, _ in COLUMNS)
VALUE_KEYS = ('n_mv_en12299', 'n_mv_vertical_en12299', 'n_mv_gaussian', 'a_p95', 'valid_blocks',
              'n_vd', 'iso2631', 'sperling_wz')
VEHICLE_KEY, RUN_KEY = 'vehicle_id', 'run_id'    # in a bag's custom_data ('vehicle' is the model)


@dataclass(frozen=True)
class FleetSettings:
    """What every bag is evaluated with; picklable, so that it travels to any worker."""

    topics: tuple[str, ...]
    points: tuple[str, ...]
    estimator: EstimatorSettings = EstimatorSettings()
    # (glob pattern on the bag path, vehicle id), first match wins
    vehicles: tuple[tuple[str, str], ...] = ()
    package_version: str = 'unknown'


def _is_bag_file(path: Path) -> bool:
    return path.is_file() and any(path.name.endswith(s) for s in SUFFIXES)


def find_bags(paths: Iterable[str | Path]) -> list[str]:
    """Every bag under ``paths`` (see the module docstring), each once, in a stable order."""
    found: list[str] = []
    seen: set[str] = set()

    def add(path: Path) -> None:
        key = os.path.realpath(path)
        if key not in seen:
            seen.add(key)
            found.append(str(path))

    for given in paths:
        root = Path(given)
        if not root.exists():
            raise RideComfortError(f'fleet: {given}: no such file or directory')
        if root.is_file():
            if not _is_bag_file(root):
                raise RideComfortError(f'fleet: {given}: not a bag file (.mcap, .db3, .bag, '
                                       'optionally .zstd) or a directory')
            add(root)
            continue
        # symlinked directories are followed (bags linked into a fleet's tree), each real
        # directory entered once: a link back up the tree cannot loop
        entered = {os.path.realpath(root)}
        for directory, subdirectories, files in os.walk(root, followlinks=True):
            here = Path(directory)
            kept = []
            for name in sorted(subdirectories):
                real = os.path.realpath(here / name)
                if real not in entered:
                    entered.add(real)
                    kept.append(name)
            subdirectories[:] = kept
            if (here / 'metadata.yaml').is_file():
                add(here)
                subdirectories[:] = []          # a bag's own files are not bags
                continue
            for name in sorted(files):
                if _is_bag_file(here / name):
                    add(here / name)
    return found


def content_key(bag: str | Path) -> str:
    """SHA-256 (hex) of the bag's storage files: names, sizes, first and last MiB."""
    _, files, _ = bag_files(bag)
    digest = hashlib.sha256()
    for file in files:
        size = file.path.stat().st_size
        digest.update(f'{file.path.name}\0{size}\0'.encode())
        with file.path.open('rb') as handle:
            if size <= 2 * KEY_SPAN:
                digest.update(handle.read())
            else:
                digest.update(handle.read(KEY_SPAN))
                handle.seek(size - KEY_SPAN)
                digest.update(handle.read(KEY_SPAN))
    return digest.hexdigest()


def _number(value: Any) -> float | None:
    """Return a float, or None for NaN (a null in the table, as in ``replay --json``)."""
    value = float(value)
    return None if math.isnan(value) else value


def _identity(bag: str, custom: dict[str, str], settings: FleetSettings) -> tuple:
    vehicle = custom.get(VEHICLE_KEY) or None
    if vehicle is None:
        path = Path(bag).as_posix()
        vehicle = next((v for pattern, v in settings.vehicles
                        if fnmatch.fnmatchcase(path, pattern)), None)
    run = custom.get(RUN_KEY) or None
    return vehicle, run


def _base(bag: str, key: str, settings: FleetSettings) -> dict[str, Any]:
    row: dict[str, Any] = dict.fromkeys(COLUMN_NAMES)
    row.update(bag=bag, content_key=key, package_version=settings.package_version,
               weighting=settings.estimator.weighting, warnings=[], warning_count=0,
               running=settings.estimator.running,
               min_speed_kmh=3.6 * settings.estimator.min_speed,
               evaluation_blocks=settings.estimator.evaluation_blocks)
    return row


def error_row(bag: str, key: str, settings: FleetSettings, error: str) -> dict[str, Any]:
    """Return the one row of a bag that could not be evaluated."""
    row = _base(bag, key, settings)
    row.update(kind=BAG, error=error)
    return row


def _values(row: dict[str, Any], values: dict[str, Any]) -> None:
    for name in ('n_mv_en12299', 'n_mv_vertical_en12299', 'n_mv_gaussian'):
        row[name] = _number(values[name])
    for axis, value in values['a_p95'].items():
        row[f'a_p95_{axis}'] = _number(value)
    row['valid_blocks'] = int(values['valid_blocks'])
    row['n_vd'] = _number(values['n_vd'])
    for column, where in METHOD_COLUMNS.items():
        per_axis = values
        for key in where:
            per_axis = per_axis[key]
        for axis in AXES:
            row[f'{column}_{axis}'] = _number(per_axis[axis])


def bag_rows(bag: str, settings: FleetSettings, key: str | None = None) -> list[dict[str, Any]]:
    """
    Evaluate one bag into rows (see the module docstring); never raises for a bad bag.

    ``key``: its ``content_key`` when the caller has it already. An interrupt is not a
    result: it propagates, so that no partly read bag is ever taken for a whole one.
    """
    try:
        key = key if key is not None else content_key(bag)
        record = replay(Path(bag), list(settings.topics), list(settings.points),
                        settings.estimator)
    except RideComfortError as exc:
        return [error_row(bag, key or '', settings, str(exc))]
    except (KeyboardInterrupt, MemoryError):
        raise
    except Exception as exc:            # noqa: B902  a library's error on a damaged file
        return [error_row(bag, key or '', settings,
                          f'bag {bag}: {type(exc).__name__}: {exc}'.splitlines()[0])]
    if record.interrupted:
        raise KeyboardInterrupt
    vehicle, run = _identity(bag, record.provenance, settings)
    required = settings.estimator.evaluation_blocks
    summary, rows = record.summary, []
    seat_of = {roles['seat']: name for name, roles in record.seat_points.items()}
    for point in record.points:
        incidents = [i for i in record.incidents if i.point == point]
        seat = record.seats.get(seat_of.get(point, ''))
        seat_periods = {s['period_start']: s for s in seat['periods']} if seat else {}
        for period in record.periods.get(point, []):
            row = _base(bag, key, settings)
            row.update(vehicle=vehicle, run=run, point=point, kind=PERIOD,
                       period_start=period['period_start'], period_end=period['period_end'])
            _values(row, period)
            notes = [str(i) for i in _within(incidents, row['period_start'],
                                             row['period_end'])]
            if period['valid_blocks'] < required:
                notes.append(f"{point}: short_period: {period['valid_blocks']} valid "
                             f'{settings.estimator.block_duration:g}-s blocks of the '
                             f'{required} an evaluation period has')
            if seat is not None:
                # a seat period the pan has no block in has no N_VA either (all three needed)
                notes += _seat_values(row, seat_of[point],
                                      seat_periods.get(row['period_start']), settings)
            row.update(warnings=notes, warning_count=len(notes))
            _place(row, record, point, settings)
            rows.append(row)
        row = _base(bag, key, settings)
        start, end = _block_span(record, point, settings)
        row.update(vehicle=vehicle, run=run, point=point, kind=BAG,
                   period_start=start, period_end=end,
                   messages=int(record.counts.get(record.topics.get(point, ''), 0)),
                   sample_rate=_number(summary['sample_rate'][point]),
                   warnings=list(record.warnings), warning_count=len(record.warnings))
        _values(row, {k: summary[k][point] for k in VALUE_KEYS})
        if seat is not None:        # its notes are among replay's warnings already
            _seat_values(row, seat_of[point], seat, settings)
        _place(row, record, point, settings)
        rows.append(row)
    out = BagRows(rows)
    out.located = located_seconds(record, bag, key, vehicle, run)
    return out


class BagRows(list):
    """A bag's rows, with its located seconds (``located``: columns, for ``located/``)."""

    located: dict[str, list] = {}


def _place(row: dict[str, Any], record, point: str, settings: FleetSettings) -> None:
    """Put the position, distance, mean speed and standstill seconds of the row's span."""
    start, end = row['period_start'], row['period_end']
    if start is None or end is None:
        return
    history = record.histories.get(point)
    if history is not None:
        rows = history.rows
        inside = (rows['end_ns'] > start) & (rows['end_ns'] <= end) & (rows['excluded'] > 0)
        row['excluded_seconds'] = float(inside.sum()) * settings.estimator.block_duration
    track = record.track
    if track is None:
        return
    # a span begins with the record's first block, up to a block before the first fix
    at = track.place_near([start, end], int(round(settings.estimator.block_duration * NS)))
    row.update(start_lat=_number(at['lat'][0]), start_lon=_number(at['lon'][0]),
               end_lat=_number(at['lat'][1]), end_lon=_number(at['lon'][1]),
               start_distance_m=_number(at['distance_m'][0]),
               end_distance_m=_number(at['distance_m'][1]),
               mean_speed_kmh=_number(track.mean_speed_kmh([start], [end])[0]))


def _seat_values(row: dict[str, Any], name: str, values: dict[str, Any] | None,
                 settings: FleetSettings) -> list[str]:
    """Put seat ``name``'s N_VA (``values``: a period's or the record's) on ``row``."""
    valid = int(values['valid_blocks']) if values else 0
    row.update(seat=name, n_va=_number(values['n_va']) if values else None,
               seat_valid_blocks=valid)
    required = settings.estimator.evaluation_blocks
    if valid >= required:
        return []
    return [f'seat {name}: short_period: {valid} {settings.estimator.block_duration:g}-s '
            f'blocks valid on all three of its sensors of the {required} an evaluation '
            'period has']


def _within(incidents: Sequence[DataIncident], start: int, end: int) -> list[DataIncident]:
    return [i for i in incidents if start <= i.stamp_ns < end]


def _block_span(record, point: str, settings: FleetSettings) -> tuple:
    """Return the start of the point's first closed block and the end of its last."""
    ends = record.updates.column('stamp_ns', point)
    if not len(ends):
        return None, None
    block_ns = int(round(settings.estimator.block_duration * NS))   # as the estimator's
    return int(ends.min()) - block_ns, int(ends.max())
