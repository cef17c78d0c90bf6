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
Where ``fleet.bag_rows`` runs: a local process pool or a Dask cluster; the run around it.

Both engines run the same function on the same (bag, key) items and hand back each bag's
rows as it finishes; the rows do not depend on the engine, the worker count or the order
(the results are read back sorted). ``run_fleet`` skips the bags already in RESULTS,
writes the rows a part at a time, and on an interrupt writes what is finished first.
"""

from __future__ import annotations

import collections
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
import multiprocessing
import os
import signal
import sys
import time
from typing import Any, Iterator, Sequence

from .results import ResultsStore
from .rows import BAG, bag_rows, content_key, error_row, FleetSettings
from .. import interrupts
from ..errors import RideComfortError

LOCAL, DASK = 'local', 'dask'
FLUSH_BAGS = 32             # a part is written every this many finished bags ...
FLUSH_SECONDS = 30.0        # ... or this many seconds, whichever comes first
# Dask's periodic housekeeping, which shares the two cores with the bags: the event-loop
# watchdog (20 ms), psutil's system sampling (0.5 s) and memory checks (0.1 s) made a bag
# about 13 % slower on 2 busy workers than in the process pool
QUIET_DASK = {'distributed.admin.tick.interval': '1s',
              'distributed.admin.system-monitor.interval': '5s',
              'distributed.worker.memory.monitor-interval': '1s'}


def _evaluate(item: tuple[str, str], settings: FleetSettings) -> list[dict[str, Any]]:
    bag, key = item
    return bag_rows(bag, settings, key)


def _ignore_signals() -> None:
    # a Ctrl-C at the terminal reaches the whole process group: the parent decides (it
    # writes what is finished, then stops the workers); a worker must not die mid-bag first
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _pool(workers: int) -> ProcessPoolExecutor:
    # spawn, not fork: the parent may hold threads (rclpy, a progress bar) and a fork
    # copies their locks held
    return ProcessPoolExecutor(workers, multiprocessing.get_context('spawn'),
                               initializer=_ignore_signals)


def _workers(pool: ProcessPoolExecutor) -> list:
    """Return the pool's worker processes (private: the executor has no API for them)."""
    return list((getattr(pool, '_processes', None) or {}).values())


def _deaths(processes) -> str:
    """How the pool's dead workers ended, e.g. 'killed by SIGKILL' (the OOM killer's)."""
    for process in processes:
        # a broken pool fails its futures before it has reaped the dead worker: until
        # then its exit code reads None
        process.join(timeout=1.0)
    codes = {p.exitcode for p in processes if p.exitcode not in (None, 0)}
    # the pool terminates its other workers (SIGTERM) once one died: that is not the cause
    cause = sorted(codes - {-signal.SIGTERM} or codes)
    said = [f'killed by {interrupts.name(-c)}' if c < 0 else f'exit code {c}' for c in cause]
    return ', '.join(said) or 'ended'


class LocalEngine:
    """
    A process pool on this machine (no extra dependency).

    A worker that dies (the OOM killer, a crash in a library) breaks the whole pool: every
    bag not finished fails with BrokenProcessPool, and which of them killed it is not said.
    So the pool is rebuilt, and the bags that had been handed out (at most 2 workers + 1:
    those in the workers and those in the pool's call queue, workers + 1 deep) are
    evaluated again one at a time, each in a pool of its own, where a death is that bag's:
    its error row says so. The bags not yet handed out go back into the new pool.
    """

    name = LOCAL

    def __init__(self, workers: int):
        self.workers = workers
        self._pool = _pool(workers)

    def run(self, items: Sequence[tuple[str, str]],
            settings: FleetSettings) -> Iterator[list[dict[str, Any]]]:
        todo, breaks = list(items), collections.Counter[tuple[str, str]]()
        while todo:
            futures = {self._pool.submit(_evaluate, item, settings): item for item in todo}
            pending, handed_out, broken = set(futures), set(), False
            # now: spawned by submit; the pool may forget them once it is broken
            processes = _workers(self._pool)
            while pending and not broken:
                done, pending = wait(pending, timeout=0.2, return_when=FIRST_COMPLETED)
                interrupts.check()
                # running: in a worker or in the pool's one-deep call queue
                handed_out |= {f for f in pending if f.running()}
                for future in done:
                    if isinstance(future.exception(), BrokenProcessPool):
                        broken = True
                    else:
                        yield future.result()
            if not broken:
                return
            lost = [f for f in futures if not f.done() or
                    isinstance(f.exception(), BrokenProcessPool)]
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = _pool(self.workers)
            breaks.update(futures[f] for f in lost)
            # handed out, as last seen (every 0.2 s); a bag that kills its worker sooner
            # than that is caught the second time it is lost
            suspects = [f for f in lost if f in handed_out or breaks[futures[f]] > 1]
            print(f'fleet: a worker process died ({_deaths(processes)}); the {len(suspects)} '
                  'bag(s) it may have held are evaluated again one at a time',
                  file=sys.stderr, flush=True)
            for future in suspects:
                yield self._alone(futures[future], settings)
            isolated = set(suspects)
            todo = [futures[f] for f in lost if f not in isolated]   # still largest first

    def _alone(self, item: tuple[str, str], settings: FleetSettings) -> list[dict[str, Any]]:
        """Evaluate one bag in a pool of its own; a death there is the bag's error row."""
        pool = _pool(1)
        try:
            future = pool.submit(_evaluate, item, settings)
            # now: spawned by submit; the pool may forget them once it is broken
            processes = _workers(pool)
            while True:
                done, _ = wait([future], timeout=0.2)
                interrupts.check()
                if done:
                    break
            if isinstance(future.exception(), BrokenProcessPool):
                how = _deaths(processes)
                return [error_row(item[0], item[1], settings,
                                  f'bag {item[0]}: the worker process evaluating it died '
                                  f'({how}; out of memory?)')]
            return future.result()
        finally:
            _stop(pool)

    def close(self, interrupted: bool = False) -> None:
        if interrupted:
            _stop(self._pool)
        else:
            self._pool.shutdown(wait=True, cancel_futures=True)


