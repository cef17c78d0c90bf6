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
EN 12299 evaluates a running vehicle: station stops are excluded, and said (issue 28).

Recordings with stops are written by rosbags (``ride_bags``); the speed comes from a
TwistStamped topic, from NavSatFix fixes, or, with neither, from the vibration itself.
"""

import json

import numpy as np
import pytest
from ride_bags import distance_of, line_position, START_NS, write_ride
from ride_comfort_ros.cli.main import main
from ride_comfort_ros.comfort.standstill import NO_SPEED, RUNNING, STANDSTILL
from ride_comfort_ros.ride.gnss import FixScreen, FixSpeed
from ride_comfort_ros.ride.speed import block_verdict

NS = 1_000_000_000
# a run, a 40-s stop, a run: every boundary on the 5-s grid
STOPPING = [(60, 100.0), (40, 0.0), (60, 100.0)]
MOUNTED = ['--mounting', '0,0,0']               # no 120-s mounting window: short bags
METHODS = ('n_mv_en12299', 'n_mv_vertical_en12299', 'n_mv_gaussian', 'n_vd')


def replay_json(capsys, bag, *options) -> dict:
    code = main(['replay', str(bag), '--topics', '/imu', '--points', 'p', *MOUNTED, '--json',
                 *options])
    out = json.loads(capsys.readouterr().out)
    out['exit'] = code
    return out


def running_parts_alone(tmp_path):
    """Write the stopping ride's two runs, joined without the stop (the same samples)."""
    return write_ride(tmp_path / 'alone', STOPPING, seed=0, speed=True, cut=(60, 100))


@pytest.fixture(scope='module')
def stopping(tmp_path_factory):
    return write_ride(tmp_path_factory.mktemp('ride') / 'stopping', STOPPING, seed=0)


def test_a_stop_is_excluded_from_every_method_and_named(stopping, capsys):
    out = replay_json(capsys, stopping)
    running = out['running']
    assert out['exit'] == 0 and running['rule'] == 'speed'
    assert running['sources']['speed'] == {'topic': '/speed',
                                           'type': 'geometry_msgs/msg/TwistStamped'}
    # the 40 s of the stop are 8 blocks [60, 100) s: exactly those, as one interval
    stop = running['excluded']['standstill']
    assert stop['seconds'] == 40.0
    assert [(i['start_s'], i['end_s']) for i in stop['intervals']] == [(60.0, 100.0)]
    # with every block counted the stop's stillness pulls the values down: the rms over
    # n + 8 blocks of which 8 hold only the sensor's noise (1 % of the ride's level) is
    # sqrt(n / (n + 8)) of the running one's, within 1 %
    everything = replay_json(capsys, stopping, '--running', 'all')
    assert everything['running']['excluded'] == {}
    n = out['valid_blocks']['p']
    assert everything['valid_blocks']['p'] == n + 8
    assert everything['iso2631']['p']['a_w_rms']['z'] == pytest.approx(
        out['iso2631']['p']['a_w_rms']['z'] * np.sqrt(n / (n + 8)), rel=0.01)
    assert everything['n_vd']['p'] < out['n_vd']['p']


def test_the_running_blocks_give_what_the_running_parts_alone_give(
        stopping, tmp_path, capsys):
    # the contract: every method over the running blocks equals the method on a
    # recording of the running parts alone within 0.5 % (the filters' memory of the stop
    # differs from that of the first run in the block after it: the only difference)
    ride = replay_json(capsys, stopping)
    alone = replay_json(capsys, running_parts_alone(tmp_path))
    assert ride['valid_blocks'] == alone['valid_blocks']
    for key in METHODS:
        assert ride[key]['p'] == pytest.approx(alone[key]['p'], rel=5e-3), key
    for key in ('a_w_rms', 'vdv', 'mtvv'):
        for axis in 'xyz':
            assert ride['iso2631']['p'][key][axis] == pytest.approx(
                alone['iso2631']['p'][key][axis], rel=5e-3), (key, axis)
    for axis in 'xyz':
        assert ride['sperling_wz']['p'][axis] == pytest.approx(alone['sperling_wz']['p'][axis],
                                                               rel=5e-3)


