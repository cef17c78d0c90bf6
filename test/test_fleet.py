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
``ride-comfort fleet`` and ``fleet-report`` on a generated fleet.

Two vehicles, a vehicle named by its bag's metadata, a sqlite3 copy, a split copy, a
corrupt file. Both engines, 1 and 2 workers.

The bags are short (60 s), so the evaluation period is made 4 blocks (20 s) by a config:
several periods per bag, same code path as 5 min.
"""

import csv
import json
import os
from pathlib import Path
import re
import signal
import subprocess
import sys
import time

from mcap.reader import make_reader
from mcap.writer import Writer as McapWriter
import numpy as np
import pyarrow.parquet as pq
import pytest
from ride_comfort_ros.cli.main import main
from ride_comfort_ros.config.parameters import default_config_path
from ride_comfort_ros.fleet.results import read_results
from ride_comfort_ros.fleet.rows import COLUMN_NAMES
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import get_typestore, Stores
import yaml

CLI = [sys.executable, '-m', 'ride_comfort_ros.cli']
NS = 1_000_000_000
BLOCKS = 4                          # blocks per evaluation period in the fleet's config
IMU = [f'/carbody/{p}/imu' for p in ('centre', 'front', 'rear')]


def _simulate(out: Path, seed: int, speed: int) -> Path:
    out.parent.mkdir(parents=True, exist_ok=True)
    assert main(['simulate', '--speed', str(speed), '--duration', '60', '--seed', str(seed),
                 '--out', str(out)]) == 0
    return out


def _messages(bag: Path):
    (mcap_file,) = bag.glob('*.mcap')
    with mcap_file.open('rb') as f:
        for schema, channel, message in make_reader(f).iter_messages(log_time_order=True):
            if channel.topic in IMU:
                yield schema, channel, message


def _sqlite_copy(source: Path, out: Path) -> Path:
    """Copy the IMU topics of ``source`` into a rosbag2 sqlite3 bag (rosbags' writer)."""
    store = get_typestore(Stores.ROS2_JAZZY)
    with Writer(out, version=9, storage_plugin=StoragePlugin.SQLITE3) as writer:
        connections = {t: writer.add_connection(t, 'sensor_msgs/msg/Imu', typestore=store)
                       for t in IMU}
        for _, channel, message in _messages(source):
            writer.write(connections[channel.topic], message.log_time, message.data)
    return out


def _split_copy(source: Path, out: Path) -> Path:
    """``source`` cut in two MCAP files at half time (mcap's writer), with its metadata."""
    out.mkdir()
    messages = list(_messages(source))
    middle = (messages[0][2].log_time + messages[-1][2].log_time) // 2
    names = ['split_0.mcap', 'split_1.mcap']
    for k, name in enumerate(names):
        with (out / name).open('wb') as handle:
            writer = McapWriter(handle)
            writer.start(profile='ros2', library='test')
            ids: dict[str, int] = {}
            for schema, channel, message in messages:
                if (message.log_time >= middle) != bool(k):
                    continue
                if channel.topic not in ids:
                    schema_id = writer.register_schema(schema.name, schema.encoding,
                                                       schema.data)
                    ids[channel.topic] = writer.register_channel(
                        channel.topic, channel.message_encoding, schema_id)
                writer.add_message(ids[channel.topic], message.log_time, message.data,
                                   message.publish_time)
            writer.finish()
    meta = yaml.safe_load((source / 'metadata.yaml').read_text())
    info = meta['rosbag2_bagfile_information']
    info['relative_file_paths'] = names
    info.pop('files', None)
    info.pop('custom_data', None)
    (out / 'metadata.yaml').write_text(yaml.safe_dump(meta))
    return out


@pytest.fixture(scope='module')
def fleet(tmp_path_factory):
    root = tmp_path_factory.mktemp('fleet')
    bags = root / 'archive'
    a1 = _simulate(bags / 'vehicle_A' / 'day1' / 'run_1', 1, 250)
    _simulate(bags / 'vehicle_A' / 'day2' / 'run_2', 2, 200)
    b1 = _simulate(bags / 'vehicle_B' / 'run_3', 3, 300)
    _sqlite_copy(a1, bags / 'vehicle_B' / 'as_sqlite')
    _split_copy(b1, bags / 'vehicle_B' / 'as_split')
    named = _simulate(bags / 'unsorted' / 'run_4', 4, 250)
    meta = yaml.safe_load((named / 'metadata.yaml').read_text())
    meta['rosbag2_bagfile_information']['custom_data'].update(vehicle_id='C7', run_id='r4')
    (named / 'metadata.yaml').write_text(yaml.safe_dump(meta))
    (bags / 'broken').mkdir()
    (bags / 'broken' / 'corrupt.mcap').write_bytes(b'\x89MCAP0\r\n' + b'\xff' * 5000)
    config = yaml.safe_load(default_config_path().read_text())
    config['comfort_estimator']['ros__parameters']['evaluation_blocks'] = BLOCKS
    (root / 'fleet.yaml').write_text(yaml.safe_dump(config))
    (root / 'vehicles.yaml').write_text("'*/vehicle_A/*': A\n'*/vehicle_B/*': B\n")
    return root


def _fleet(fleet: Path, out: str, *extra: str) -> subprocess.CompletedProcess:
    return subprocess.run(CLI + ['fleet', str(fleet / 'archive'), '--out', str(fleet / out),
                                 '--config', str(fleet / 'fleet.yaml'),
                                 '--vehicles', str(fleet / 'vehicles.yaml'), *extra],
                          capture_output=True, text=True, timeout=300)


@pytest.fixture(scope='module')
def reference(fleet):
    done = _fleet(fleet, 'local_2', '--workers', '2')
    assert done.returncode == 0, done.stderr
    return read_results(fleet / 'local_2'), done


def _replay_json(fleet: Path, bag: str, capsys) -> dict:
    capsys.readouterr()
    assert main(['replay', bag, '--json', '--config', str(fleet / 'fleet.yaml')]) == 0
    return json.loads(capsys.readouterr().out)


def test_rows_follow_the_contract(fleet, reference):
    table, done = reference
    assert tuple(table.column_names) == COLUMN_NAMES
    rows = table.to_pylist()
    bags = sorted({r['bag'] for r in rows})
    assert sorted(Path(b).name for b in bags) == ['as_split', 'as_sqlite', 'corrupt.mcap',
                                                  'run_1', 'run_2', 'run_3', 'run_4']
    assert '7 bags: 7 evaluated (1 failed), 0 already there' in done.stdout
    # the corrupt file: one row, its error, no point, still a row
    (broken,) = [r for r in rows if r['bag'].endswith('corrupt.mcap')]
    assert broken['kind'] == 'bag' and broken['point'] is None and broken['n_mv_en12299'] is None
    assert broken['error'].startswith('bag ') and 'corrupt.mcap' in broken['error']
    assert f"warning: {broken['error']}" in done.stdout
    good = [r for r in rows if r['error'] is None]
    # identities: the path mapping for A and B, the bag's own metadata for run_4
    vehicles = {Path(r['bag']).name: r['vehicle'] for r in good}
    assert vehicles == {'run_1': 'A', 'run_2': 'A', 'run_3': 'B', 'as_sqlite': 'B',
                        'as_split': 'B', 'run_4': 'C7'}
    assert {r['run'] for r in good if Path(r['bag']).name == 'run_4'} == {'r4'}
    for row in good:
        assert row['package_version'] and row['weighting'] == 'en12299'
        assert row['point'] in ('centre', 'front', 'rear') and row['kind'] in ('period', 'bag')


def test_bag_rows_equal_replay_json(fleet, reference, capsys):
    # the contract: a bag row is what replay --json prints for that bag, to the last bit
    rows = reference[0].to_pylist()
    for name in ('run_1', 'as_split', 'as_sqlite'):
        (bag,) = {r['bag'] for r in rows if Path(r['bag']).name == name}
        printed = _replay_json(fleet, bag, capsys)
        for row in (r for r in rows if r['bag'] == bag and r['kind'] == 'bag'):
            p = row['point']
            for key in ('n_mv_en12299', 'n_mv_vertical_en12299', 'n_mv_gaussian',
                        'valid_blocks', 'sample_rate'):
                assert row[key] == printed[key][p], (name, p, key)
            assert [row[f'a_p95_{a}'] for a in 'xyz'] == \
                [printed['a_p95'][p][a] for a in 'xyz']
            assert row['messages'] == printed['messages'][f'/carbody/{p}/imu']
            assert row['warnings'] == printed['warnings']
            assert row['n_vd'] == printed['n_vd'][p], (name, p)
            assert _methods_of_row(row) == _methods_of_values(printed, p), (name, p)


# the other methods' columns against where replay --json and the periods keep them
METHOD_KEYS = {'iso_a_w_rms': ('iso2631', 'a_w_rms'), 'vdv': ('iso2631', 'vdv'),
               'mtvv': ('iso2631', 'mtvv'), 'crest_factor': ('iso2631', 'crest_factor'),
               'wz': ('sperling_wz',)}
NEW_COLUMNS = ['n_vd'] + [f'{c}_{a}' for c in METHOD_KEYS for a in 'xyz']


def _methods_of_row(row: dict) -> dict:
    return {f'{c}_{a}': row[f'{c}_{a}'] for c in METHOD_KEYS for a in 'xyz'}


def _methods_of_values(values: dict, point: str | None = None) -> dict:
    out = {}
    for column, where in METHOD_KEYS.items():
        per_axis = values[where[0]] if point is None else values[where[0]][point]
        for key in where[1:]:
            per_axis = per_axis[key]
        # NaN (no value: e.g. a crest factor of a zero rms) is a null in the table
        out.update({f'{column}_{a}': None if per_axis[a] != per_axis[a] else per_axis[a]
                    for a in 'xyz'})
    return out


def test_period_rows_hold_the_pipelines_periods_of_every_method(fleet, reference):
    # the new columns are the pipeline's own per-period values (BlockHistory.periods),
    # bit for bit: the same floats through Parquet's float64, so no tolerance
    from argparse import Namespace
    from ride_comfort_ros.cli import estimator_inputs
    from ride_comfort_ros.pipeline.replay import replay
    _, topics, points, estimator = estimator_inputs.read(
        Namespace(config=str(fleet / 'fleet.yaml'), topics=None, points=None))
    rows = reference[0].to_pylist()
    for name in ('run_1', 'run_3'):
        (bag,) = {r['bag'] for r in rows if Path(r['bag']).name == name}
        record = replay(Path(bag), topics, points, estimator)
        for point in points:
            got = sorted((r for r in rows if r['bag'] == bag and r['point'] == point
                          and r['kind'] == 'period'), key=lambda r: r['period_start'])
            expected = record.periods[point]
            assert [r['period_start'] for r in got] == [e['period_start'] for e in expected]
            assert len(got) == 3, (name, point)        # 11 valid blocks in periods of 4
            for row, period in zip(got, expected):
                assert row['n_vd'] == period['n_vd']
                assert _methods_of_row(row) == _methods_of_values(period)
                # values, not nulls. The model moves in x and z only (no lateral dynamics):
                # y is 0 and its crest factor (0 / 0) null
                assert row['iso_a_w_rms_y'] == row['wz_y'] == 0.0
                assert row['crest_factor_y'] is None
                # a Gaussian signal's VDV over T seconds is (3 T)^(1/4) times its rms
                # (E a^4 = 3 sigma^4); 10 %: the fourth moment of 15-20 s of a 1-2 Hz
                # carbody response scatters by ~20 %, its fourth root by ~5 %
                seconds = row['valid_blocks'] * 5.0
                gaussian = (3.0 * seconds) ** 0.25 * row['iso_a_w_rms_z']
                assert row['vdv_z'] == pytest.approx(gaussian, rel=0.10), (name, point)


def test_copies_in_other_formats_give_the_same_values(reference):
    # sqlite3 (rosbags' writer) and a split MCAP (mcap's writer) hold the same messages as
    # their sources: every value of every row is the same
    rows = reference[0].to_pylist()
    values = [c for c in COLUMN_NAMES if c.startswith(('n_mv', 'a_p95', 'period', 'valid'))]
    values += NEW_COLUMNS                   # the other methods: the same too

    def of(name):
        return sorted(tuple(r[c] for c in ['point', 'kind'] + values)
                      for r in rows if Path(r['bag']).name == name)
    assert of('as_sqlite') == of('run_1') and len(of('run_1')) > 0
    assert of('as_split') == of('run_3')


def test_periods_cover_the_record(reference):
    # 60 s at 5-s blocks: 11 valid blocks after the filters settle, periods of 4 blocks
    # (20 s) from the first valid block: 4 + 4 + 3, each [start, end) of its own blocks
    rows = [r for r in reference[0].to_pylist()
            if Path(r['bag']).name == 'run_1' and r['point'] == 'centre']
    (whole,) = [r for r in rows if r['kind'] == 'bag']
    periods = sorted((r for r in rows if r['kind'] == 'period'), key=lambda r: r['period_start'])
    assert [p['valid_blocks'] for p in periods] == [4, 4, 3]
    assert sum(p['valid_blocks'] for p in periods) == whole['valid_blocks'] == 11
    assert [p['period_end'] - p['period_start'] for p in periods] == [20 * NS, 20 * NS, 15 * NS]
    assert all(a['period_end'] == b['period_start'] for a, b in zip(periods, periods[1:]))
    assert [p['warning_count'] for p in periods] == [0, 0, 1]
    assert 'short_period: 3 valid 5-s blocks of the 4' in periods[2]['warnings'][0]


@pytest.mark.parametrize('engine', [('local', '1'), ('dask', '2')])
def test_every_engine_and_worker_count_gives_the_same_rows(fleet, reference, engine):
    name = f'{engine[0]}_{engine[1]}'
    done = _fleet(fleet, name, '--engine', engine[0], '--workers', engine[1])
    assert done.returncode == 0, done.stderr
    assert read_results(fleet / name).to_pylist() == reference[0].to_pylist()


def test_an_existing_dask_cluster_is_joined_at_its_address(fleet, reference):
    # a scheduler started elsewhere (here: this process, on loopback): --address joins it
    distributed = pytest.importorskip('distributed')
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, host='127.0.0.1',
                                  dashboard_address=None) as cluster:
        done = _fleet(fleet, 'joined', '--engine', 'dask', '--address',
                      cluster.scheduler_address)
    assert done.returncode == 0, done.stderr
    assert read_results(fleet / 'joined').to_pylist() == reference[0].to_pylist()