def _stop(pool: ProcessPoolExecutor) -> None:
    """Stop the pool's workers now, then shut it down."""
    # shutdown() alone would wait for every running bag to end (minutes for a long one);
    # what they would give is not written anyway (an interrupt), so they are stopped
    terminate = getattr(pool, 'terminate_workers', None)   # Python >= 3.14
    if terminate is not None:
        terminate()
    else:
        for process in _workers(pool):
            process.terminate()
    pool.shutdown(wait=True, cancel_futures=True)


class DaskEngine:
    """A Dask cluster: joined at ``address``, or a LocalCluster bound to 127.0.0.1."""

    name = DASK

    def __init__(self, workers: int, address: str | None = None):
        try:
            import distributed
        except ImportError:
            raise RideComfortError('--engine dask needs dask.distributed: pip install '
                                   "'ride_comfort_ros[fleet]'") from None
        import logging
        self._cluster = None
        if address is None:
            import dask
            # Dask's nanny starts workers with MALLOC_TRIM_THRESHOLD_=65536, which turns
            # off glibc's adaptive thresholds: the estimator's temporary arrays are then
            # mapped and unmapped anew, 35 % slower per bag (measured, 1 worker); its
            # statistical profiler samples the worker every 10 ms on top
            environ = dict(dask.config.get('distributed.nanny.pre-spawn-environ', {}))
            environ.pop('MALLOC_TRIM_THRESHOLD_', None)
            with dask.config.set({'distributed.nanny.pre-spawn-environ': environ,
                                  'distributed.worker.profile.enabled': False,
                                  **QUIET_DASK}):
                # every listener (scheduler, nannies, workers) on loopback, no dashboard
                self._cluster = distributed.LocalCluster(
                    n_workers=workers, threads_per_worker=1, processes=True,
                    host='127.0.0.1', dashboard_address=None, worker_dashboard_address=None,
                    # CRITICAL: a worker whose heartbeat meets the scheduler closing (an
                    # interrupt) logs an ERROR with a traceback; a bag's failure comes back
                    # as its row, not as a log line
                    silence_logs=logging.CRITICAL)
            self.client = distributed.Client(self._cluster)
        else:
            try:
                self.client = distributed.Client(address, timeout='20s')
            except (OSError, TimeoutError, ValueError) as exc:
                raise RideComfortError(f'--address {address}: no Dask scheduler answered '
                                       f'({exc})') from None
        self.workers = len(self.client.scheduler_info().get('workers', {})) or workers
        self._futures: list = []

    def listeners(self) -> list[str]:
        """Addresses of the scheduler and every worker (for the loopback check)."""
        info = self.client.scheduler_info()
        return [info['address']] + list(info.get('workers', {}))

    def run(self, items: Sequence[tuple[str, str]],
            settings: FleetSettings) -> Iterator[list[dict[str, Any]]]:
        import distributed
        items = list(items)
        # pure=False: a bag evaluated twice (a rerun) is evaluated again, not looked up
        self._futures = self.client.map(_evaluate, items, settings=settings, pure=False)
        item_of = dict(zip(self._futures, items))
        for future in distributed.as_completed(self._futures):
            interrupts.check()
            try:
                rows = future.result()
            except distributed.KilledWorker as exc:
                # the scheduler gave the bag to other workers after each death, and gave up
                # after distributed.scheduler.allowed-failures of them: the bag's error
                bag, key = item_of[future]
                rows = [error_row(bag, key, settings, f'bag {bag}: every worker evaluating '
                                  f'it died (out of memory?): {exc}'.splitlines()[0])]
            yield rows

    def close(self, interrupted: bool = False) -> None:
        if self._futures:
            self.client.cancel(self._futures)
        self.client.close()
        if self._cluster is not None:
            self._cluster.close()


def check_engine(engine: str, address: str | None) -> None:
    """Refuse an unknown engine, or an address for an engine that joins nothing."""
    if engine not in (LOCAL, DASK):
        raise RideComfortError(f'--engine {engine}: one of {LOCAL}, {DASK}')
    if address is not None and engine != DASK:
        raise RideComfortError('--address: only with --engine dask')


