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
A train on a route: speed profile, stops, the track read in space, rough sections, GNSS.

The track is a profile in space: at a varying speed each axle reads it at its own position
``x(t) + direction * s_j``, and its rate is ``d eta/dx * direction * v(t)``
(docs/time-domain.md). These tests pin that, the kinematics of a stop, the geometry of
the fixes, and what a bag of a route run holds, read back by rosbags.
"""

import json
from pathlib import Path

import numpy as np
import pytest
from ride_comfort_ros.comfort.weighting import cached_digital_sos
from ride_comfort_ros.model.gnss import GnssReceiver
from ride_comfort_ros.model.prediction import predict
from ride_comfort_ros.model.route import default_route, plan, radii, Route
from ride_comfort_ros.model.simulation import TRACK_MARGIN, TrackVehicleSimulation
from ride_comfort_ros.model.track import KMH, ROUGHNESS_A, section_map, TrackProfile
from ride_comfort_ros.model.vehicle import VehicleModel
from rosbags.highlevel import AnyReader
from rosbags.typesys import get_typestore, Stores
from scipy.integrate import quad
from scipy.signal import sosfilt
import yaml

FS = 500.0
A_LOW = ROUGHNESS_A['low']
CRUISE = 250 * KMH


def _run(vehicle, motion, seconds, chunk=500, sections=None, seed=0):
    """Simulate ``seconds``; return time, speed, eta (n, 4), carbody acceleration (n, 3)."""
    sim = TrackVehicleSimulation(vehicle, CRUISE, A_LOW, seed, FS, motion=motion,
                                 sections=sections)
    eta, speed, acceleration = [], [], []
    total = int(seconds * FS)
    done = 0
    while done < total:
        c = sim.step(min(chunk, total - done))
        done += len(c.stamps_ns)
        eta.append(c.irregularity)
        speed.append(c.speed)
        acceleration.append(c.carbody.acceleration)
    return (np.arange(total) / FS, np.concatenate(speed), np.vstack(eta),
            np.vstack(acceleration))


def _weighted(acceleration):
    return sosfilt(cached_digital_sos('en12299', FS), acceleration, axis=0)


@pytest.fixture(scope='module')
def with_a_stop(vehicle):
    """~24 min on the default route at 250 km/h with one 60-s stop at 45 km: ~20 min cruise."""
    motion = plan(default_route(), CRUISE, 1.0, 0.8, [45_000.0], 60.0)
    t, v, eta, a = _run(vehicle, motion, 1480.0)
    return motion, t, v, eta, a, _weighted(a)


def test_the_cruise_parts_match_the_constant_speed_prediction(vehicle, with_a_stop):
    # Between its stops the train cruises at 250 km/h; 20 s after each speed change the
    # vehicle has forgotten it (~18 time constants of its slowest mode), so the cruise is
    # the constant-speed ride the spectral prediction describes. Record: ~19.5 min of
    # cruise (the longest this test affords: a 20-min run scatters by ~1 % of the rms from
    # seed to seed, test_time_vs_frequency.py measured 0.985-1.009); discretisation biases
    # < 0.5 %. 3 %: the bound, about 3 standard errors of one run.
    motion, t, v, _, _, w = with_a_stop
    (arrival, departure), _ = motion.profile.stands
    settled = (v == CRUISE) & (t > CRUISE / 1.0 + 20.0)
    settled &= (t < arrival - CRUISE / 0.8 - 1.0) | (t > departure + CRUISE / 1.0 + 20.0)
    assert settled.sum() / FS > 1150.0
    predicted = predict(VehicleModel(vehicle), CRUISE, A_LOW).a_rms_weighted[0, 0]
    simulated = np.sqrt(np.mean(w[settled] ** 2, axis=0))
    np.testing.assert_allclose(simulated, predicted, rtol=0.03)


def test_a_stop_stands_still_for_its_dwell_and_the_vibration_dies_away(with_a_stop):
    motion, t, v, eta, a, w = with_a_stop
    (arrival, departure), _ = motion.profile.stands
    assert departure - arrival == 60.0
    standing = (t >= arrival + 1 / FS) & (t <= departure)
    assert np.all(v[standing] == 0.0)
    # it arrives at 45 km exactly: the centre's route coordinate at the stand
    np.testing.assert_allclose(motion.at(np.array([arrival + 30.0]))[0], 45_000.0, atol=1e-6)
    # braking at 0.8 m/s^2 before it, starting at 1.0 m/s^2 after it
    braking = (t > arrival - 10.0) & (t < arrival - 1.0)
    np.testing.assert_allclose(np.diff(v[braking]) * FS, -0.8, atol=1e-9)
    # at a standstill the input is constant (the axles read one place each) ...
    assert np.ptp(eta[standing], axis=0).max() == 0.0
    # ... and the vehicle settles: 10 s into the stand the weighted vibration is a
    # millionth of the cruise's (measured 1e-6; the IMUs are noiseless, so this is the
    # floor a vibration detector sees: nothing)
    cruise = np.sqrt(np.mean(w[(t > 300) & (t < 600)] ** 2, axis=0))
    still = np.sqrt(np.mean(w[standing & (t > arrival + 10.0)] ** 2, axis=0))
    assert np.all(still < 1e-4 * cruise), still / cruise


def test_the_route_length_is_the_wgs84_arc(vehicle):
    # along a meridian the length is the integral of WGS84's meridian radius
    # a (1 - e^2) / (1 - e^2 sin^2 phi)^1.5, written here from the ellipsoid's defining
    # constants and integrated by scipy's quad: independent of the route's piecewise sum
    route = Route.from_positions('meridian', [[10.0, 50.0], [10.0, 50.2], [10.0, 50.5, 80.0]])
    a, f = 6378137.0, 1 / 298.257223563
    e2 = f * (2 - f)
    arc, _ = quad(lambda phi: a * (1 - e2) / (1 - e2 * np.sin(phi) ** 2) ** 1.5,
                  np.radians(50.0), np.radians(50.5))
    assert abs(route.length - arc) < 1e-3
    assert route.locate(np.array([route.length]))[2] == 80.0
    # the default route: 500 pieces of 1 km each, stepped with the same radii
    assert abs(default_route().length - 500_000.0) < 50.0


def test_the_fixes_follow_the_polyline_by_the_integral_of_speed(vehicle):
    # the distance along the route of every fix (projected on the line) is the integral
    # of the speed up to it; noiseless to a few mm, with noise within the noise
    route = default_route()
    motion = plan(route, 160 * KMH, 1.0, 0.8, [3000.0], 20.0, start=1000.0)
    t, v, _, _ = _run(vehicle, motion, 130.0)
    travelled = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) / FS)])
    for sigma, tolerance in ((0.0, 0.01), (1.5, 6 * 1.5)):
        fixes = GnssReceiver(motion, FS, 5.0, sigma, 0.0, seed=3).fixes(0, len(t))
        assert len(fixes.samples) == 650 and np.all(np.diff(fixes.samples) == 100)
        along = route.coordinate_of(fixes.latitude, fixes.longitude) - 1000.0
        error = along - travelled[fixes.samples]
        assert np.abs(error).max() < tolerance, np.abs(error).max()
    # the noise is what the covariance says: 1.5 m on east and north
    clean = GnssReceiver(motion, FS, 5.0, 0.0, 0.0, seed=3).fixes(0, len(t))
    meridian, prime = radii(clean.latitude)
    north = np.radians(fixes.latitude - clean.latitude) * meridian
    east = np.radians(fixes.longitude - clean.longitude) * prime * np.cos(
        np.radians(clean.latitude))
    np.testing.assert_allclose([np.std(east), np.std(north)], 1.5, rtol=0.15)
    np.testing.assert_allclose(np.std(fixes.altitude - clean.altitude), 3.0, rtol=0.15)


def test_a_rough_section_raises_the_weighted_rms_by_the_root_of_its_factor(vehicle):
    # A x 6 from 3 to 6 km: the same track times sqrt(6) there, so inside it (10 s after
    # entering: the vehicle's memory of the track before has decayed) the weighted rms is
    # sqrt(6) times the same seed's without the section, to 1 % (only that memory and the
    # 20-m ramps differ); before the section not a sample changes
    motion = plan(default_route(), CRUISE, 1.0, 0.8, [], 0.0)
    sections = section_map([(3000.0, 6000.0, 6.0)])
    t, _, _, plain = _run(vehicle, motion, 125.0)
    _, _, _, rough = _run(vehicle, motion, 125.0, sections=sections)
    centre = motion.at(t)[0]
    inside = (centre > 3000.0 + 10.0 * CRUISE) & (centre < 6000.0 - 11.0)
    assert inside.sum() / FS > 20.0
    ratio = np.sqrt(np.mean(_weighted(rough)[inside] ** 2, axis=0)
                    / np.mean(_weighted(plain)[inside] ** 2, axis=0))
    np.testing.assert_allclose(ratio, np.sqrt(6.0), rtol=0.01)
    before = centre + 11.0 < 3000.0 - 20.0       # the leading axle short of the ramp
    assert np.array_equal(rough[before], plain[before])


def test_a_reversed_run_reads_the_same_track_backwards(vehicle):
    # a route run against the line, from its far end: every axle reads sqrt(A) times the
    # one profile of the seed at its own place x(t) - s_j, which a plain TrackProfile,
    # generated forwards from the same origin, gives independently
    route = Route.from_positions('short', [[10.0, 50.0], [10.02, 50.01]])
    motion = plan(route, 100 * KMH, 1.0, 0.8, [], 0.0, reverse=True)
    t, v, eta, _ = _run(vehicle, motion, 100.0, chunk=311)
    centre = motion.at(t)[0]
    assert centre[0] == route.length and centre[-1] == 0.0 and v[-1] == 0.0
    assert np.all(np.diff(centre) <= 0)
    positions = VehicleModel(vehicle).axle_positions
    reference = TrackProfile(1.0, 0, start=-TRACK_MARGIN)
    expected, _ = reference.sample(centre[:, None] - positions[None, :])
    np.testing.assert_allclose(eta, np.sqrt(A_LOW) * expected, rtol=0, atol=1e-15)


def test_chunking_changes_no_sample(vehicle):
    route = Route.from_positions('short', [[10.0, 50.0], [10.02, 50.01]])
    motion = plan(route, 120 * KMH, 1.2, 0.8, [700.0], 5.0)
    sections = section_map([(300.0, 500.0, 6.0)])
    one = _run(vehicle, motion, 40.0, chunk=500, sections=sections)
    other = _run(vehicle, motion, 40.0, chunk=137, sections=sections)
    for a, b in zip(one[:3], other[:3]):       # time, speed, the track under the axles
        assert np.array_equal(a, b)
    # the vehicle's recursions, as test_state_space.py pins them: to rounding
    np.testing.assert_allclose(one[3], other[3], rtol=0, atol=1e-14 * np.abs(one[3]).max())
    receivers = [GnssReceiver(motion, FS, 10.0, 2.0, 30.0, seed=5) for _ in range(2)]
    whole = receivers[0].fixes(0, 20_000)
    parts = [receivers[1].fixes(a, min(a + 333, 20_000)) for a in range(0, 20_000, 333)]
    for name in ('samples', 'latitude', 'longitude', 'altitude'):
        assert np.array_equal(getattr(whole, name),
                              np.concatenate([getattr(p, name) for p in parts]))
    # the GNSS noise takes the seed
    other_seed = GnssReceiver(motion, FS, 10.0, 2.0, 30.0, seed=6).fixes(0, 20_000)
    assert not np.array_equal(whole.latitude, other_seed.latitude)


def _messages(bag: Path, topic: str):
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        connections = [c for c in reader.connections if c.topic == topic]
        return [reader.deserialize(raw, c.msgtype) for c, _, raw in
                reader.messages(connections=connections)], connections


def test_a_route_bag_holds_fixes_and_speeds_that_rosbags_reads(cli, tmp_path):
    bag = tmp_path / 'route'
    code, out, err = cli(['simulate', '--speed', '100', '--duration', '12', '--route',
                          'default', '--route-start', '2000', '--acceleration', '1.0',
                          '--gnss-noise', '2', '--rough-section', '2100:2400:6',
                          '--out', bag])
    assert code == 0, err
    assert 'cruise on route default (500.0 km, from 2000 m, 0 stops), 1 rough section' in out
    fixes, connections = _messages(bag, '/vehicle/gnss/fix')
    assert [c.msgtype for c in connections] == ['sensor_msgs/msg/NavSatFix']
    assert len(fixes) == 60                                   # 5 Hz for 12 s
    stamps = [f.header.stamp.sec * 10 ** 9 + f.header.stamp.nanosec for f in fixes]
    assert stamps[0] == 1000 * 10 ** 9 and set(np.diff(stamps)) == {200_000_000}
    route = default_route()
    lat, lon, alt = route.locate(np.array([2000.0]))
    for f in fixes:
        assert f.header.frame_id == 'gnss' and f.status.status == 0 and f.status.service == 1
        assert f.position_covariance_type == 2
        assert list(f.position_covariance) == [4.0, 0, 0, 0, 4.0, 0, 0, 0, 16.0]
    # standing at 2 km at t = 0, then a = 1 m/s^2: 0.5 t^2 along the line, within the noise
    along = route.coordinate_of([f.latitude for f in fixes], [f.longitude for f in fixes])
    t = (np.array(stamps) - stamps[0]) / 1e9
    assert np.abs(along - (2000.0 + 0.5 * t ** 2)).max() < 6 * 2.0
    assert abs(fixes[0].altitude - alt[0]) < 6 * 4.0
    speeds, _ = _messages(bag, '/vehicle/speed')
    v = np.array([s.twist.linear.x for s in speeds])
    np.testing.assert_allclose(v, np.arange(120) * 0.1, atol=1e-12)   # 10 Hz, v = a t
    # the provenance says the route, its stops and its rough sections (metadata.yaml)
    custom = yaml.safe_load((bag / 'metadata.yaml').read_text())[
        'rosbag2_bagfile_information']['custom_data']
    made = json.loads(custom['route'])
    assert made['name'] == 'default' and made['start_m'] == 2000.0 and not made['reversed']
    assert made['stops_m'] == [] and made['gnss_noise_m'] == 2.0
    assert json.loads(custom['rough_sections'])[0]['factor'] == 6.0


@pytest.mark.parametrize('argv,message', [
    (['--route', '{tmp}/missing.geojson'], 'missing.geojson: not found'),
    (['--route', '{tmp}/bad.geojson'], 'bad.geojson: not valid JSON'),
    (['--route', '{tmp}/point.geojson'], 'expected a GeoJSON LineString'),
    (['--route', '{tmp}/one.geojson'], 'a route needs two different positions'),
    (['--route', '{tmp}/latlon.geojson'], 'longitude must be within -180 to 180 and latitude'),
    (['--route', 'default', '--stops', '600000'], 'stop at 600000 m: outside the route'),
    (['--stops', '1000'], '--stops: needs --route'),
    (['--route', 'default', '--stops', '2000,1000'], 'must increase strictly'),
    (['--rough-section', '100:50:6'], 'the end must lie beyond the start'),
    (['--rough-section', '100:200'], 'expected START_M:END_M:FACTOR'),
    (['--rough-section', '100:200:2', '--rough-section', '210:300:2'], 'closer than 40 m'),
    (['--route', 'default', '--reverse', '--route-start', '0'], 'nowhere to go'),
    (['--route', 'default', '--acceleration', '5'], "'acceleration' = 5: outside 0.05 to 1.5"),
    (['--route', 'default', '--gnss-rate', '0'], "'gnss_rate' = 0: must be positive"),
])
def test_bad_route_input_is_one_line_and_exit_2(cli, tmp_path, argv, message):
    (tmp_path / 'bad.geojson').write_text('{"type": "LineString", ')
    (tmp_path / 'point.geojson').write_text('{"type": "Point", "coordinates": [10, 50]}')
    (tmp_path / 'one.geojson').write_text(json.dumps(
        {'type': 'Feature', 'geometry': {'type': 'LineString',
                                         'coordinates': [[10, 50], [10, 50]]}}))
    (tmp_path / 'latlon.geojson').write_text(json.dumps(
        {'type': 'LineString', 'coordinates': [[50.1, 10.0], [50.2, 95.0]]}))
    code, _, err = cli(['simulate', '--speed', '100', '--duration', '1', '--out',
                        tmp_path / 'y'] + [a.format(tmp=tmp_path) for a in argv])
    assert code == 2 and message in err and 'Traceback' not in err, err
    assert len(err.strip().splitlines()) == 1 and err.startswith('ride-comfort: error: ')
    assert not (tmp_path / 'y').exists()
