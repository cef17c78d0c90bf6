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
One rule for every file or directory a command writes.

- Nothing is overwritten unless asked (``--force``): an existing output is an error.
- The parent directory must exist (a typo must not create a tree somewhere else).
- The output is written under ``NAME.partial`` and renamed to ``NAME`` when it is complete
  and closed, so ``NAME`` is never half-written. After an interrupt the output is closed
  (readable, covering what was done) and renamed too; only a kill or a power cut leaves
  ``NAME.partial``, which ``replay`` still reads.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
import shutil
from typing import Any

from .errors import OutputError

PARTIAL = '.partial'
COMMITTED: list[Path] = []      # outputs put under their name in this process, in order


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    else:
        path.unlink()


class StagedOutput:
    """``path`` to be written as ``path.partial``, then renamed by ``commit``."""

    def __init__(self, path: str | Path, force: bool = False, what: str = '--out'):
        if str(path).strip() == '':
            raise OutputError(f'{what}: empty path')
        self.path = Path(path)
        self.what = what
        if self.path.name in ('', '.', '..'):
            raise OutputError(f'{what} {path}: not a file or directory name')
        parent = self.path.parent
        if not parent.is_dir():
            raise OutputError(f'{what} {path}: directory {parent} does not exist')
        if self.path.exists() and not force:
            raise OutputError(f'{what} {path}: exists already; not overwriting (--force '
                              'replaces it)')
        self.force = force
        self.partial = self.path.with_name(self.path.name + PARTIAL)
        if self.partial.exists():
            if not force:
                raise OutputError(f'{what} {path}: {self.partial} is left from an interrupted '
                                  'run (replay reads it); move it away or use --force')
            _remove(self.partial)

    def discard(self) -> None:
        """Remove the partial output (nothing in it is worth keeping: no result, no record)."""
        if self.partial.exists():
            _remove(self.partial)

    def commit(self) -> Path:
        """Put the finished output under its name (replacing the old one only with force)."""
        if self.path.exists() or self.path.is_symlink():
            if not self.force:      # appeared while we were writing: keep both
                raise OutputError(f'{self.what} {self.path}: appeared while writing; the '
                                  f'output is kept as {self.partial}')
            old = self.path.with_name(self.path.name + '.replaced')
            if old.exists():
                _remove(old)
            os.replace(self.path, old)
            os.replace(self.partial, self.path)
            _remove(old)
        else:
            os.replace(self.partial, self.path)
        COMMITTED.append(self.path)
        return self.path


def strict_json(value: Any, sort_keys: bool = False) -> str:
    """JSON for tools: a value that does not exist (NaN, inf) is null, never NaN."""
    def clean(x: Any) -> Any:
        if isinstance(x, float) and not math.isfinite(x):
            return None
        if isinstance(x, dict):
            return {str(k): clean(v) for k, v in x.items()}
        if isinstance(x, (list, tuple)):
            return [clean(v) for v in x]
        return x
    return json.dumps(clean(value), allow_nan=False, sort_keys=sort_keys)
