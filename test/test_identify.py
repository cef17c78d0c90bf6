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
import re

import numpy as np
import pytest
from ride_comfort_ros.comfort.estimator import ComfortMonitor
from ride_comfort_ros.comfort.spectra import vertical_spectra
from ride_comfort_ros.condition import identification
from ride_comfort_ros.condition.identification import (_estimates, contract, Estimate,
                                                       ExpectedWelch, fit, fit_spectra,
                                                       model_adequacy, NAMES, nominal_values,
                                                       NOT_DESCRIBED, PARAMETERS, SEGMENT,
                                                       vehicle_with, verdict)
from ride_comfort_ros.condition.monitor import ConditionMonitor
from ride_comfort_ros.interface.diagnostics import condition_status, OK, STALE, WARN
from ride_comfort_ros.model.imu import imu_samples
from ride_comfort_ros.model.prediction import predict
from ride_comfort_ros.model.simulation import TrackVehicleSimulation
from ride_comfort_ros.model.track import KMH, OMEGA_C, OMEGA_R, ROUGHNESS_A
from ride_comfort_ros.model.vehicle import POINT_NAMES, VehicleModel, Z_B1
from ride_comfort_ros.pipeline.records import START_NS
from ride_comfort_ros.pipeline.simulate import ride_spectra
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
    from ride_comfort_ros.config.parameters import load_config
    return load_config().vehicle


def test_a_changed_vehicle_is_found_from_10_minutes(changed):
    truth, spectra = changed
    result = fit_spectra(spectra, _base(), 270 * KMH, ROUGHNESS_A['low'])   # starts elsewhere
    # the study's 20-min calibration (24 seeds): f_b within 0.3 %, zeta_zc 3 %, zeta_zb 4 %,
    # zeta_mc 12 %, A 3.5 % (it trades with the fitted corner Omega_c); 10 min here, so up
    # to twice that (A: +6.1 % on this seed, the truth inside its interval)
    tolerance = {'bending_frequency': 0.006, 'bending_damping_ratio': 0.25,
                 'secondary_damping_ratio': 0.06, 'primary_damping_ratio': 0.08,
                 'track_roughness_A': 0.08}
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
    from ride_comfort_ros.cli.main import main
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
    from ride_comfort_ros.config.parameters import load_config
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
    from ride_comfort_ros.config.parameters import default_config_path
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


def test_a_standing_vehicle_is_not_identified(bag, cli):
    # issue 20 (6): speed 0 is a train at a platform; the track does not excite it, so the
    # fit has nothing to work on (and eq. 37 divides by V): one line, exit 2
    _, path = bag
    code, out, err = cli(['identify', path, '--speed', '0'])
    assert code == 2 and out == ''
    assert err == (f'ride-comfort: error: {path}: the vehicle was (nearly) standing (0.0 '
                   'km/h): no track excitation to identify it from\n')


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


# --- the track's shape, the adequacy test, the reasons (issue 18) ---------------------------

def _off_ore_ride(omega_c_scale, secondary_scale=1.0, minutes=10.0, seed=21):
    """Return the package's vehicle (dampers scaled) at 250 km/h, Omega_c scaled."""
    base = _base()
    truth = nominal_values(base, ROUGHNESS_A['low']) * np.array([1, 1, secondary_scale, 1, 1])
    spectra = ride_spectra(vehicle_with(base, truth), 250 * KMH, truth[4], seed,
                           [60.0 * minutes], track_shape=(omega_c_scale * OMEGA_C, OMEGA_R))
    return truth, spectra[60.0 * minutes]


def _verdicts(result):
    nominal = dict(zip(NAMES, nominal_values(_base(), ROUGHNESS_A['low'])))
    return contract(result.estimates, nominal, 250.0, 600.0, result.warnings, result.segments,
                    list(POINT_NAMES), result.track_shape, result.adequacy)