def test_a_rerun_skips_every_bag(fleet, reference):
    parts = sorted((fleet / 'local_2').iterdir())
    done = _fleet(fleet, 'local_2')
    assert done.returncode == 0, done.stderr
    assert '7 bags: 0 evaluated (0 failed), 7 already there; 0 rows written' in done.stdout
    assert sorted((fleet / 'local_2').iterdir()) == parts


@pytest.mark.parametrize('engine, signum',
                         [('local', signal.SIGINT), ('dask', signal.SIGTERM)])
def test_an_interrupted_run_resumes_to_the_same_rows(fleet, reference, engine, signum):
    # a signal while the bags are evaluated (one worker: ~1 s per bag): what finished is
    # written whole, exit 128 + signal; the same command then does only the rest
    out = fleet / f'interrupted_{engine}'
    command = CLI + ['fleet', str(fleet / 'archive'), '--out', str(out), '--workers', '1',
                     '--engine', engine, '--config', str(fleet / 'fleet.yaml'),
                     '--vehicles', str(fleet / 'vehicles.yaml')]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True)
    seen = []
    while not any(line.startswith('fleet: 2/7 bags') for line in seen):
        seen.append(process.stderr.readline())       # a log line per finished bag
        assert seen[-1], seen
    process.send_signal(signum)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 128 + signum, err
    assert f'interrupted by {signal.Signals(signum).name} after' in err
    assert 'Traceback' not in err
    first = read_results(out).to_pylist()
    assert 2 <= len({r['bag'] for r in first}) < 7, 'the interrupt came too late'
    assert all(p.name.endswith('.parquet') for p in out.iterdir())
    done = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert read_results(out).to_pylist() == reference[0].to_pylist()