def open_engine(engine: str, workers: int, address: str | None = None):
    """Start the engine named ``engine`` with ``workers`` worker processes."""
    check_engine(engine, address)
    return LocalEngine(workers) if engine == LOCAL else DaskEngine(workers, address)


@dataclass
class FleetSummary:
    """What a fleet run did."""

    bags: int = 0                       # found
    skipped: int = 0                    # already in RESULTS (or the same content twice)
    evaluated: int = 0                  # this run, failed ones included
    failed: list[str] = field(default_factory=list)     # their one-line errors
    rows: int = 0                       # written this run
    messages: int = 0                   # IMU messages read this run
    wall_seconds: float = 0.0
    parts: list[str] = field(default_factory=list)
    removed: list[str] = field(default_factory=list)    # unfinished parts of a killed run
    interrupted: int = 0


def _keys(bags: Sequence[str], settings: FleetSettings) -> tuple[list, list]:
    """(bag, key) of every bag; the rows of the bags whose files cannot even be read."""
    items, failed = [], []
    for bag in bags:
        try:
            items.append((bag, content_key(bag)))
        except (RideComfortError, OSError) as exc:
            # keyed by path, so that a rerun does not try it again and again
            failed.append(error_row(bag, f'unreadable:{bag}', settings,
                                    str(exc).splitlines()[0]))
    return items, failed


def _progress(summary: FleetSummary, todo: int, start: float, bag: str, error: bool) -> None:
    if not sys.stderr.isatty():     # a batch job's log: a line per bag
        print(f"fleet: {summary.evaluated}/{todo} bags: {bag}{' (failed)' if error else ''}",
              file=sys.stderr, flush=True)
        return
    rate = summary.messages / max(time.monotonic() - start, 1e-9)
    sys.stderr.write(f'\rfleet: {summary.evaluated}/{todo} bags, {len(summary.failed)} '
                     f'failed, {rate:,.0f} IMU messages/s ')
    if summary.evaluated >= todo:
        sys.stderr.write('\n')
    sys.stderr.flush()


def run_fleet(bags: Sequence[str], settings: FleetSettings, store: ResultsStore,
              engine: str = LOCAL, workers: int | None = None,
              address: str | None = None) -> FleetSummary:
    """Evaluate every bag not yet in ``store`` and write its rows there."""
    start = time.monotonic()
    summary = FleetSummary(bags=len(bags))
    summary.removed = store.remove_temporaries()
    done = store.keys()
    items, unreadable = _keys(bags, settings)
    todo: list[tuple[str, str]] = []
    for bag, key in items:
        if key in done:
            summary.skipped += 1
        else:
            done.add(key)               # the same content found twice is evaluated once
            todo.append((bag, key))
    unreadable = [r for r in unreadable if r['content_key'] not in done]
    # largest first: the pool ends together instead of waiting on one long bag at the end
    todo.sort(key=lambda item: -_size(item[0]))
    buffer: list[dict[str, Any]] = list(unreadable)
    located: list[dict[str, list]] = []     # the buffered bags' located seconds
    summary.evaluated += len(unreadable)
    summary.failed += [r['error'] for r in unreadable]
    last_flush = time.monotonic()

    def flush() -> None:
        nonlocal buffer, located, last_flush
        # the located seconds first: a rerun skips a bag by its rows' key, so rows written
        # before a kill would leave its map data lost for good; seconds written twice (a
        # kill between the two, then the bag again) are read once (fleet.located)
        store.write_located(located)
        part = store.write(buffer)
        if part is not None:
            summary.parts.append(str(part))
            summary.rows += len(buffer)
        buffer, located, last_flush = [], [], time.monotonic()

    runner = None
    try:
        if todo:
            runner = open_engine(engine, workers or os.cpu_count() or 1, address)
            for rows in runner.run(todo, settings):
                buffer += rows
                located.append(getattr(rows, 'located', {}))
                summary.evaluated += 1
                errors = [r['error'] for r in rows if r['error']]
                summary.failed += errors
                summary.messages += sum(r['messages'] or 0 for r in rows if r['kind'] == BAG)
                _progress(summary, len(todo) + len(unreadable), start, rows[0]['bag'],
                          bool(errors))
                if summary.evaluated % FLUSH_BAGS == 0 or \
                        time.monotonic() - last_flush > FLUSH_SECONDS:
                    flush()
        flush()
    except KeyboardInterrupt as exc:
        summary.interrupted = interrupts.signum(exc)
        with interrupts.uninterrupted():
            flush()
    finally:
        if runner is not None:
            with interrupts.uninterrupted():
                runner.close(interrupted=bool(summary.interrupted))
    summary.wall_seconds = time.monotonic() - start
    return summary


def _size(bag: str) -> int:
    try:
        if os.path.isdir(bag):
            return sum(e.stat().st_size for e in os.scandir(bag) if e.is_file())
        return os.path.getsize(bag)
    except OSError:
        return 0