@pytest.mark.parametrize('scale', [0.4, 3.0])
def test_a_healthy_car_on_a_track_off_the_ore_shape_is_not_degraded(scale):
    """The corner Omega_c is fitted: the issue's 3x track gave zeta_zb +45 % 'degraded'."""
    truth, spectra = _off_ore_ride(scale)
    result = fit_spectra(spectra, _base(), 250 * KMH, ROUGHNESS_A['low'])
    answer = _verdicts(result)
    assert 'degraded' not in answer['verdicts'].values(), answer['verdicts']
    assert answer['fit']['adequate'] is True, answer['fit']
    # the study's off-ORE rows: f_b within 2 % (the target); zeta_zb, the damper the
    # fixed shape biased, within its 15 % tolerance band
    assert result.estimates['bending_frequency'].value == pytest.approx(truth[0], rel=0.02)
    assert result.estimates['primary_damping_ratio'].value == pytest.approx(truth[3], rel=0.15)
    # the corner itself: 3x ORE gave 2.50 against 2.47 rad/m on this seed, 0.4x 0.347 against
    # 0.330; within 10 %
    omega_c = result.track_shape['omega_c']
    assert omega_c.value == pytest.approx(scale * OMEGA_C, rel=0.10)
    assert omega_c.ci95[0] < omega_c.value < omega_c.ci95[1]


def test_with_the_ore_shape_held_the_off_ore_track_gives_a_false_alarm():
    """What the shape fit buys: held at ORE's corners, the 3x track's healthy car misfits."""
    truth, spectra = _off_ore_ride(3.0)
    psd = np.stack([spectra[p].psd()[:, 2] for p in POINT_NAMES], axis=1)
    s = spectra['centre']
    held = fit(_base(), 250 * KMH, ROUGHNESS_A['low'], psd, s.segments, s.rate, s.nperseg,
               free_shape=False)
    assert held.track_shape['omega_c'].reason == "not fitted: held at ORE B176's 0.825 rad/m"
    # the verdict rule alone would call the healthy primary damper 'degraded' (the issue:
    # +45 %); the adequacy test sees that the held shape does not fit, so no verdict
    zeta_zb = held.estimates['primary_damping_ratio']
    assert zeta_zb.value / truth[3] - 1 > 0.2
    assert verdict(zeta_zb, truth[3]) == 'degraded'
    answer = _verdicts(held)
    assert answer['fit']['adequate'] is False, answer['fit']
    assert set(answer['verdicts'].values()) == {'inconclusive'}


def test_a_secondary_damper_loss_is_found_on_a_track_off_the_ore_shape():
    """30 % less secondary damping on the 3x track: still 'degraded', the rest not."""
    truth, spectra = _off_ore_ride(3.0, secondary_scale=0.7)
    answer = _verdicts(fit_spectra(spectra, _base(), 250 * KMH, ROUGHNESS_A['low']))
    assert answer['verdicts']['secondary_damping_ratio'] == 'degraded'
    assert answer['change']['secondary_damping_ratio'] == pytest.approx(-0.3, abs=0.05)
    assert [n for n, v in answer['verdicts'].items() if v == 'degraded'] == [
        'secondary_damping_ratio']


def _spectra_of(signals, rate=RATE):
    """Point -> WelchSpectrum of a vertical signal, as the estimator keeps them."""
    return vertical_spectra(signals, rate, SEGMENT)


def _gaussian(psd, n, rng, rate=RATE):
    """Return a Gaussian record of n samples with one-sided PSD ``psd(f)`` (``rng``)."""
    f = np.fft.rfftfreq(n, 1.0 / rate)
    amplitude = np.sqrt(psd(f) * rate * n / 4.0)
    z = (rng.standard_normal(len(f)) + 1j * rng.standard_normal(len(f))) * amplitude
    z[0] = 0.0
    return np.fft.irfft(z, n)


def _bogie_psd(f):
    """Return the bogie-1 frame's vertical acceleration PSD, low track, 250 km/h."""
    model = VehicleModel(_base())
    model.point_displacement = np.tile(np.eye(model.mass.shape[0])[Z_B1], (3, 1))
    return predict(model, 250 * KMH, ROUGHNESS_A['low'], frequency=f,
                   keep_psd=True).acceleration_psd[0, 0][:, 0]


def _signal(kind, seed):
    rng = np.random.default_rng(seed)
    n = int(600 * RATE)
    t = np.arange(n) / RATE
    sine = 0.5 * np.sin(2 * np.pi * 2.0 * t)
    if kind == 'sine, three points':
        return {p: sine for p in POINT_NAMES}
    if kind == 'sine, one point':
        return {'centre': sine}
    if kind == 'white noise':
        return {p: rng.normal(0.0, 0.3, n) for p in POINT_NAMES}
    if kind == 'bogie frame':
        return {p: _gaussian(_bogie_psd, n, rng) for p in POINT_NAMES}
    long = np.arange(int(7200 * RATE)) / RATE                   # 2 h of sine plus noise
    return {p: 0.5 * np.sin(2 * np.pi * 2.0 * long) + rng.normal(0.0, 0.3, len(long))
            for p in POINT_NAMES}