def _workers(psutil, pid: int, seen: set) -> list:
    """Return the pool's workers under ``pid`` not in ``seen`` (not the resource tracker)."""
    return [c for c in psutil.Process(pid).children(recursive=True)
            if c.pid not in seen and 'spawn_main' in ' '.join(c.cmdline())]


def _read_until(process, lines: list, text: str) -> None:
    while not any(text in line for line in lines):
        lines.append(process.stderr.readline())
        assert lines[-1], ''.join(lines)


def _kill_a_new_worker(psutil, process, seen: set) -> None:
    deadline = time.monotonic() + 60
    while not (new := _workers(psutil, process.pid, seen)):
        assert time.monotonic() < deadline and process.poll() is None
        time.sleep(0.02)
    seen.update(w.pid for w in new)
    new[0].kill()                       # SIGKILL, as the OOM killer sends it


def test_a_killed_worker_costs_only_the_bag_it_was_evaluating(fleet, reference):
    # vehicle A's two bags on one worker (~1 s per bag): the OOM killer's SIGKILL to the
    # worker during the second, then to the worker that evaluates it again on its own: that
    # bag is the one that "killed" its worker and gets an error row; the other its rows
    psutil = pytest.importorskip('psutil')
    out = fleet / 'killed_worker'
    process = subprocess.Popen(
        CLI + ['fleet', str(fleet / 'archive' / 'vehicle_A'), '--out', str(out),
               '--workers', '1',
               '--config', str(fleet / 'fleet.yaml'), '--vehicles',
               str(fleet / 'vehicles.yaml')], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        text=True)
    lines, seen = [], set()
    _read_until(process, lines, 'fleet: 1/2 bags')
    _kill_a_new_worker(psutil, process, seen)
    _read_until(process, lines, 'a worker process died (killed by SIGKILL)')
    _kill_a_new_worker(psutil, process, seen)     # the first bag evaluated alone
    out_text, err = process.communicate(timeout=300)
    err = ''.join(lines) + err
    assert process.returncode == 0, err
    assert 'Traceback' not in err
    # the bags handed out: in the worker, and in the pool's call queue (workers + 1 deep)
    held = re.search(r'the (\d) bag\(s\) it may have held', err)
    assert held and 1 <= int(held.group(1)) <= 3, err
    rows = read_results(out).to_pylist()
    died = [r for r in rows if r['error'] and 'the worker process evaluating it died' in
            r['error']]
    assert len(died) == 1, died
    assert 'killed by SIGKILL' in died[0]['error']
    assert f"{died[0]['bag']}: " in out_text         # listed among the failed bags
    others = [r for r in reference[0].to_pylist() if r['bag'] != died[0]['bag']
              and '/vehicle_A/' in r['bag']]
    assert [r for r in rows if r['bag'] != died[0]['bag']] == others != []