def test_without_a_speed_the_vibration_finds_the_stop_and_warns(tmp_path, capsys):
    bag = write_ride(tmp_path / 'nospeed', STOPPING, seed=0, speed=False)
    out = replay_json(capsys, bag)
    assert out['running']['rule'] == 'vibration' and out['running']['sources'] == {}
    stop = out['running']['excluded']['standstill_vibration']
    # >= 95 % of the stop's 8 blocks and no running block: here all 8 and only them
    assert [(i['start_s'], i['end_s']) for i in stop['intervals']] == [(60.0, 100.0)]
    warned = [w for w in out['warnings'] if w.startswith('running: no speed source')]
    assert len(warned) == 1 and '60-100 s' in warned[0] and 'quietest second' in warned[0]


def test_a_smooth_track_at_30_kmh_is_not_taken_for_a_stop(tmp_path, capsys):
    # a smooth track at low speed: 0.02 m/s^2 vertical (a tenth of the fixture's 100 km/h
    # ride), five times the sensor's noise; its stop is still found
    slow = [(60, 30.0), (40, 0.0), (60, 30.0)]
    bag = write_ride(tmp_path / 'slow', slow, level=0.02, seed=3, speed=False)
    out = replay_json(capsys, bag)
    stop = out['running']['excluded']['standstill_vibration']
    assert [(i['start_s'], i['end_s']) for i in stop['intervals']] == [(60.0, 100.0)]
    # and with no stop at all, nothing is excluded (the rule does not apply), and it says
    # it could not tell
    bag = write_ride(tmp_path / 'nonstop', [(120, 30.0)], level=0.02, seed=4, speed=False)
    out = replay_json(capsys, bag)
    assert out['running']['excluded'] == {} and out['valid_blocks']['p'] > 15
    assert out['running']['vibration'] == {'applies': {'p': False}}
    assert sum('could not tell a stop from the ride' in w for w in out['warnings']) == 1


def test_a_smooth_slow_stretch_beside_a_stop_is_not_taken_for_one(tmp_path, capsys):
    # the package's model on the high-quality track at 30 km/h: a_w 0.0072 m/s^2 vertical
    # (ride-comfort predict --speed 30 --track high), here ~0.007 weighted against the
    # 100-km/h stretches' ~0.2 and a MEMS sensor's noise (0.004 m/s^2 a raw axis, ~0.002
    # weighted): the stop is excluded, the slow stretch is not
    ride = [(100, 100.0), (60, 30.0, 0.035), (40, 0.0), (100, 100.0)]
    bag = write_ride(tmp_path / 'mixed', ride, level=0.3, seed=6, speed=False)
    out = replay_json(capsys, bag)
    stop = out['running']['excluded']['standstill_vibration']
    assert [(i['start_s'], i['end_s']) for i in stop['intervals']] == [(160.0, 200.0)]


def test_running_speed_without_a_speed_source_is_one_line_and_exit_2(tmp_path, capsys):
    bag = write_ride(tmp_path / 'nospeed', [(30, 100.0)], seed=0, speed=False)
    code = main(['replay', str(bag), '--topics', '/imu', '--running', 'speed'])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and '--running speed needs a speed source' in err[0]


