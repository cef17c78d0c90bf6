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
``ride-comfort identify``: the likelihood's pieces, accuracy on simulated rides, the contract.

Calibration and detection over many seeds are ``bench/study_identify.py`` (minutes of CPU);
here one ride per case, with tolerances from that study's largest errors.
"""

import csv
import json
import math

import numpy as np
import pytest
from ride_comfort_ros.condition import ConditionMonitor
from ride_comfort_ros.diagnostics import condition_status, OK, STALE, WARN
from ride_comfort_ros.estimator import ComfortMonitor
from ride_comfort_ros.identification import (Estimate, ExpectedWelch, fit, fit_spectra, NAMES,
                                             nominal_values, SEGMENT, vehicle_with, verdict)
from ride_comfort_ros.imu import imu_samples
from ride_comfort_ros.pipeline import ride_spectra, START_NS
from ride_comfort_ros.simulation import TrackVehicleSimulation
from ride_comfort_ros.track import KMH, ROUGHNESS_A
from ride_comfort_ros.vehicle import POINT_NAMES
from scipy import signal
import yaml

RATE = 500.0


def test_expected_welch_is_the_exact_expectation_of_an_ar2_process():
    """Against the lag sum of the process's exact autocovariance (no grid, no FFT)."""
    a = np.array([1.0, -2 * 0.99 * math.cos(0.3), 0.99 ** 2])     # a resonance at 24 Hz
    n, rate = 1000, RATE
    expected = ExpectedWelch(n, rate)
    _, h = signal.freqz([1.0], a, worN=2 * np.pi * expected.fine / rate)
    psd = (2.0 / rate * np.abs(h) ** 2)[:, None]                  # one-sided, unit white
    ours = expected(psd)[:, 0]
    impulse = signal.lfilter([1.0], a, np.r_[1.0, np.zeros(5000)])   # 0.99^5000: nothing
    cov = np.array([impulse[:len(impulse) - k] @ impulse[k:] for k in range(n)])
    w = signal.get_window('hann', n)
    lag = np.correlate(w, w, 'full')[n - 1:]
    k = np.arange(n // 2 + 1)[:, None]
    tau = np.arange(1, n)[None, :]
    exact = 2.0 / (rate * np.sum(w ** 2)) * (
        cov[0] * lag[0] + 2 * np.sum(cov[1:] * lag[1:] * np.cos(2 * np.pi * k * tau / n), 1))
    # the 4x grid sum of the autocovariance integral is exact for a discrete-time spectrum
    # up to the lag-4000 alias (0.99^4000 ~ 3e-18 of c(0)): float rounding only
    np.testing.assert_allclose(ours, exact, rtol=1e-9, atol=1e-12 * exact.max())


@pytest.fixture(scope='module')
def changed():
    """Simulate 10 min at 270 km/h on the high track with a vehicle unlike the package's."""
    base_values = nominal_values(_base(), ROUGHNESS_A['high'])
    truth = base_values * np.array([1.15, 1.6, 0.75, 1.2, 1.0])
    spectra = ride_spectra(vehicle_with(_base(), truth), 270 * KMH, truth[4], 11, [600.0])
    return truth, spectra[600.0]


def _base():
    from ride_comfort_ros.parameters import load_config
    return load_config().vehicle


def test_a_changed_vehicle_is_found_from_10_minutes(changed):
    truth, spectra = changed
    result = fit_spectra(spectra, _base(), 270 * KMH, ROUGHNESS_A['low'])   # starts elsewhere
    # the study's 20-min calibration (24 seeds): f_b within 0.3 %, zeta_zc 3 %, A 3 %,
    # zeta_zb 4 %, zeta_mc 12 %; 10 min here, so up to twice that
    tolerance = {'bending_frequency': 0.006, 'bending_damping_ratio': 0.25,
                 'secondary_damping_ratio': 0.06, 'primary_damping_ratio': 0.08,
                 'track_roughness_A': 0.06}
    for j, name in enumerate(NAMES):
        e = result.estimates[name]
        assert e.value == pytest.approx(truth[j], rel=tolerance[name]), name
        lo, hi = e.ci95
        assert lo < e.value < hi and hi / lo < 1.5, name
    # every sample counts (those buffered for the mounting too): (600 - 20) / 10 + 1
    assert result.segments == 59 and not result.warnings


def test_a_bending_mode_outside_the_band_is_not_identified(changed):
    """Fitted below 5 Hz, the 9.2-Hz bending mode is out of reach: no value, a reason."""
    truth, spectra = changed
    psd = np.stack([spectra[p].psd()[:, 2] for p in POINT_NAMES], axis=1)
    s = spectra['centre']
    result = fit(_base(), 270 * KMH, ROUGHNESS_A['low'], psd, s.segments, s.rate, s.nperseg,
                 band=(0.5, 5.0))
    reasons = {n: result.estimates[n].reason for n in NAMES if result.estimates[n].value is None}
    assert 'bending_frequency' in reasons, result.estimates
    assert reasons['bending_frequency'].startswith(('the fit ends at its search limit',
                                                    'not identifiable from this record'))
    assert 'bending_damping_ratio' in reasons       # its width is as far out of reach


@pytest.mark.parametrize('name,ci,baseline,expected', [
    ('secondary_damping_ratio', (0.070, 0.080), 0.12, 'degraded'),      # below 85 %
    ('secondary_damping_ratio', (0.150, 0.160), 0.12, 'degraded'),      # above 115 %
    ('secondary_damping_ratio', (0.110, 0.125), 0.12, 'ok'),
    ('secondary_damping_ratio', (0.095, 0.110), 0.12, 'inconclusive'),  # straddles 0.102
    ('bending_frequency', (7.5, 7.55), 8.0, 'degraded'),                # 5 %: 7.6 to 8.4
    ('track_roughness_A', (0.5e-6, 0.6e-6), 1.08e-6, 'ok'),             # smoother: no fault
    ('track_roughness_A', (1.7e-6, 1.9e-6), 1.08e-6, 'degraded'),       # above 150 %
])
def test_verdict_rule(name, ci, baseline, expected):
    assert verdict(Estimate(name, sum(ci) / 2, ci), baseline) == expected


def test_no_value_is_inconclusive():
    assert verdict(Estimate('primary_damping_ratio', None, None, 'why'), 0.22) == 'inconclusive'


@pytest.fixture(scope='module')
def bag(tmp_path_factory):
    """Simulate 310 s into a bag: one whole evaluation period, with /vehicle/speed."""
    from ride_comfort_ros.cli import main
    tmp = tmp_path_factory.mktemp('identify')
    path = tmp / 'sim'
    assert main(['simulate', '--speed', '230', '--duration', '310', '--seed', '3',
                 '--out', str(path)]) == 0
    return tmp, path


def test_json_contract_and_outputs(bag, cli):
    tmp, path = bag
    code, out, err = cli(['identify', path, '--json', '--out', tmp / 'o'])
    assert code == 0, err
    answer = json.loads(out)
    for name in NAMES:
        assert set(answer[name]) == {'value', 'ci95'}, answer[name]
        lo, hi = answer[name]['ci95']
        assert lo < answer[name]['value'] < hi
    assert answer['speed_kmh'] == 230.0             # from /vehicle/speed
    assert answer['duration_s'] == pytest.approx(310.0, abs=0.01)
    assert set(answer['verdicts']) == set(NAMES)
    # the package's own vehicle against the package's baseline: nothing is degraded
    assert 'degraded' not in answer['verdicts'].values()
    assert answer['warnings'] == []
    with (tmp / 'o' / 'identify_fit.csv').open() as f:
        rows = list(csv.DictReader(f))
    assert [r['parameter'] for r in rows] == list(NAMES)
    for r in rows:
        assert float(r['value']) == pytest.approx(answer[r['parameter']]['value'], rel=1e-5)
    assert sorted(p.name for p in (tmp / 'o').glob('*.png')) == [
        'identify_centre.png', 'identify_front.png', 'identify_rear.png']
    assert err.splitlines() == [str(tmp / 'o' / n) for n in (
        'identify_fit.csv', 'identify_centre.png', 'identify_front.png', 'identify_rear.png')]


def test_the_bag_gives_what_the_bagless_ride_gives(bag, cli):
    """The study's path (``ride_spectra``, no bag) gives what identify gives on the bag."""
    tmp, path = bag
    from ride_comfort_ros.parameters import load_config
    config = load_config()
    spectra = ride_spectra(config.vehicle, 230 * KMH, ROUGHNESS_A['low'], 3, [310.0])[310.0]
    direct = fit_spectra(spectra, config.vehicle, 230 * KMH, ROUGHNESS_A['low'])
    code, out, _ = cli(['identify', path, '--json'])
    answer = json.loads(out)
    for name in NAMES:
        # the same samples in other batches: the Welch sums differ in their last bits, and
        # the fit, which stops at a log-scale step under 1e-6, by up to about that
        assert answer[name]['value'] == pytest.approx(direct.estimates[name].value, rel=1e-5)


def test_a_degraded_secondary_damper_against_the_baseline(bag, cli, tmp_path):
    """The baseline says the dampers are 1.6 x stronger: the ride's are degraded (-37 %)."""
    _, path = bag
    from ride_comfort_ros.parameters import default_config_path
    document = yaml.safe_load(default_config_path().read_text())
    section = document['track_vehicle_sim']['ros__parameters']
    section['secondary_vertical_damping'] *= 1.6
    baseline = tmp_path / 'baseline.yaml'
    baseline.write_text(yaml.safe_dump(document))
    code, out, err = cli(['identify', path, '--json', '--baseline', baseline])
    answer = json.loads(out)
    assert answer['verdicts']['secondary_damping_ratio'] == 'degraded'
    assert answer['change']['secondary_damping_ratio'] == pytest.approx(1 / 1.6 - 1, abs=0.03)
    assert answer['verdicts']['primary_damping_ratio'] != 'degraded'


def test_speed_option_and_missing_speed(bag, cli, tmp_path):
    tmp, path = bag
    code, out, _ = cli(['identify', path, '--json', '--speed', '230'])
    assert code == 0 and json.loads(out)['speed_kmh'] == 230.0
    from test_report import _copy_without_provenance
    plain = _copy_without_provenance(path, tmp_path / 'plain', 60.0)
    code, out, err = cli(['identify', plain])
    assert code == 2 and out == ''
    assert err == (f'ride-comfort: error: {plain}: no /vehicle/speed and no speed in its '
                   'metadata: give the speed with --speed KMH\n')


def test_condition_monitor_identifies_each_period(changed):
    """The node's stream: 3 periods of 150 s; a degraded damper said as WARN."""
    base = _base()
    nominal = dict(zip(NAMES, nominal_values(base, ROUGHNESS_A['low'])))
    truth = nominal_values(base, ROUGHNESS_A['low']) * np.array([1, 1, 0.6, 1, 1])
    sim = TrackVehicleSimulation(vehicle_with(base, truth), 250 * KMH, truth[4], 5, RATE,
                                 START_NS)
    monitor = ComfortMonitor(list(POINT_NAMES), spectrum_segment=SEGMENT)
    condition = ConditionMonitor(base, ROUGHNESS_A['low'], nominal, 150.0)
    periods = []
    assert condition_status(None, condition.waiting(None)).level == OK
    for _ in range(46):                     # 460 s in 10-s chunks
        c = sim.step(5000)
        for i, p in enumerate(POINT_NAMES):
            monitor.step(p, c.stamps_ns, imu_samples(c.carbody, i).linear_acceleration)
        condition.add_speeds(np.full(100, 250 * KMH))
        period = condition.step(monitor, int(c.stamps_ns[-1]))
        if period is not None:
            periods.append(period)
    assert [round((p.end_ns - p.start_ns) / 1e9) for p in periods] == [150, 150, 150]
    # 150 s of 20-s segments every 10 s; the samples held for the mounting window count too,
    # and a segment that straddles two periods belongs to the later one
    assert [min(s.segments for s in p.spectra.values()) for p in periods] == [14, 15, 15]
    answer = condition.identify(periods[1])
    assert answer['verdicts']['secondary_damping_ratio'] == 'degraded'
    status = condition_status(answer)
    assert status.level == WARN and status.message.startswith('degraded: secondary_damping')
    assert status.name == 'ride_comfort: condition'
    # a period without a speed: no values, each saying why, and the status STALE
    last = periods[2]
    silent = condition.identify(last.__class__(last.spectra, np.zeros(0), last.start_ns,
                                               last.end_ns))
    assert all(silent[n] == {'value': None, 'reason': 'no /vehicle/speed in this period: the '
                             'fit needs the speed'} for n in NAMES)
    assert condition_status(silent).level == STALE
    # no data: said the same way
    empty = condition.identify(periods[2].__class__({}, np.full(3, 69.0), 0, 10 ** 9))
    assert empty[NAMES[0]] == {'value': None, 'reason': 'no point has a whole segment of '
                               'clean data to identify from'}


def test_a_short_phone_recording_is_refused_in_one_line(tmp_path, cli):
    """A real recording (PyRidy's 19.7-s sample4, 431.7 Hz, phone tilted 53 deg)."""
    from test_real_recordings import phone_bag, TOPIC
    bag, _, _ = phone_bag('sample4', tmp_path / 'phone')
    code, out, err = cli(['identify', bag, '--topics', TOPIC, '--points', 'centre',
                          '--speed', '120'])
    assert code == 2 and out == ''
    (line,) = err.splitlines()
    assert line.startswith(f'ride-comfort: error: {bag}: ') and 'too short' in line, line