def test_a_dask_worker_that_dies_costs_only_the_bags_it_held(fleet, reference):
    # Dask gives a bag whose worker died to another worker, up to allowed-failures times,
    # then fails it with KilledWorker; at 0 the first death is final: the bag the worker
    # held (vehicle A's second; two bags, one worker) gets an error row, no traceback
    psutil = pytest.importorskip('psutil')
    pytest.importorskip('distributed')
    out = fleet / 'killed_dask_worker'
    process = subprocess.Popen(
        CLI + ['fleet', str(fleet / 'archive' / 'vehicle_A'), '--out', str(out),
               '--workers', '1',
               '--engine', 'dask', '--config', str(fleet / 'fleet.yaml'), '--vehicles',
               str(fleet / 'vehicles.yaml')], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        text=True, env={**os.environ, 'DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES': '0'})
    lines = []
    _read_until(process, lines, 'fleet: 1/2 bags')
    _kill_a_new_worker(psutil, process, set())
    out_text, err = process.communicate(timeout=300)
    err = ''.join(lines) + err
    assert process.returncode == 0, err
    assert 'Traceback' not in err
    rows = read_results(out).to_pylist()
    died = {r['bag'] for r in rows if r['error'] and 'every worker evaluating it died' in
            r['error']}
    assert len(died) == 1, died
    others = [r for r in reference[0].to_pylist() if r['bag'] not in died
              and '/vehicle_A/' in r['bag']]
    assert [r for r in rows if r['bag'] not in died] == others != []