def test_gnss_gives_the_speed_and_the_place(tmp_path, capsys):
    bag = write_ride(tmp_path / 'gnss', STOPPING, seed=0, speed=False, gnss=True)
    out_dir = tmp_path / 'out'
    code = main(['replay', str(bag), '--topics', '/imu', '--points', 'p', *MOUNTED,
                 '--out', str(out_dir), '--json'])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out['running']['rule'] == 'speed'
    assert out['running']['sources'] == {'gnss': {'topic': '/fix',
                                                  'type': 'sensor_msgs/msg/NavSatFix'}}
    # differentiated fixes (2 m noise, 1 Hz, 5-s fit) stop within one block of the truth:
    # the fit's window reaches 2.5 s over the step of speed at either end
    stop = out['running']['excluded']['standstill']['intervals']
    assert len(stop) == 1 and 55.0 <= stop[0]['start_s'] <= 60.0 and \
        100.0 <= stop[0]['end_s'] <= 105.0
    rows = [r.split(',') for r in (out_dir / 'comfort_series.csv').read_text().splitlines()]
    header, rows = rows[0], rows[1:]
    col = {name: header.index(name)
           for name in ('stamp_s', 'lat', 'lon', 'distance_m', 'speed_kmh', 'excluded')}

    def column(name):
        return np.array([float(r[col[name]]) if r[col[name]] else np.nan for r in rows])

    t = column('stamp_s') - START_NS / NS
    lat, lon = column('lat'), column('lon')
    # every block between the first fix (0.5 s) and the last (159.5 s) is placed
    assert np.isfinite(lat[t < 159.5]).all() and np.isnan(lat[t == 160.0]).all()
    true_lat, true_lon = line_position(distance_of(STOPPING, t))
    # interpolated fixes of 2 m noise: within 8 m (4 sigma) of the truth
    metres = np.hypot((lat - true_lat) * 111_195, (lon - true_lon) * 111_195 * np.cos(0.838))
    assert np.nanmax(metres) < 8.0
    speed = column('speed_kmh')
    cruise = (t >= 10) & (t <= 50)
    assert np.abs(speed[cruise] - 100.0).max() < 5.0      # 0.6 m/s slope noise: 4 sigma
    # the CSVs mark what did not count: the stop's blocks, and every Cc second in them
    marked = t[np.array([r[col['excluded']] == 'standstill' for r in rows])]
    assert marked.min() == stop[0]['start_s'] + 5 and marked.max() == stop[0]['end_s']
    cc = [r.split(',') for r in (out_dir / 'comfort_cc.csv').read_text().splitlines()]
    cc_t = np.array([float(r[0]) for r in cc[1:]]) - START_NS / NS
    cc_marked = cc_t[np.array([r[cc[0].index('excluded')] == 'standstill' for r in cc[1:]])]
    assert cc_marked.min() == stop[0]['start_s'] + 1 and cc_marked.max() == stop[0]['end_s']
    assert len(cc_marked) == stop[0]['end_s'] - stop[0]['start_s']
    distance = column('distance_m')
    # the distance integrates the fixes' speed, whose noise adds ~1 m/s at the stop: 43 m
    # over its 40 s here, so within 60 m
    assert distance[t == 150][0] == pytest.approx(distance_of(STOPPING, np.array([150.0]))[0]
                                                  - distance_of(STOPPING, np.array([0.5]))[0],
                                                  abs=60.0)


def test_a_bag_with_gnss_but_no_imu_is_refused_in_one_line(tmp_path, capsys):
    bag = write_ride(tmp_path / 'gnss', [(20, 100.0)], speed=True, gnss=True, imu_topic=None)
    code = main(['replay', str(bag), '--topics', '/imu'])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and 'none of the IMU topics /imu' in err[0] and \
        'sensor_msgs/msg/Imu topics: none' in err[0]


def test_bad_fixes_are_dropped_and_counted_never_a_position():
    screen = FixScreen()
    t = (np.arange(10) * NS).tolist()
    lat = [48.0 + 1e-4 * k for k in range(10)]
    lon = [11.0] * 10
    lat[3] = float('nan')                       # a NaN
    lat[5] = 48.0 + 0.045                        # 5 km north for one fix
    status = [0] * 10
    status[7] = -1                               # no fix
    t[8] = t[6]                                  # out of time order
    got_t, got_lat, _ = screen.add(t, lat, lon, status)
    screen.finish()
    assert dict(screen.dropped) == {'not_finite': 1, 'jump': 1, 'no_fix': 1,
                                    'out_of_order': 1}
    assert got_t.tolist() == [0, NS, 2 * NS, 4 * NS, 6 * NS, 9 * NS]
    speeds = FixSpeed()
    _, v1 = speeds.add(got_t, got_lat, np.full(len(got_t), 11.0))
    _, v2 = speeds.finish()
    # 11.1 m per second north, never the jump's thousands of km/h; the last fix is alone
    # in its 5-s window (3 s after the one before), so its speed is not known
    assert np.concatenate([v1, v2])[:-1] == pytest.approx(11.12, abs=0.05)
    assert np.isnan(v2[-1])