@pytest.mark.parametrize('kind', ['sine, three points', 'sine, one point', 'white noise',
                                  'bogie frame', 'sine plus noise, 2 h'])
def test_a_record_the_model_does_not_describe_gets_no_verdict(kind):
    """Each once gave a 'degraded' or a traceback; now values, no verdict, and why."""
    result = fit_spectra(_spectra_of(_signal(kind, 5)), _base(), 250 * KMH, ROUGHNESS_A['low'])
    answer = _verdicts(result)
    assert answer['fit']['adequate'] is False, answer['fit']
    assert set(answer['verdicts'].values()) == {'inconclusive'}
    (warning,) = [w for w in answer['warnings'] if w.startswith(NOT_DESCRIBED)]
    assert answer['fit']['reason'] in warning
    # the values are still given where the fit has one (f_b: a peak it put somewhere)
    assert answer['bending_frequency']['value'] is not None
    if kind == 'white noise':          # described by the noise floors: the vehicle unseen
        assert answer['fit']['reason'].startswith('the vehicle is not seen')
    else:                               # misfit: far beyond the limit
        assert answer['fit']['statistic'] > 10 * answer['fit']['limit']


def test_the_adequacy_test_on_chi_square_scatter():
    """Welch ratios drawn as the test assumes: a 10 % band misfit passes, 60 % does not."""
    rng = np.random.default_rng(3)
    frequency = 0.5 + 0.1 * np.arange(196)                   # the bins used, 0.5-20 Hz
    expected = np.ones((len(frequency), 3))
    segments = 59                                       # 10 min of 20-s segments
    dof = 2 * segments / identification.WELCH_VARIANCE
    rejected = 0
    for _ in range(200):
        measured = expected * rng.chisquare(dof, expected.shape) / dof
        rejected += not model_adequacy(frequency, measured, expected, expected, segments,
                                       POINT_NAMES).adequate
    # the tolerance (+-25 % per band) lies 11 standard errors out at this length: an
    # adequate model is never rejected in 200 draws (alpha 1 % would allow ~2)
    assert rejected == 0
    measured = expected * rng.chisquare(dof, expected.shape) / dof
    band = (frequency > 5.45) & (frequency < 6.45)          # one cell: 5.5-6.5 Hz
    # one 1-Hz band of one point off by 1.6: log 1.6 - log 1.25 = 0.25, 5.4 standard errors
    # (0.046 at 59 segments, 10 bins) beyond the tolerance, over the limit 3.59
    for factor, adequate in ((1.1, True), (1.6, False), (1 / 1.6, False)):
        moved = measured.copy()
        moved[band, 1] *= factor
        a = model_adequacy(frequency, moved, expected, expected, segments, POINT_NAMES)
        assert a.adequate is adequate, (factor, a)
    # the scatter of the 10 bins' mean (4.6 %) moves the printed factor off 1.6 a little
    found = re.fullmatch(r'at front, 5\.5-6\.5 Hz, the measured PSD is (1\.\d+)× below the '
                         r'fitted one on average \(([\d.]+) standard errors beyond ±25%; the '
                         r'limit is 3\.59\)', a.reason)
    assert found, a.reason
    assert float(found[1]) == pytest.approx(1.6, abs=3 * 0.046 * 1.6)
    assert float(found[2]) == pytest.approx(a.statistic, rel=1e-2) and a.statistic > a.limit


def test_reasons_print_sane_numbers():
    """A huge interval is 'more than 1000×', not 200 digits; a ratio's unit 1 is not printed."""
    theta = np.log([8.0, 0.015, 0.12, 0.22, 1e-6, 0.8, 0.02, 1e-3])
    assert len(theta) == len(PARAMETERS) + 1        # the seven parameters, one point's floor
    lower, upper = theta - 10.0, theta + 10.0
    info = np.diag([1e6, 1e-6, 4.0, 1e6, 1e6, 1e6, 1e6, 1e6])       # se: 1e-3, 1e3, 0.5, ...
    out = _estimates(theta, info, info, lower, upper)              # sandwich = info^-1
    assert out['bending_frequency'].value == pytest.approx(8.0)
    assert out['bending_damping_ratio'].reason == (
        'not identifiable from this record: its 95 % interval spans a factor more than 1000× '
        '(more than 2); a longer record or another speed may resolve it')
    # se 0.5 on the log scale: exp(2 * 1.96 * 0.5) = 7.1; no unit after a damping ratio
    assert out['secondary_damping_ratio'].reason.startswith(
        'not identifiable from this record: its 95 % interval 0.045 to 0.32 spans a factor '
        '7.1× (more than 2)'), out['secondary_damping_ratio'].reason