def test_dask_listens_on_loopback_only():
    # every listening socket of the engine: the scheduler (this process) and each worker
    # and nanny process (its children) binds 127.0.0.1, nothing else
    psutil = pytest.importorskip('psutil')
    from ride_comfort_ros.fleet.engines import DaskEngine
    engine = DaskEngine(2)
    try:
        assert all(a.startswith('tcp://127.0.0.1:') for a in engine.listeners())
        processes = [psutil.Process()] + psutil.Process().children(recursive=True)
        listening = [c.laddr.ip for p in processes for c in p.net_connections('inet')
                     if c.status == psutil.CONN_LISTEN]
        assert len(listening) >= 5, listening     # scheduler + 2 x (nanny, worker)
        assert set(listening) == {'127.0.0.1'}, listening
    finally:
        engine.close()


def test_results_written_before_the_methods_are_read_and_resumed(fleet, reference, capsys):
    # an old RESULTS: every row but run_1's, in a part without the new columns
    import pyarrow as pa
    table = reference[0]
    old = table.drop_columns(NEW_COLUMNS).filter(pa.array(
        [Path(b).name != 'run_1' for b in table.column('bag').to_pylist()]))
    (fleet / 'old').mkdir()
    pq.write_table(old, fleet / 'old' / 'part-00000000000000000001-1-00001.parquet')
    assert 'n_vd' not in pq.read_schema(next((fleet / 'old').iterdir())).names
    # fleet resumes into it: only run_1 is evaluated, into a part with the new columns
    done = _fleet(fleet, 'old')
    assert done.returncode == 0, done.stderr
    assert '7 bags: 1 evaluated (0 failed), 6 already there' in done.stdout
    rows = read_results(fleet / 'old').to_pylist()
    assert len(rows) == table.num_rows
    new = reference[0].to_pylist()
    for row, then in zip(rows, new):
        assert (row['bag'], row['point'], row['kind'], row['period_start']) == \
            (then['bag'], then['point'], then['kind'], then['period_start'])
        if Path(row['bag']).name == 'run_1':
            assert row == then                  # the new part: every column
        else:                                   # the old part: the new columns null
            assert all(row[c] is None for c in NEW_COLUMNS)
            assert {k: v for k, v in row.items() if k not in NEW_COLUMNS} == \
                {k: v for k, v in then.items() if k not in NEW_COLUMNS}
    capsys.readouterr()
    assert main(['fleet-report', str(fleet / 'old'), '--out', str(fleet / 'old_report')]) == 0
    report = (fleet / 'old_report' / 'report.md').read_text()
    # run_1's whole periods alone have the other methods: 2 of 4 blocks per point
    for point in ('centre', 'front', 'rear'):
        assert f'| {point} | 2 |' in report.split('Other methods per point')[1], point


