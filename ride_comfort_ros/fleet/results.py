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
The fleet's results: a directory of Parquet files, one table (``fleet.COLUMNS``).

Rows are written as they come, a part file at a time (``part-*.parquet``), each under a
temporary name and renamed when whole: a run stopped at any instant leaves only whole
parts, and a rerun reads their content keys and goes on. A part is never rewritten. The
directory is a Parquet dataset as pandas, polars, DuckDB and Spark read one
(``pandas.read_parquet(DIR)``, ``duckdb: FROM 'DIR/*.parquet'``, ``spark.read.parquet``).
"""

from __future__ import annotations

import os
from pathlib import Path
import time
from typing import Any, Sequence

from .rows import COLUMNS
from .. import interrupts
from ..errors import OutputError, RideComfortError
from ..reports.comfort_map import LOCATED_COLUMNS

PART_PREFIX, PART_SUFFIX = 'part-', '.parquet'
TEMPORARY = '.partial'          # a part being written; left by a kill, removed by a rerun
LOCATED_DIR = 'located'         # the located seconds' dataset inside RESULTS (located.py)
SORT_KEYS = ('bag', 'kind', 'point', 'period_start')


def pyarrow():
    """Import pyarrow and pyarrow.parquet; if absent, say how to install them."""
    return _arrow()[0]


def _arrow():
    """Return (pyarrow, pyarrow.parquet), or the one-line error of ``pyarrow``."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError as exc:
        # pyarrow 26 installs beside numpy 1.x and refuses at import (needs numpy >= 2)
        hint = " (with numpy 1.x: pip install 'pyarrow<26')" if 'NumPy' in str(exc) else ''
        raise RideComfortError(f"fleet needs pyarrow: pip install 'ride_comfort_ros[fleet]'"
                               f'{hint}; {str(exc).splitlines()[0]}') from None
    return pa, pq


def schema():
    """Return the results' Arrow schema, from ``fleet.COLUMNS``."""
    pa = pyarrow()
    types = {'string': pa.string(), 'int64': pa.int64(), 'float64': pa.float64(),
             'list<string>': pa.list_(pa.string())}
    return pa.schema([(name, types[kind]) for name, kind in COLUMNS])


def located_schema():
    """Return the Arrow schema of RESULTS/located/ (``comfort_map.LOCATED_COLUMNS``)."""
    pa = pyarrow()
    types = {'string': pa.string(), 'int64': pa.int64(), 'float64': pa.float64(),
             'bool': pa.bool_()}
    return pa.schema([(name, types[kind]) for name, kind in LOCATED_COLUMNS])


def _is_part(name: str) -> bool:
    return name.startswith(PART_PREFIX) and name.endswith(PART_SUFFIX)


def _is_temporary(name: str) -> bool:
    return name.endswith(PART_SUFFIX + TEMPORARY)


class ResultsStore:
    """The RESULTS directory of ``ride-comfort fleet``."""

    def __init__(self, path: str | Path, what: str = '--out'):
        self.path = Path(path)
        self.what = what
        if str(path).strip() == '':
            raise OutputError(f'{what}: empty path')
        if self.path.exists() and not self.path.is_dir():
            raise OutputError(f'{what} {path}: is a file, not a results directory')
        if not self.path.parent.is_dir():
            raise OutputError(f'{what} {path}: directory {self.path.parent} does not exist')
        if self.path.is_dir():
            foreign = [p.name for p in self.path.iterdir() if not self._ours(p.name)]
            if foreign:
                raise OutputError(f'{what} {path}: holds {foreign[0]}, which is not a fleet '
                                  'result; not writing there')
        self._written = 0

    @staticmethod
    def _ours(name: str) -> bool:
        return _is_part(name) or _is_temporary(name) or name == LOCATED_DIR

    def parts(self) -> list[Path]:
        """Return the whole part files, in name order."""
        if not self.path.is_dir():
            return []
        return sorted(p for p in self.path.iterdir() if _is_part(p.name))

    def keys(self) -> set[str]:
        """Content keys of every bag already in the results."""
        _, pq = _arrow()
        keys: set[str] = set()
        for part in self.parts():
            try:
                column = pq.read_table(part, columns=['content_key']).column(0)
            except (OSError, ValueError) as exc:
                raise OutputError(f'{self.what} {self.path}: part {part.name} is not '
                                  f'readable Parquet ({exc}); move it away to go on') from None
            keys.update(k for k in column.to_pylist() if k)
        return keys

    def write(self, rows: Sequence[dict[str, Any]]) -> Path | None:
        """Write ``rows`` as one new part; return it (None for no rows)."""
        if not rows:
            return None
        pa, _ = _arrow()
        return self._write_table(self.path, pa.Table.from_pylist(list(rows), schema=schema()))

    def write_located(self, columns: Sequence[dict[str, list]]) -> Path | None:
        """Write bags' located seconds (``fleet.rows.located_seconds``) as a part of located/."""
        columns = [c for c in columns if c and c['stamp_ns']]
        if not columns:
            return None
        pa, _ = _arrow()
        joined = {name: [v for c in columns for v in c[name]] for name in columns[0]}
        return self._write_table(self.path / LOCATED_DIR,
                                 pa.Table.from_pydict(joined, schema=located_schema()))

    def _write_table(self, directory: Path, table) -> Path:
        _, pq = _arrow()
        self.path.mkdir(exist_ok=True)
        directory.mkdir(exist_ok=True)
        self._written += 1
        name = f'{PART_PREFIX}{time.time_ns():020d}-{os.getpid()}-{self._written:05d}'
        part = directory / (name + PART_SUFFIX)
        temporary = directory / (name + PART_SUFFIX + TEMPORARY)
        with interrupts.uninterrupted():     # a signal waits until the part is whole
            pq.write_table(table, temporary, compression='zstd')
            with temporary.open('rb') as handle:
                os.fsync(handle.fileno())
            os.replace(temporary, part)
        return part

    def remove_temporaries(self) -> list[str]:
        """Remove the unfinished parts a killed run left (their bags are evaluated again)."""
        if not self.path.is_dir():
            return []
        left = [p for d in (self.path, self.path / LOCATED_DIR) if d.is_dir()
                for p in d.iterdir() if _is_temporary(p.name)]
        for p in left:
            p.unlink()
        return [p.name for p in left]


def read_results(path: str | Path):
    """Every row of a RESULTS directory as one Arrow table, in a stable order."""
    store = ResultsStore(path, 'RESULTS')
    if not store.path.is_dir():
        raise OutputError(f'RESULTS {path}: no such directory')
    pa, pq = _arrow()
    parts = store.parts()
    if not parts:
        return pa.Table.from_pylist([], schema=schema())
    table = pa.concat_tables([pq.read_table(p, schema=schema()) for p in parts])
    return table.sort_by([(k, 'ascending') for k in SORT_KEYS])