def test_identify_of_a_sine_bag_written_by_rosbags(tmp_path, cli):
    """The issue's traceback case (OverflowError): a 2-Hz sine on the three carbody IMUs."""
    from rosbags.rosbag2 import Writer
    from rosbags.rosbag2.enums import StoragePlugin
    from rosbags.typesys import get_typestore, Stores
    from ride_comfort_ros.interface.topics import imu_topic
    store = get_typestore(Stores.ROS2_JAZZY)
    T = store.types
    rate, seconds = 200.0, 200
    bag = tmp_path / 'sine'
    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        for point in POINT_NAMES:
            conn = writer.add_connection(imu_topic(point), 'sensor_msgs/msg/Imu',
                                         typestore=store)
            for k in range(int(rate * seconds)):
                stamp = 1_700_000_000 * 10 ** 9 + round(k * 1e9 / rate)
                z = 9.80665 + 0.5 * math.sin(2 * math.pi * 2.0 * k / rate)
                vec = T['geometry_msgs/msg/Vector3']
                msg = T['sensor_msgs/msg/Imu'](
                    header=T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](
                        sec=stamp // 10 ** 9, nanosec=stamp % 10 ** 9), frame_id=point),
                    orientation=T['geometry_msgs/msg/Quaternion'](x=0, y=0, z=0, w=1),
                    orientation_covariance=np.array([-1.0] + [0.0] * 8),
                    angular_velocity=vec(x=0.0, y=0.0, z=0.0),
                    angular_velocity_covariance=np.zeros(9),
                    linear_acceleration=vec(x=0.0, y=0.0, z=z),
                    linear_acceleration_covariance=np.zeros(9))
                writer.write(conn, stamp, store.serialize_cdr(msg, 'sensor_msgs/msg/Imu'))
    code, out, err = cli(['identify', bag, '--speed', '250', '--json'])
    assert code == 0 and 'Traceback' not in err, err
    answer = json.loads(out)
    assert answer['fit']['adequate'] is False
    assert set(answer['verdicts'].values()) == {'inconclusive'}
    assert set(answer['track_shape']) == {'omega_c', 'omega_r'}
    code, out, err = cli(['identify', bag, '--speed', '250'])
    assert code == 0 and '  model fit: NOT adequate: ' in out, out
    assert f'warning: {NOT_DESCRIBED}: ' in out


def test_no_value_at_all_exits_3_after_the_object(bag, cli, monkeypatch):
    """Issue 18, item 3: a fit without any value is no success; one line says why."""
    real = identification.fit_spectra

    def nothing(*args, **kwargs):
        result = real(*args, **kwargs)
        result.estimates = identification.unidentified('why not')
        return result
    monkeypatch.setattr(identification, 'fit_spectra', nothing)
    _, path = bag
    code, out, err = cli(['identify', path, '--json'])
    assert code == 3
    assert json.loads(out)[NAMES[0]] == {'value': None, 'reason': 'why not'}
    assert err == 'ride-comfort: no value: why not\n'


def test_a_record_the_model_does_not_describe_is_no_condition_alarm():
    # every value far off its baseline with a tight interval ('degraded' if the model
    # fitted), but the adequacy test rejected the fit: the status is OK with no verdict and
    # the reason, never the WARN of a damper alarm
    from ride_comfort_ros.condition.identification import Adequacy, contract, Estimate, NAMES
    nominal = dict.fromkeys(NAMES, 1.0)
    estimates = {n: Estimate(n, 2.0, (1.9, 2.1)) for n in NAMES}
    rejected = Adequacy(False, 40.0, 3.59, 'at centre, 2.0-3.0 Hz, the measured PSD is '
                        '57× the fitted one on average')
    answer = contract(estimates, nominal, 250.0, 600.0, [], 29, ['centre'], None, rejected)
    status = condition_status(answer)
    assert status.level == OK
    assert status.message == ('no verdict: the model does not describe this record: at '
                              'centre, 2.0-3.0 Hz, the measured PSD is 57× the fitted one '
                              'on average')
    fitted = contract(estimates, nominal, 250.0, 600.0, [], 29, ['centre'], None,
                      Adequacy(True, 0.5, 3.59, 'measured within ±25 %'))
    assert condition_status(fitted).level == WARN       # the same values, fitted: an alarm