def test_a_parquet_reader_reads_the_results(reference, fleet):
    # pyarrow's dataset reader on the directory, as pandas, DuckDB and Spark read it
    table = pq.read_table(fleet / 'local_2')
    assert table.num_rows == reference[0].num_rows
    assert set(table.column('kind').to_pylist()) == {'period', 'bag'}


@pytest.mark.parametrize('argv, message', [
    (['nowhere', '--out', 'R'], 'fleet: nowhere: no such file or directory'),
    (['.', '--out', 'R', '--workers', '0'], '--workers 0: must be at least 1'),
    (['.', '--out', 'R', '--address', 'tcp://127.0.0.1:1'], '--address: only with --engine dask'),
    (['.', '--out', 'notes.txt'], '--out notes.txt: is a file, not a results directory'),
    (['.', '--out', 'other'],
     '--out other: holds x.csv, which is not a fleet result; not writing there'),
    (['empty', '--out', 'R'], 'fleet: no bag under empty'),
])
def test_bad_input_is_one_line(tmp_path, monkeypatch, capsys, argv, message):
    (tmp_path / 'notes.txt').write_text('mine')
    (tmp_path / 'other').mkdir()
    (tmp_path / 'other' / 'x.csv').write_text('mine')
    (tmp_path / 'empty').mkdir()
    monkeypatch.chdir(tmp_path)
    assert main(['fleet'] + argv) == 2
    assert capsys.readouterr().err.strip().splitlines() == [f'ride-comfort: error: {message}']
    assert (tmp_path / 'notes.txt').read_text() == 'mine'
    assert not (tmp_path / 'R').exists()
    os.stat(tmp_path / 'other' / 'x.csv')