def test_a_receiver_that_relocks_elsewhere_is_followed():
    # after an outage the fixes resume 3 km on: three that agree are the new track
    screen = FixScreen()
    t = [0, NS, 2 * NS, 3 * NS, 4 * NS, 5 * NS]
    lat = [48.0, 48.0001, 48.0002, 48.03, 48.0301, 48.0302]
    got, _, _ = screen.add(t[:4], lat[:4], [11.0] * 4, [0] * 4)
    more, _, _ = screen.add(t[4:], lat[4:], [11.0] * 2, [0] * 2)
    assert got.tolist() == t[:3] and more.tolist() == t[3:]
    assert screen.dropped['jump'] == 0


def test_fix_speeds_do_not_depend_on_chunking():
    rng = np.random.default_rng(1)
    t = np.cumsum(rng.uniform(0.5, 1.5, 200) * NS).astype(np.int64)
    lat = 48.0 + np.cumsum(rng.uniform(0, 2e-4, 200))
    lon = 11.0 + rng.normal(0, 1e-5, 200)
    whole = FixSpeed()
    a = [whole.add(t, lat, lon), whole.finish()]
    pieces = FixSpeed()
    b = [pieces.add(t[i:i + 7], lat[i:i + 7], lon[i:i + 7]) for i in range(0, 200, 7)]
    b.append(pieces.finish())
    for k in (0, 1):
        assert np.array_equal(np.concatenate([x[k] for x in a]),
                              np.concatenate([x[k] for x in b]))


@pytest.mark.parametrize('gap,verdict', [(20.0, RUNNING), (70.0, NO_SPEED)])
def test_a_gnss_outage_is_bridged_only_as_far_as_braking_allows(gap, verdict):
    # 200 km/h on both sides of an outage: a train braking at 2 m/s^2 could not reach
    # 10 km/h within 20 s (55.6 - 2 x 10 > 2.8), but could within 70 s; blocks inside it
    stamps = np.array([0, int(gap * NS)])
    speeds = np.array([200 / 3.6, 200 / 3.6])
    middle = int(gap / 2 * NS)
    assert block_verdict(stamps, speeds, middle - 2 * NS, middle + 3 * NS, 10 / 3.6) == verdict


