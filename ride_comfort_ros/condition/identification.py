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
The vehicle identified from its own ride: a spectral likelihood fit of the carbody model.

Unknowns: bending frequency f_b, bending damping ratio zeta_mc, secondary and primary
vertical damping ratios zeta_zc, zeta_zb (eq. 48) and the track roughness A; every other
parameter is the given vehicle's. The data: Welch PSDs of the vertical acceleration at the
carbody points (carbody frame, 20-s Hann segments, half overlap).

* **Debiased Whittle.** The fit compares each measured PSD with its *expected* Welch
  estimate, the model spectrum seen through the Hann window (computed exactly from the
  model's autocovariance), not with the model itself: the geometric filtering of the axle
  spacing puts near-zeros into the model spectrum that window leakage fills, and a plain
  Whittle fit bends the dampings to explain that leakage (measured: zeta_mc +60 %).
* **Composite likelihood, robust intervals.** The three points see the same track, so
  their spectra are not independent; the fit sums the three points' Whittle terms
  (``log E + P / E``) as if they were, which still gives consistent estimates, and takes
  its covariance from the sandwich ``H^-1 J H^-1`` with ``J`` the outer products of the
  per-frequency scores. Only every other frequency bin enters: Hann-windowed neighbours
  are correlated (|rho|^2 = 4/9), bins two apart barely (0.03), so the per-bin scores are
  the independent pieces the sandwich needs.
* **Band.** 0.5-20 Hz by default: there the time-domain simulation and the spectral
  model agree within the statistical error of a 2-h record; above, the centre's response
  sits in geometric-filtering notches that any unmodelled input fills (+76 % at
  20-30 Hz), which is not the vehicle.
* **Identifiability.** A parameter whose 95 % interval spans more than a factor 2, or
  whose estimate ends at its search limit, is reported without a value and with the
  reason.

Parameters are fitted on a log scale (all positive; the intervals are the log-scale
intervals mapped back, so they never cross zero). Gauss-Newton (Fisher scoring) from the
given vehicle, after a scan of the bending frequency (a narrow peak: a local method alone
can lock onto a wrong one).
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
from typing import Sequence

import numpy as np
from scipy import signal

from ..errors import IdentificationError
from ..model.prediction import predict
from ..model.track import KMH, OMEGA_C, OMEGA_R, temporal_psd
from ..model.vehicle import (bending_modal, POINT_NAMES, primary_damping_ratio,
                             secondary_damping_ratio, VehicleModel, with_primary_damping_ratio,
                             with_secondary_damping_ratio)
from ..model.vehicle_parameters import VehicleParameters

NAMES = ('bending_frequency', 'bending_damping_ratio', 'secondary_damping_ratio',
         'primary_damping_ratio', 'track_roughness_A')
VEHICLE = 4               # the first four NAMES are the vehicle's, A is the track's level
# the track spectrum's corners of eq. (35), fitted beside A (a real track follows the ORE
# shape only roughly; held at ORE's, a corner 3x higher moved zeta_zb by +45 %)
SHAPE_NAMES = ('omega_c', 'omega_r')
PARAMETERS = NAMES + SHAPE_NAMES      # theta: these (log), then one noise floor per point
UNITS = {'bending_frequency': 'Hz', 'bending_damping_ratio': '1',
         'secondary_damping_ratio': '1', 'primary_damping_ratio': '1',
         'track_roughness_A': 'rad*m', 'omega_c': 'rad/m', 'omega_r': 'rad/m'}
SEGMENT = 20.0            # s: 0.05 Hz bins, 0.1 Hz between the bins used
BAND = (0.5, 20.0)        # Hz
# m/s: slower, the track's excitation is below the fit band (and 0 divides eq. 37)
MIN_SPEED = 1.0
MAX_SPAN = 2.0            # a 95 % interval wider than this factor: not identified
Z95 = 1.959963984540054   # two-sided 95 % normal quantile
MODEL_REACH = 3.0         # the model is evaluated to 3x the band's top (above: ~0 power)
SCAN = np.exp(np.linspace(math.log(0.6), math.log(1.6), 49))   # f_b scan, x nominal
# search limits on the log scale; an estimate that ends there is not an estimate. The two
# corners' ranges do not overlap: eq. (35) is symmetric in them up to A's factor Omega_c^2
LIMITS = {'bending_damping_ratio': (1e-3, 0.2), 'secondary_damping_ratio': (1e-3, 2.0),
          'primary_damping_ratio': (1e-3, 2.0), 'track_roughness_A': (1e-9, 1e-3),
          'omega_c': (0.1, 30.0), 'omega_r': (1e-4, 0.1)}
STEP = 1e-4               # forward-difference step on the log scale
STARTS = 3                # local minima of the f_b scan that Gauss-Newton starts from
PROFILE_STEPS = 30        # scoring steps for A and the noise floors at a scanned f_b


def nominal_values(vehicle: VehicleParameters, roughness: float) -> np.ndarray:
    """Return the five unknowns of ``vehicle`` on track ``roughness``, in ``NAMES`` order."""
    return np.array([bending_modal(vehicle).frequency, vehicle.bending_damping_ratio,
                     secondary_damping_ratio(vehicle), primary_damping_ratio(vehicle),
                     roughness])


def vehicle_with(base: VehicleParameters, values: Sequence[float] | np.ndarray
                 ) -> VehicleParameters:
    """Return ``base`` with the first four unknowns set (dampers by eq. 48, k and m fixed)."""
    f_b, zeta_b, zeta_c, zeta_p = values[:4]
    v = base.replace(bending_frequency=float(f_b), bending_damping_ratio=float(zeta_b))
    return with_primary_damping_ratio(with_secondary_damping_ratio(v, float(zeta_c)),
                                      float(zeta_p))


class ExpectedWelch:
    """
    The expected Welch PSD of a process of one-sided PSD ``S``: ``E[P] = (S conv |W|^2)``.

    Computed through the autocovariance: ``c(tau)`` from ``S`` on a grid four times finer
    than the segment's bins, times the Hann window's autocorrelation, transformed back
    (Percival & Walden's expected periodogram; scipy's Welch scaling).
    """

    def __init__(self, nperseg: int, rate: float, oversample: int = 4):
        self.nperseg, self.rate = int(nperseg), float(rate)
        self.size = oversample * self.nperseg
        window = signal.get_window('hann', self.nperseg)
        self._scale = 2.0 / (self.rate * np.sum(window ** 2))
        self._lag_weight = np.correlate(window, window, 'full')[self.nperseg - 1:]
        self.fine = np.arange(self.size // 2 + 1) * self.rate / self.size    # Hz
        self.bins = np.fft.rfftfreq(self.nperseg, 1.0 / self.rate)         # Hz

    def __call__(self, psd_fine: np.ndarray) -> np.ndarray:
        """(fine, c) one-sided PSD -> (bins, c) expected Welch estimate."""
        # (Welch removes each segment's mean, which changes the lowest two bins only; the
        # fit starts at 0.5 Hz, bin 10, and an acceleration PSD is 0 at 0 Hz anyway)
        two_sided = np.asarray(psd_fine, dtype=float) / 2.0
        cov = self.rate * np.fft.irfft(two_sided, n=self.size, axis=0)[:self.nperseg]
        lagged = cov * self._lag_weight[:, None]
        wrapped = lagged.copy()
        wrapped[1:] += lagged[1:][::-1]       # lags -tau land on N - tau: one real DFT
        return self._scale * np.fft.rfft(wrapped, axis=0).real


@dataclass(frozen=True)
class Estimate:
    """One unknown: its value and 95 % interval, or None and why not."""

    name: str
    value: float | None
    ci95: tuple[float, float] | None
    reason: str = ''

    def contract(self) -> dict:
        """Return the JSON contract's object for this parameter."""
        if self.value is None or self.ci95 is None:
            return {'value': None, 'reason': self.reason}
        return {'value': self.value, 'ci95': list(self.ci95)}


@dataclass
class Identification:
    """What the fit found, and what it fitted (for the plots and the table)."""

    estimates: dict[str, Estimate]
    frequency: np.ndarray            # Hz, the bins used
    measured: np.ndarray             # (bins, points) Welch PSD, (m/s^2)^2/Hz
    fitted: np.ndarray               # (bins, points) expected Welch PSD of the fit
    start: np.ndarray                # (bins, points) expected Welch PSD of the given vehicle
    noise: np.ndarray                # (points,) fitted white noise floor, (m/s^2)^2/Hz
    segments: int
    iterations: int
    evaluations: int                 # of the likelihood (each one model spectrum)
    warnings: list[str] = field(default_factory=list)
    track_shape: dict[str, Estimate] = field(default_factory=dict)   # SHAPE_NAMES
    adequacy: 'Adequacy | None' = None


class _Likelihood:
    """The composite debiased Whittle likelihood of measured PSDs; parameters on log scale."""

    def __init__(self, base: VehicleParameters, speed: float, psd: np.ndarray, rate: float,
                 nperseg: int, band: tuple[float, float], points: Sequence[int]):
        self.base, self.speed, self.points = base, float(speed), list(points)
        self.expected = ExpectedWelch(nperseg, rate)
        bins = self.expected.bins
        self.index = np.flatnonzero((bins >= band[0]) & (bins <= band[1]))[::2]
        self.frequency = bins[self.index]
        self.measured = np.asarray(psd, dtype=float)[self.index]
        top = min(MODEL_REACH * band[1], rate / 2.0)
        self._reach = self.expected.fine <= top
        self._omega = 2.0 * math.pi * self.expected.fine[self._reach]
        # the vehicle's response per unit track PSD, by vehicle: the track's three
        # parameters then cost one expected-Welch transform each, no model evaluation
        self._responses: dict[bytes, np.ndarray] = {}
        self.evaluations = 0

    def response(self, theta: np.ndarray) -> np.ndarray:
        """(fine reach, points): acceleration PSD per unit temporal track PSD, one-sided."""
        key = np.asarray(theta[:VEHICLE]).tobytes()
        if key not in self._responses:
            if len(self._responses) > 2 * VEHICLE:
                self._responses.clear()
            model = VehicleModel(vehicle_with(self.base, np.exp(theta[:VEHICLE])))
            unit = predict(model, self.speed, 1.0, frequency=self._omega / (2.0 * math.pi),
                           keep_psd=True).acceleration_psd
            assert unit is not None, 'predicted with keep_psd'
            psd = unit[0, 0][:, self.points]
            self._responses[key] = psd / temporal_psd(self._omega, self.speed, 1.0)[:, None]
            self.evaluations += 1
        return self._responses[key]

    def track(self, theta: np.ndarray) -> np.ndarray:
        """Return the temporal track PSD of eq. (36)-(37) on the fine grid (A, corners)."""
        roughness, omega_c, omega_r = np.exp(theta[VEHICLE:len(PARAMETERS)])
        return temporal_psd(self._omega, self.speed, roughness, omega_c, omega_r)

    def vehicle(self, theta: np.ndarray) -> np.ndarray:
        """Return the model's expected Welch PSD, (bins, points), for theta (log scale)."""
        fine = np.zeros((len(self.expected.fine), len(self.points)))
        fine[self._reach] = self.response(theta) * self.track(theta)[:, None]
        return self.expected(fine)[self.index]

    def expect(self, theta: np.ndarray, vehicle: np.ndarray | None = None) -> np.ndarray:
        """Return the expected Welch PSD: the vehicle's plus each point's noise floor."""
        vehicle = self.vehicle(theta) if vehicle is None else vehicle
        return vehicle + np.exp(theta[len(PARAMETERS):])[None, :]

    def cost(self, expected: np.ndarray) -> float:
        """Negative log-likelihood per segment (up to a constant)."""
        if not np.all(expected > 0) or not np.all(np.isfinite(expected)):
            return math.inf
        return float(np.sum(np.log(expected) + self.measured / expected))

    def jacobian(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """
        Return E and d log E / d theta, (bins, points, parameters).

        The vehicle's four and the corners by forward differences; A and the noise floors
        exactly (E is linear in each: d log E / d log A = vehicle / E, d log E / d log N_p
        = N_p / E).
        """
        vehicle = self.vehicle(theta)
        expected = self.expect(theta, vehicle)
        out = np.zeros(expected.shape + (len(theta),))
        floors = np.exp(theta[len(PARAMETERS):])
        for j in [*range(VEHICLE), *range(len(NAMES), len(PARAMETERS))]:
            moved = theta.copy()
            moved[j] += STEP
            out[..., j] = (np.log(self.expect(moved)) - np.log(expected)) / STEP
        out[..., VEHICLE] = vehicle / expected
        for k in range(len(self.points)):
            out[:, k, len(PARAMETERS) + k] = floors[k] / expected[:, k]
        return expected, out


def _best_roughness(likelihood: _Likelihood, theta: np.ndarray) -> tuple[np.ndarray, float]:
    """
    Theta with A and the noise floors at their optimum for its vehicle shape, and the cost.

    E = A U + N_p is linear in both, so they are fitted with U fixed (one model
    evaluation): Fisher scoring on (log A, log N_p), which needs no further model.
    """
    theta = theta.copy()
    unit = likelihood.vehicle(theta) / math.exp(theta[VEHICLE])
    p = likelihood.measured
    points = p.shape[1]
    phi = np.concatenate([[theta[VEHICLE]], theta[len(PARAMETERS):]])
    for _ in range(PROFILE_STEPS):
        signal_part = math.exp(phi[0]) * unit
        floors = np.exp(phi[1:])[None, :]
        expected = signal_part + floors
        grad = np.zeros(p.shape + (1 + points,))
        grad[..., 0] = signal_part / expected
        for k in range(points):
            grad[:, k, 1 + k] = floors[0, k] / expected[:, k]
        score = np.einsum('fp,fpj->j', p / expected - 1.0, grad)
        info = np.einsum('fpi,fpj->ij', grad, grad)
        step = np.clip(np.linalg.lstsq(info, score, rcond=None)[0], -1.0, 1.0)
        phi = phi + step
        if np.max(np.abs(step)) < 1e-4:
            break
    theta[VEHICLE], theta[len(PARAMETERS):] = phi[0], phi[1:]
    return theta, likelihood.cost(math.exp(phi[0]) * unit + np.exp(phi[1:])[None, :])


def fit(base: VehicleParameters, speed: float, roughness: float, psd: np.ndarray,
        segments: int, rate: float, nperseg: int, band: tuple[float, float] = BAND,
        points: Sequence[int] = (0, 1, 2), max_iterations: int = 60,
        free_shape: bool = True) -> Identification:
    """
    Identify the five unknowns from Welch PSDs ``psd`` (rfft bins of ``nperseg``, points).

    ``base``: the vehicle everything else comes from, and the start; ``speed`` in m/s;
    ``roughness``: A (rad*m) to start from; ``segments``: how many Welch segments the PSDs
    average (for the adequacy test; the sandwich intervals do not need it); ``points``: the
    model point (``POINT_NAMES`` index) of each column of ``psd``; ``free_shape``: fit the
    track spectrum's corners (else they are held at ORE B176's).
    """
    likelihood = _Likelihood(base, speed, psd, rate, nperseg, band, points)
    if len(likelihood.index) < 20:
        raise IdentificationError(f'{len(likelihood.index)} frequency bins in '
                                  f'{band[0]:g}-{band[1]:g} Hz: too few to fit')
    if not np.all(np.isfinite(likelihood.measured)) or not np.all(
            np.median(likelihood.measured, axis=0) > 0):
        raise IdentificationError('the vertical acceleration has no power in '
                                  f'{band[0]:g}-{band[1]:g} Hz at some point: nothing to fit')
    start_values = nominal_values(base, roughness)
    # each point's noise floor (sensor noise, unmodelled inputs): white, (m/s^2)^2/Hz, from
    # 1e-10 to 10 x that point's median measured PSD; it starts at half the measured PSD's
    # 5th percentile (a floor cannot lie far above the spectrum's low parts)
    median = np.median(likelihood.measured, axis=0)
    floor0 = np.maximum(0.5 * np.percentile(likelihood.measured, 5, axis=0), 2e-10 * median)
    theta0 = np.log(np.concatenate([start_values, [OMEGA_C, OMEGA_R], floor0]))
    start = likelihood.vehicle(theta0)
    warnings: list[str] = []
    # scan the bending frequency with the dampers at their given values, A profiled
    f_lo, f_hi = band[0] * 1.05, band[1] / 1.05
    scan = [f for f in start_values[0] * SCAN if f_lo <= f <= f_hi] or \
        [min(max(start_values[0], f_lo), f_hi)]          # the given peak is outside the band
    scanned = [_best_roughness(likelihood, np.concatenate([[math.log(f)], theta0[1:]]))
               for f in scan]
    shape = [LIMITS[n] for n in SHAPE_NAMES] if free_shape else [(OMEGA_C, OMEGA_C),
                                                                 (OMEGA_R, OMEGA_R)]
    lower = np.log(np.concatenate([[f_lo], [LIMITS[n][0] for n in NAMES[1:]],
                                   [s[0] for s in shape], 1e-10 * median]))
    upper = np.log(np.concatenate([[f_hi], [LIMITS[n][1] for n in NAMES[1:]],
                                   [s[1] for s in shape], 10.0 * median]))
    # Gauss-Newton from the scan's best STARTS local minima (a noise floor can make a wrong
    # peak look right at first); the lowest final cost wins
    costs = [cost for _, cost in scanned]
    minima = [j for j in range(len(costs)) if (j == 0 or costs[j] < costs[j - 1])
              and (j + 1 == len(costs) or costs[j] <= costs[j + 1])]
    starts = [scanned[j][0] for j in sorted(minima, key=costs.__getitem__)[:STARTS]]
    runs = [_gauss_newton(likelihood, t, lower, upper, max_iterations) for t in starts]
    theta, iterations, converged = min(runs, key=lambda run: likelihood.cost(
        likelihood.expect(run[0])))
    if not converged:
        warnings.append(f'identify: no convergence in {max_iterations} iterations; the '
                        'values are the last iterate')
    expected, grad = likelihood.jacobian(theta)
    scores = np.einsum('fp,fpj->fj', likelihood.measured / expected - 1.0, grad)
    info = np.einsum('fpi,fpj->ij', grad, grad)
    estimates = _estimates(theta, info, scores.T @ scores, lower, upper)
    adequacy = model_adequacy(likelihood.frequency, likelihood.measured, expected,
                              likelihood.vehicle(theta), segments,
                              [POINT_NAMES[p] for p in points])
    return Identification({n: estimates[n] for n in NAMES}, likelihood.frequency,
                          likelihood.measured, expected, start, np.exp(theta[len(PARAMETERS):]),
                          int(segments), iterations, likelihood.evaluations, warnings,
                          {n: estimates[n] for n in SHAPE_NAMES}, adequacy)


def _gauss_newton(likelihood: _Likelihood, theta: np.ndarray, lower: np.ndarray,
                  upper: np.ndarray, max_iterations: int) -> tuple[np.ndarray, int, bool]:
    """Fisher scoring with a halving line search, inside the limits: (theta, steps, done)."""
    iterations = 0
    theta = np.clip(theta, lower, upper)
    free = np.flatnonzero(lower < upper)
    for iterations in range(1, max_iterations + 1):
        expected, grad = likelihood.jacobian(theta)
        residual = likelihood.measured / expected - 1.0
        score = np.einsum('fp,fpj->j', residual, grad)
        info = np.einsum('fpi,fpj->ij', grad, grad)
        if not (np.all(np.isfinite(score)) and np.all(np.isfinite(info))):
            return theta, iterations, False
        step = np.zeros_like(theta)           # held parameters (equal limits) do not move
        step[free] = np.clip(np.linalg.lstsq(info[np.ix_(free, free)], score[free],
                                             rcond=None)[0], -0.5, 0.5)
        cost = likelihood.cost(expected)
        length = 1.0
        while True:
            trial = np.clip(theta + length * step, lower, upper)
            trial_cost = likelihood.cost(likelihood.expect(trial))
            if trial_cost <= cost or length < 1e-3:
                break
            length /= 2.0
        moved = trial - theta
        if trial_cost <= cost:
            theta = trial
        if np.max(np.abs(moved)) < 1e-6 or trial_cost > cost:
            return theta, iterations, True
    return theta, iterations, False


BIG_FACTOR = 1000.0       # a factor beyond this is written as 'more than 1000x'


def _quantity(value: float, unit: str) -> str:
    """Write a value and its unit for a reason; a ratio's unit 1 is left out (a stray digit)."""
    return f'{value:.3g}' if unit == '1' else f'{value:.3g} {unit}'


def _factor(ratio: float) -> str:
    """Write a factor for a reason: '2.31x', or 'more than 1000x' (not 200 digits, not inf)."""
    return f'{ratio:.3g}×' if ratio <= BIG_FACTOR else f'more than {BIG_FACTOR:g}×'


def _estimates(theta: np.ndarray, info: np.ndarray, outer: np.ndarray, lower: np.ndarray,
               upper: np.ndarray) -> dict[str, Estimate]:
    """Values, sandwich intervals and identifiability, per parameter (PARAMETERS)."""
    # a parameter at its limit is held there: the interval is that of the others with it
    # fixed (a noise floor at its lower limit is a record without noise, the usual case
    # for simulated rides; the corners, when not fitted, are held by equal limits)
    held = lower == upper
    at_limit = (np.minimum(theta - lower, upper - theta) < 1e-3) | held
    free = np.flatnonzero(~at_limit)
    se = np.full(len(theta), np.inf)
    try:
        inverse = np.linalg.inv(info[np.ix_(free, free)])
        cov = inverse @ outer[np.ix_(free, free)] @ inverse
        se[free] = np.sqrt(np.maximum(np.diag(cov), 0.0))
        if not np.all(np.isfinite(se[free])):
            raise np.linalg.LinAlgError
    except np.linalg.LinAlgError:
        return {n: Estimate(n, None, None, 'no information: the spectra do not determine '
                            'the parameters together (singular information matrix)')
                for n in PARAMETERS}
    out = {}
    for j, name in enumerate(PARAMETERS):
        if held[j]:
            out[name] = Estimate(name, None, None, "not fitted: held at ORE B176's "
                                 f'{_quantity(math.exp(lower[j]), UNITS[name])}')
            continue
        if at_limit[j]:
            reason = (f'the fit ends at its search limit ({math.exp(lower[j]):.3g} to '
                      f'{_quantity(math.exp(upper[j]), UNITS[name])}): no estimate inside it')
            out[name] = Estimate(name, None, None, reason)
            continue
        half = Z95 * se[j]                    # log scale: the span is exp(2 half)
        if 2.0 * half > math.log(MAX_SPAN):
            span = math.exp(min(2.0 * half, 700.0))
            interval = '' if span > BIG_FACTOR else (
                f' {math.exp(theta[j] - half):.3g} to '
                f'{_quantity(math.exp(theta[j] + half), UNITS[name])}')
            reason = (f'not identifiable from this record: its 95 % interval{interval} '
                      f'spans a factor {_factor(span)} (more than {MAX_SPAN:g}); a longer '
                      'record or another speed may resolve it')
            out[name] = Estimate(name, None, None, reason)
        else:
            out[name] = Estimate(name, math.exp(theta[j]),
                                 (math.exp(theta[j] - half), math.exp(theta[j] + half)))
    return out


# The adequacy test. Under the model each used bin's ratio P / E is a Welch average over K
# segments: mean 1, variance WELCH_VARIANCE / K (Hann, half overlap: neighbouring segments'
# periodograms correlate by (1/3)^2, so 1 + 2/9), and the bins used are nearly
# independent. Per 1-Hz band and point, the log of the mean ratio is tested against a
# tolerance (the model is a model: the time-domain simulation and it agree within 5 % per
# band, which a long record resolves), Bonferroni over the cells.
WELCH_VARIANCE = 1.0 + 2.0 / 9.0
ADEQUACY_BAND = 1.0       # Hz per cell
ADEQUACY_TOLERANCE = math.log(1.25)   # a band's mean ratio within 0.8-1.25 is a fit
ADEQUACY_ALPHA = 0.01     # family-wise: the chance that an adequate model is rejected
# the vehicle has to be seen: its part of the fitted power at the best point at least
# this (white noise is described by the noise floors alone, and then says nothing)
MIN_VEHICLE_SHARE = 0.5


@dataclass(frozen=True)
class Adequacy:
    """Whether the fitted model describes the record, the test statistic, and why."""

    adequate: bool
    statistic: float          # the largest cell's excess over the tolerance, in std errors
    limit: float              # the statistic's critical value
    reason: str

    def contract(self) -> dict:
        """Return the JSON contract's ``fit`` object."""
        return {'adequate': self.adequate, 'statistic': self.statistic, 'limit': self.limit,
                'reason': self.reason}


def model_adequacy(frequency: np.ndarray, measured: np.ndarray, expected: np.ndarray,
                   vehicle: np.ndarray, segments: int, points: Sequence[str]) -> Adequacy:
    """
    Test the fit: measured over fitted PSD per 1-Hz band and point, against its spread.

    ``frequency`` (bins, Hz), ``measured``, ``expected`` (the fit's expected Welch PSD) and
    ``vehicle`` (its vehicle part) are (bins, points); ``segments``: the Welch average's K.
    """
    from scipy.stats import norm
    ratio = measured / expected
    cells = []                                 # (excess z, log mean ratio, lo, hi, point)
    edges = np.arange(frequency[0], frequency[-1] + ADEQUACY_BAND, ADEQUACY_BAND)
    for lo, hi in zip(edges[:-1], edges[1:]):
        inside = (frequency >= lo) & (frequency < hi)
        n = int(inside.sum())
        if n < 3:
            continue
        se = math.sqrt(WELCH_VARIANCE / (max(segments, 1) * n))
        for k, point in enumerate(points):
            mean = float(np.mean(ratio[inside, k]))
            off = math.log(mean) if mean > 0 and math.isfinite(mean) else math.inf
            cells.append(((abs(off) - ADEQUACY_TOLERANCE) / se, off, lo, hi, point))
    limit = float(norm.isf(ADEQUACY_ALPHA / max(len(cells), 1)))
    z, off, lo, hi, point = max(cells, key=lambda c: c[0])
    tolerance = f'±{math.exp(ADEQUACY_TOLERANCE) - 1:.0%}'
    if z > limit:
        factor = _factor(math.exp(min(abs(off), 700.0)))
        side = f'{factor} the fitted one' if off > 0 else f'{factor} below the fitted one'
        excess = f'{z:.3g}' if z < 1e4 else 'more than 10000'
        return Adequacy(False, min(z, 1e300), limit, f'at {point}, {lo:.1f}-{hi:.1f} Hz, the '
                        f'measured PSD is {side} on average ({excess} standard errors beyond '
                        f'{tolerance}; the limit is {limit:.2f})')
    share = np.sum(vehicle, axis=0) / np.sum(expected, axis=0)
    best = int(np.argmax(share))
    if share[best] < MIN_VEHICLE_SHARE:
        return Adequacy(False, z, limit, f'the vehicle is not seen: its part of the fitted '
                        f'power in {frequency[0]:g}-{frequency[-1]:g} Hz is {share[best]:.0%} '
                        f'at most ({points[best]}; the rest is the white noise floor)')
    _, off, lo, hi, point = max(cells, key=lambda c: abs(c[1]))
    return Adequacy(True, z, limit, f'measured within {tolerance} of the fit in every '
                    f'{ADEQUACY_BAND:g}-Hz band and point (farthest: {math.exp(off):.3g}× the '
                    f'fitted PSD at {point}, {lo:.1f}-{hi:.1f} Hz; statistic {z:.2f}, limit '
                    f'{limit:.2f})')


def fit_spectra(spectra, base: VehicleParameters, speed: float, roughness: float,
                band: tuple[float, float] = BAND) -> Identification:
    """
    Identify from measured spectra: point name -> ``spectra.WelchSpectrum`` of (x, y, z).

    Each point must be a carbody point of the model (``POINT_NAMES``); the vertical (z)
    column is fitted. All must share one rate and segment length (one Welch grid).
    """
    if not spectra:
        raise IdentificationError('no point has a whole segment of clean data to identify '
                                  'from')
    if not speed >= MIN_SPEED:
        # the track excites the car through V (eq. 36-37): standing, there is nothing to fit
        raise IdentificationError(f'the vehicle was (nearly) standing ({speed / KMH:.1f} km/h): '
                                  'no track excitation to identify it from')
    unknown = [p for p in spectra if p not in POINT_NAMES]
    if unknown:
        raise IdentificationError(f'point {unknown[0]!r} is not a carbody point of the model '
                                  f"({', '.join(POINT_NAMES)})")
    grids = {(s.rate, s.nperseg) for s in spectra.values()}
    if len(grids) != 1:
        rates = ', '.join(f'{p}: {s.rate:g} Hz' for p, s in spectra.items())
        raise IdentificationError(f'the points were sampled at different rates ({rates}): '
                                  'one Welch grid is needed')
    (rate, nperseg), = grids
    names = list(spectra)
    segments = min(s.segments for s in spectra.values())
    if segments < 2:
        raise IdentificationError(f'{segments} whole {nperseg / rate:g}-s segment(s) of '
                                  'data: too short to identify')
    psd = np.stack([spectra[p].psd()[:, 2] for p in names], axis=1)
    result = fit(base, speed, roughness, psd, segments, rate, nperseg, band,
                 [POINT_NAMES.index(p) for p in names])
    if segments < 10:
        result.warnings.append(f'identify: {segments} Welch segments of {nperseg / rate:g} s '
                               '(under 10): the intervals are rough')
    return result


# verdict rule: a parameter is 'degraded' when its whole 95 % interval lies outside the
# tolerance band around the baseline value, 'ok' when it lies inside, else 'inconclusive'.
# Dampers either way (a seized damper is a fault too), the bending frequency either way (a
# change in stiffness or mass), the track only when rougher (a smoother track is no fault).
TOLERANCE = {'bending_frequency': 0.05, 'bending_damping_ratio': 0.25,
             'secondary_damping_ratio': 0.15, 'primary_damping_ratio': 0.15,
             'track_roughness_A': 0.5}
ONE_SIDED = {'track_roughness_A'}


def verdict(estimate: Estimate, baseline: float) -> str:
    """'ok', 'degraded' or 'inconclusive' for one estimate against its baseline value."""
    if estimate.value is None or estimate.ci95 is None:
        return 'inconclusive'
    tol = TOLERANCE[estimate.name]
    low, high = baseline * (1.0 - tol), baseline * (1.0 + tol)
    lo, hi = estimate.ci95
    if estimate.name in ONE_SIDED:
        low = 0.0                 # only above the band is a fault
    if lo > high or hi < low:
        return 'degraded'
    if low <= lo and hi <= high:
        return 'ok'
    return 'inconclusive'


def contract(estimates: dict[str, Estimate], nominal: dict[str, float], speed_kmh: float,
             duration_s: float, warnings: Sequence[str], segments: int,
             points: Sequence[str], track_shape: dict[str, Estimate] | None = None,
             adequacy: Adequacy | None = None, why: str = '') -> dict:
    """
    Return the ``identify --json`` object (machine-read: other tools depend on its keys).

    Per parameter ``{"value", "ci95"}`` or ``{"value": null, "reason"}``; ``speed_kmh``,
    ``duration_s``, ``verdicts`` (against ``nominal``), ``warnings``; and beside them
    ``baseline`` (the nominal values), ``change`` (relative to them), ``segments``, ``points``,
    ``track_shape`` (the corners of eq. 35, each like a parameter) and ``fit`` (the adequacy
    test; ``adequate`` null when there was no fit, because of ``why``). Where the model does
    not describe the record every verdict is 'inconclusive' and a warning says why; the
    values are still given.
    """
    if adequacy is None:
        fitted = {'adequate': None, 'statistic': None, 'limit': None,
                  'reason': f'no fit: {why}' if why else 'no fit'}
    else:
        fitted = adequacy.contract()
    warnings = list(warnings)
    verdicts = {n: verdict(estimates[n], nominal[n]) for n in NAMES}
    if adequacy is not None and not adequacy.adequate:
        verdicts = dict.fromkeys(NAMES, 'inconclusive')
        warnings.append(f'{NOT_DESCRIBED}: {adequacy.reason}; the values are given, no '
                        'verdict')
    shape = track_shape or {n: Estimate(n, None, None, why or 'no fit') for n in SHAPE_NAMES}
    answer: dict = {n: estimates[n].contract() for n in NAMES}
    answer.update(
        speed_kmh=float(speed_kmh), duration_s=float(duration_s), verdicts=verdicts,
        warnings=warnings, baseline={n: float(nominal[n]) for n in NAMES},
        change={n: (value / nominal[n] - 1.0) if (value := estimates[n].value) is not None
                else None for n in NAMES},
        segments=int(segments), points=list(points),
        track_shape={n: shape[n].contract() for n in SHAPE_NAMES}, fit=fitted)
    return answer


NOT_DESCRIBED = 'the model does not describe this record'


def unidentified(reason: str) -> dict[str, Estimate]:
    """Every unknown without a value, for one reason (no speed, too little data)."""
    return {n: Estimate(n, None, None, reason) for n in NAMES}