def test_fleet_report_shows_the_distributions_and_the_worst_periods(fleet, reference, capsys):
    rows = reference[0].to_pylist()
    whole = [r for r in rows if r['kind'] == 'period' and r['valid_blocks'] == BLOCKS]
    assert main(['fleet-report', str(fleet / 'local_2'), '--out', str(fleet / 'report')]) == 0
    printed = capsys.readouterr().out.split()
    names = sorted(Path(p).name for p in printed)
    assert names == ['n_mv_by_point.png', 'n_mv_by_vehicle.png', 'report.md',
                     'worst_periods.csv']
    for png in ('n_mv_by_point.png', 'n_mv_by_vehicle.png'):
        assert (fleet / 'report' / png).read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    report = (fleet / 'report' / 'report.md').read_text()
    # the worst period first, to the 3 decimals printed
    worst = max(whole, key=lambda r: r['n_mv_en12299'])
    first = report.split('worst periods')[1].splitlines()[4]
    assert first.startswith(f"| {worst['n_mv_en12299']:.3f} |") and worst['bag'] in first
    # per vehicle: every vehicle with its count of whole periods
    for vehicle in ('A', 'B', 'C7'):
        count = sum(r['vehicle'] == vehicle for r in whole)
        assert f'| {vehicle} | {count} |' in report, vehicle
    assert 'corrupt.mcap' in report.split('could not be evaluated')[-1]
    # the other methods per point: the median N_VD and the largest crest factor of its
    # whole periods, to the 3 decimals printed
    methods = report.split('Other methods per point')[1].split('##')[0]
    for point in ('centre', 'front', 'rear'):
        mine = [r for r in whole if r['point'] == point]
        cells = [line for line in methods.splitlines() if line.startswith(f'| {point} |')]
        assert cells, point
        cells = cells[0].strip('|').split('|')
        assert cells[1].strip() == str(len(mine))
        assert cells[2].strip() == f"{float(np.median([r['n_vd'] for r in mine])):.3f}"
        assert cells[6].strip() == f"{max(r['crest_factor_z'] for r in mine):.3f}"
    with (fleet / 'report' / 'worst_periods.csv').open() as f:
        assert float(next(csv.DictReader(f))['n_mv_en12299']) == worst['n_mv_en12299']
    # nothing is overwritten
    assert main(['fleet-report', str(fleet / 'local_2'), '--out', str(fleet / 'report')]) == 2


def test_symlinked_bag_directories_are_followed_and_a_loop_is_entered_once(tmp_path):
    from ride_comfort_ros.fleet.rows import find_bags
    store, fleet = tmp_path / 'store', tmp_path / 'fleet'
    (store / 'run2').mkdir(parents=True)
    (store / 'run2' / 'metadata.yaml').write_text('rosbag2_bagfile_information: {}\n')
    (fleet / 'a' / 'run1').mkdir(parents=True)
    (fleet / 'a' / 'run1' / 'metadata.yaml').write_text('rosbag2_bagfile_information: {}\n')
    (fleet / 'b').mkdir()
    (fleet / 'b' / 'x.mcap').write_bytes(b'')
    (fleet / 'linked').symlink_to(store / 'run2', target_is_directory=True)
    (fleet / 'b' / 'up').symlink_to(fleet, target_is_directory=True)     # a loop
    (fleet / 'again').symlink_to(fleet / 'a', target_is_directory=True)  # run1 twice
    found = find_bags([fleet])
    assert found == [str(fleet / 'a' / 'run1'), str(fleet / 'b' / 'x.mcap'),
                     str(fleet / 'linked')]