def test_a_sample_below_the_threshold_makes_a_standstill():
    stamps = np.arange(0, 60) * NS // 10
    speeds = np.full(60, 20.0)
    speeds[33] = 1.0             # one sample at 3.6 km/h inside the block [2.5, 5) s
    assert block_verdict(stamps, speeds, 25 * NS // 10, 5 * NS, 10 / 3.6) == STANDSTILL
    assert block_verdict(stamps, speeds, 0, 25 * NS // 10, 10 / 3.6) == RUNNING


@pytest.fixture(scope='module')
def route_with_a_stop(tmp_path_factory):
    # the simulator's route: 100 km/h, a 60-s stop at 2 km; the IMUs are noiseless, so at
    # the stop the weighted levels decay towards nothing (the rule's floor holds them)
    bag = tmp_path_factory.mktemp('route') / 'stop'
    assert main(['simulate', '--speed', '100', '--duration', '200', '--route', 'default',
                 '--stops', '2000', '--dwell', '60', '--out', str(bag)]) == 0
    return bag


def test_the_simulators_stop_is_found_by_the_speed_and_by_the_vibration(route_with_a_stop,
                                                                        capsys):
    capsys.readouterr()
    by_speed = replay_json_points(capsys, route_with_a_stop)
    by_vibration = replay_json_points(capsys, route_with_a_stop, '--speed-topic', 'none',
                                      '--gnss-topic', 'none')
    assert by_speed['running']['rule'] == 'speed'
    assert by_vibration['running']['rule'] == 'vibration'
    speed_stop = _seconds(by_speed['running']['excluded']['standstill'])
    vibration_stop = _seconds(by_vibration['running']['excluded']['standstill_vibration'])
    # the blocks the vehicle stood still over the whole of (speed 0 at every sample)
    standing = _standing_blocks(route_with_a_stop)
    assert len(standing) >= 10
    # >= 95 % of them found from the vibration alone, and no block it excludes ran
    assert len(standing & vibration_stop) >= 0.95 * len(standing)
    assert vibration_stop <= speed_stop
    # the speed rule excludes them all, and the slow approach and departure too
    assert standing <= speed_stop


def replay_json_points(capsys, bag, *options) -> dict:
    code = main(['replay', str(bag), '--json', *options])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    return out


def _seconds(excluded: dict) -> set[int]:
    """Return the 5-s blocks (their start, s from the record's start) of an exclusion."""
    return {int(s) for i in excluded['intervals'] for s in np.arange(i['start_s'], i['end_s'], 5)}


def _standing_blocks(bag) -> set[int]:
    from rosbags.highlevel import AnyReader
    stamps, speeds = [], []
    with AnyReader([bag]) as reader:
        conns = [c for c in reader.connections if c.topic == '/vehicle/speed']
        for conn, _, raw in reader.messages(connections=conns):
            m = reader.deserialize(raw, conn.msgtype)
            stamps.append(m.header.stamp.sec + m.header.stamp.nanosec / 1e9)
            speeds.append(m.twist.linear.x)
    t = np.array(stamps) - 1000.0          # simulated time starts at 1000 s
    v = np.array(speeds)
    return {int(b) for b in range(0, int(t.max()) - 5, 5)
            if np.all(v[(t >= b) & (t <= b + 5)] == 0.0)}


def test_the_report_page_says_which_blocks_counted(route_with_a_stop, tmp_path, capsys):
    # the report: the rule, its sources, the stop's interval and N_MV per speed class, the
    # same numbers as replay --json's running object
    out = replay_json_points(capsys, route_with_a_stop)
    assert main(['report', str(route_with_a_stop), '--out', str(tmp_path / 'page')]) == 0
    page = (tmp_path / 'page' / 'report.html').read_text()
    section = page.split('<h2>Running: which blocks counted</h2>')[1].split('<h2>')[0]
    stop = out['running']['excluded']['standstill']
    assert 'the speed rule: above 10 km/h' in section and '/vehicle/gnss/fix' in section
    assert ', '.join(f"{i['start_s']:.0f}–{i['end_s']:.0f} s" for i in stop['intervals']) \
        in section
    classes = out['running']['speed_classes']
    assert len(classes) >= 3 and section.count('<tr>') >= 1 + len(classes)
    top = classes[-1]
    assert f"{top['from_kmh']:g}–{top['to_kmh']:g}" in section
    assert f"{top['n_mv_en12299']['centre']:.3f}" in section


def test_speed_samples_not_after_the_last_or_not_a_speed_are_dropped_in_any_chunking():
    from ride_comfort_ros.ride.speed import SpeedSeries
    stamps, speeds = [1, 2, 2, 5, 3, 7, 6, 8, 7, 9], [1, 2, 3, np.nan, 4, -1, 1, 1, 1, 1]
    for cut in range(len(stamps) + 1):
        series = SpeedSeries()
        series.add(stamps[:cut], speeds[:cut])
        series.add(stamps[cut:], speeds[cut:])
        # a NaN and a negative are no speed; a repeated or earlier stamp is not after the last
        assert (series.stamps.tolist(), series.speeds.tolist(), series.dropped) == \
            ([1, 2, 3, 6, 8, 9], [1.0, 2.0, 4.0, 1.0, 1.0, 1.0], 4), cut


def test_the_scalar_great_circle_is_the_arrays():
    # the screen's per-fix distance (plain floats) against the array one, to the last bits
    from ride_comfort_ros.ride.gnss import _great_circle, great_circle
    rng = np.random.default_rng(5)
    for lat1, lon1, lat2, lon2 in rng.uniform([-89, -179, -89, -179], [89, 179, 89, 179],
                                              (200, 4)):
        assert _great_circle(lat1, lon1, lat2, lon2) == pytest.approx(
            float(great_circle(lat1, lon1, lat2, lon2)), rel=1e-12, abs=1e-6)
    # one degree of a meridian on the 6 371 008.8-m sphere: 111 195 m
    assert _great_circle(48.0, 11.0, 49.0, 11.0) == pytest.approx(111_195.08, abs=0.01)


@pytest.mark.parametrize('where', ['cold start', 'relock'])
def test_a_fix_5_km_off_never_makes_a_speed_of_thousands_of_kmh(where):
    # a standing receiver at 1 Hz whose first fix is 5 km off (a cold start), or that
    # relocks 5 km away and stays there: no fitted speed above 540 km/h, and no
    # kilometres travelled while standing (a window never spans the step)
    from ride_comfort_ros.ride.located import RideTrack
    track = RideTrack()
    t = np.arange(60) * NS
    lat = np.full(60, 48.0)
    if where == 'cold start':
        lat[0] += 0.045
    else:
        lat[30:] += 0.045
    track.add_fixes(t, lat, np.full(60, 11.0), np.zeros(60))
    track.finish()
    speeds = track.speed.speeds
    assert len(speeds) >= 50 and speeds.max() < 1.0        # standing: below 3.6 km/h
    travelled = track.at([59 * NS])['distance_m'][0]
    assert travelled < (60.0 if where == 'cold start' else 120.0)
    if where == 'cold start':   # the lone first fix is no position: dropped as a jump
        assert track.screen.dropped['jump'] == 1 and track.fixes['lat'].max() < 48.001
        assert np.isnan(track.at([NS // 2])['lat'][0])


def test_without_a_speed_topic_the_fixes_give_the_speed_and_a_speed_topic_wins():
    from ride_comfort_ros.ride.located import RideTrack
    track = RideTrack()
    t = np.arange(20) * NS
    lat = 48.0 + np.arange(20) * 10.0 / 111_195        # 10 m/s north
    track.add_fixes(t, lat, np.full(20, 11.0), np.zeros(20))
    assert track.speed is track.fitted and track.speed.speeds[5] == pytest.approx(10.0, 1e-3)
    track.add_speed(t, np.full(20, 30.0))
    assert track.speed is track.measured and track.at([5 * NS])['speed_kmh'][0] == 108.0


def test_located_seconds_written_twice_are_read_once(tmp_path):
    # a kill between a bag's located part and its rows part, then the bag again: its
    # seconds are in located/ twice and must count as one run's
    pytest.importorskip('pyarrow')
    pytest.importorskip('pandas')
    from ride_comfort_ros.fleet.located import read_located
    from ride_comfort_ros.fleet.results import ResultsStore
    seconds = {'content_key': ['k'] * 3, 'bag': ['b'] * 3, 'vehicle': [None] * 3,
               'run': [None] * 3, 'point': ['p'] * 3, 'stamp_ns': [1, 2, 3],
               'lat': [48.0] * 3, 'lon': [11.0] * 3, 'distance_m': [0.0, 1.0, 2.0],
               'speed_kmh': [3.6] * 3, 'running': [True] * 3, 'cc_x': [0.1] * 3,
               'cc_y': [0.1] * 3, 'cc_z': [0.1] * 3, 'n_mv': [None] * 3}
    store = ResultsStore(tmp_path / 'results')
    store.write_located([seconds])
    store.write_located([seconds])
    table = read_located(tmp_path / 'results')
    assert len(table) == 3 and table['stamp_ns'].tolist() == [1, 2, 3]
