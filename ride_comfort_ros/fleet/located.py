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
The fleet's located seconds: ``RESULTS/located/``, a Parquet dataset beside the rows.

One row per bag, point and Cc second (``LOCATED_COLUMNS``, defined once in
``reports.comfort_map``, which reads them): where the vehicle was, how fast, whether it ran,
its Cc and rolling N_MV then. Part files like the rows' (``part-*.parquet``). Results
written before it have no ``located/``: ``read_located`` then returns an empty table, and
``fleet-report`` says there is no map.
"""

from __future__ import annotations

from pathlib import Path

from .results import LOCATED_DIR, located_schema, PART_PREFIX, PART_SUFFIX, pyarrow
from ..errors import OutputError, RideComfortError
from ..reports.comfort_map import LOCATED_NAMES


def schema():
    """Return the located seconds' Arrow schema, from ``LOCATED_COLUMNS``."""
    return located_schema()


def pandas():
    """Import pandas; if absent, say how to install it."""
    try:
        import pandas as pd
    except ImportError as exc:
        raise RideComfortError('the comfort map needs pandas: pip install '
                               f"'ride_comfort_ros[fleet]'; {str(exc).splitlines()[0]}"
                               ) from None
    return pd


def located_parts(results: str | Path) -> list[Path]:
    """Return the whole part files of ``RESULTS/located/``, in name order (none: absent)."""
    directory = Path(results) / LOCATED_DIR
    if not directory.is_dir():
        return []
    return sorted(p for p in directory.iterdir()
                  if p.name.startswith(PART_PREFIX) and p.name.endswith(PART_SUFFIX))


def read_located(results: str | Path):
    """Read every located second of ``RESULTS`` as a pandas DataFrame; empty if none."""
    pd = pandas()
    parts = located_parts(results)
    if not parts:
        return pd.DataFrame({name: [] for name in LOCATED_NAMES})
    pa = pyarrow()
    import pyarrow.parquet as pq
    try:
        table = pa.concat_tables([pq.read_table(p, schema=schema()) for p in parts])
    except (OSError, ValueError) as exc:
        raise OutputError(f'RESULTS {results}: {LOCATED_DIR}/ is not readable Parquet '
                          f'({str(exc).splitlines()[0]})') from None
    # a bag's seconds written twice (a kill between its located part and its rows, then
    # the bag evaluated again) are one run's, read once
    return table.to_pandas().drop_duplicates(['content_key', 'point', 'stamp_ns'],
                                             ignore_index=True)
