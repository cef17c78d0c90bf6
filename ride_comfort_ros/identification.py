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

from .errors import IdentificationError
from .spectral import predict
from .vehicle import (bending_modal, primary_damping_ratio, secondary_damping_ratio,
                      VehicleModel, with_primary_damping_ratio, with_secondary_damping_ratio)
from .vehicle_parameters import VehicleParameters

NAMES = ('bending_frequency', 'bending_damping_ratio', 'secondary_damping_ratio',
         'primary_damping_ratio', 'track_roughness_A')
UNITS = {'bending_frequency': 'Hz', 'bending_damping_ratio': '1',
         'secondary_damping_ratio': '1', 'primary_damping_ratio': '1',
         'track_roughness_A': 'rad*m'}
SEGMENT = 20.0            # s: 0.05 Hz bins, 0.1 Hz between the bins used
BAND = (0.5, 20.0)        # Hz
MAX_SPAN = 2.0            # a 95 % interval wider than this factor: not identified
Z95 = 1.959963984540054   # two-sided 95 % normal quantile
MODEL_REACH = 3.0         # the model is evaluated to 3x the band's top (above: ~0 power)
SCAN = np.exp(np.linspace(math.log(0.6), math.log(1.6), 49))   # f_b scan, x nominal
# search limits on the log scale; an estimate that ends there is not an estimate
LIMITS = {'bending_damping_ratio': (1e-3, 0.2), 'secondary_damping_ratio': (1e-3, 2.0),
          'primary_damping_ratio': (1e-3, 2.0), 'track_roughness_A': (1e-9, 1e-3)}
STEP = 1e-4               # forward-difference step on the log scale
STARTS = 3                # local minima of the f_b scan that Gauss-Newton starts from
PROFILE_STEPS = 30        # scoring steps for A and the noise floors at a scanned f_b


def nominal_values(vehicle: VehicleParameters, roughness: float) -> np.ndarray:
    """Return the five unknowns of ``vehicle`` on track ``roughness``, in ``NAMES`` order."""
    return np.array([bending_modal(vehicle).frequency, vehicle.bending_damping_ratio,
                     secondary_damping_ratio(vehicle), primary_damping_ratio(vehicle),
                     roughness])


def vehicle_with(base: VehicleParameters, values: Sequence[float]) -> VehicleParameters:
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
        if self.value is None:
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
        self.evaluations = 0

    def vehicle(self, theta: np.ndarray) -> np.ndarray:
        """Return the model's expected Welch PSD, (bins, points), for theta (log scale)."""
        values = np.exp(theta[:len(NAMES)])
        model = VehicleModel(vehicle_with(self.base, values))
        fine = np.zeros((len(self.expected.fine), len(self.points)))
        spectra = predict(model, self.speed, float(values[4]),
                          frequency=self.expected.fine[self._reach], keep_psd=True)
        fine[self._reach] = spectra.acceleration_psd[0, 0][:, self.points]
        self.evaluations += 1
        return self.expected(fine)[self.index]

    def expect(self, theta: np.ndarray, vehicle: np.ndarray | None = None) -> np.ndarray:
        """Return the expected Welch PSD: the vehicle's plus each point's noise floor."""
        vehicle = self.vehicle(theta) if vehicle is None else vehicle
        return vehicle + np.exp(theta[len(NAMES):])[None, :]

    def cost(self, expected: np.ndarray) -> float:
        """Negative log-likelihood per segment (up to a constant)."""
        if not np.all(expected > 0):
            return math.inf
        return float(np.sum(np.log(expected) + self.measured / expected))

    def jacobian(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """
        Return E and d log E / d theta, (bins, points, parameters).

        The vehicle's four by forward differences; A and the noise floors exactly (E is
        linear in each: d log E / d log A = vehicle / E, d log E / d log N_p = N_p / E).
        """
        vehicle = self.vehicle(theta)
        expected = self.expect(theta, vehicle)
        out = np.zeros(expected.shape + (len(theta),))
        floors = np.exp(theta[len(NAMES):])
        for j in range(4):
            moved = theta.copy()
            moved[j] += STEP
            out[..., j] = (np.log(self.expect(moved)) - np.log(expected)) / STEP
        out[..., 4] = vehicle / expected
        for k in range(len(self.points)):
            out[:, k, len(NAMES) + k] = floors[k] / expected[:, k]
        return expected, out


def _best_roughness(likelihood: _Likelihood, theta: np.ndarray) -> tuple[np.ndarray, float]:
    """
    Theta with A and the noise floors at their optimum for its vehicle shape, and the cost.

    E = A U + N_p is linear in both, so they are fitted with U fixed (one model
    evaluation): Fisher scoring on (log A, log N_p), which needs no further model.
    """
    theta = theta.copy()
    unit = likelihood.vehicle(theta) / math.exp(theta[4])
    p = likelihood.measured
    points = p.shape[1]
    phi = np.concatenate([[theta[4]], theta[len(NAMES):]])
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
    theta[4], theta[len(NAMES):] = phi[0], phi[1:]
    return theta, likelihood.cost(math.exp(phi[0]) * unit + np.exp(phi[1:])[None, :])


def fit(base: VehicleParameters, speed: float, roughness: float, psd: np.ndarray,
        segments: int, rate: float, nperseg: int, band: tuple[float, float] = BAND,
        points: Sequence[int] = (0, 1, 2), max_iterations: int = 60) -> Identification:
    """
    Identify the five unknowns from Welch PSDs ``psd`` (rfft bins of ``nperseg``, points).

    ``base``: the vehicle everything else comes from, and the start; ``speed`` in m/s;
    ``roughness``: A (rad*m) to start from; ``segments``: how many Welch segments the PSDs
    average (only reported: the sandwich intervals do not need it); ``points``: the model
    point (``POINT_NAMES`` index) of each column of ``psd``.
    """
    likelihood = _Likelihood(base, speed, psd, rate, nperseg, band, points)
    if len(likelihood.index) < 20:
        raise IdentificationError(f'{len(likelihood.index)} frequency bins in '
                                  f'{band[0]:g}-{band[1]:g} Hz: too few to fit')
    start_values = nominal_values(base, roughness)
    # each point's noise floor (sensor noise, unmodelled inputs): white, (m/s^2)^2/Hz, from
    # 1e-10 to 10 x that point's median measured PSD; it starts at half the measured PSD's
    # 5th percentile (a floor cannot lie far above the spectrum's low parts)
    median = np.median(likelihood.measured, axis=0)
    floor0 = np.maximum(0.5 * np.percentile(likelihood.measured, 5, axis=0), 2e-10 * median)
    theta0 = np.log(np.concatenate([start_values, floor0]))
    start = likelihood.vehicle(theta0)
    warnings: list[str] = []
    # scan the bending frequency with the dampers at their given values, A profiled
    f_lo, f_hi = band[0] * 1.05, band[1] / 1.05
    scan = [f for f in start_values[0] * SCAN if f_lo <= f <= f_hi] or \
        [min(max(start_values[0], f_lo), f_hi)]          # the given peak is outside the band
    scanned = [_best_roughness(likelihood, np.concatenate([[math.log(f)], theta0[1:]]))
               for f in scan]
    lower = np.log(np.concatenate([[f_lo], [LIMITS[n][0] for n in NAMES[1:]], 1e-10 * median]))
    upper = np.log(np.concatenate([[f_hi], [LIMITS[n][1] for n in NAMES[1:]], 10.0 * median]))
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
    return Identification(estimates, likelihood.frequency, likelihood.measured, expected,
                          start, np.exp(theta[len(NAMES):]), int(segments), iterations,
                          likelihood.evaluations, warnings)


def _gauss_newton(likelihood: _Likelihood, theta: np.ndarray, lower: np.ndarray,
                  upper: np.ndarray, max_iterations: int) -> tuple[np.ndarray, int, bool]:
    """Fisher scoring with a halving line search, inside the limits: (theta, steps, done)."""
    iterations = 0
    for iterations in range(1, max_iterations + 1):
        expected, grad = likelihood.jacobian(theta)
        residual = likelihood.measured / expected - 1.0
        score = np.einsum('fp,fpj->j', residual, grad)
        info = np.einsum('fpi,fpj->ij', grad, grad)
        step = np.clip(np.linalg.lstsq(info, score, rcond=None)[0], -0.5, 0.5)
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


def _estimates(theta: np.ndarray, info: np.ndarray, outer: np.ndarray, lower: np.ndarray,
               upper: np.ndarray) -> dict[str, Estimate]:
    """Values, sandwich intervals and identifiability, per unknown."""
    # a parameter at its limit is held there: the interval is that of the others with it
    # fixed (a noise floor at its lower limit is a record without noise, the usual case
    # for simulated rides)
    at_limit = np.minimum(theta - lower, upper - theta) < 1e-3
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
                for n in NAMES}
    out = {}
    for j, name in enumerate(NAMES):
        if at_limit[j]:
            reason = (f'the fit ends at its search limit ({math.exp(lower[j]):.3g} to '
                      f'{math.exp(upper[j]):.3g} {UNITS[name]}): no estimate inside it')
            out[name] = Estimate(name, None, None, reason)
            continue
        lo, hi = math.exp(theta[j] - Z95 * se[j]), math.exp(theta[j] + Z95 * se[j])
        if hi / lo > MAX_SPAN:
            reason = (f'not identifiable from this record: its 95 % interval '
                      f'{lo:.3g} to {hi:.3g} {UNITS[name]} spans a factor {hi / lo:.2f} '
                      f'(more than {MAX_SPAN:g}); a longer record or another speed may '
                      'resolve it')
            out[name] = Estimate(name, None, None, reason)
        else:
            out[name] = Estimate(name, math.exp(theta[j]), (lo, hi))
    return out


def fit_spectra(spectra, base: VehicleParameters, speed: float, roughness: float,
                band: tuple[float, float] = BAND) -> Identification:
    """
    Identify from measured spectra: point name -> ``spectra.WelchSpectrum`` of (x, y, z).

    Each point must be a carbody point of the model (``POINT_NAMES``); the vertical (z)
    column is fitted. All must share one rate and segment length (one Welch grid).
    """
    from .vehicle import POINT_NAMES
    if not spectra:
        raise IdentificationError('no point has a whole segment of clean data to identify '
                                  'from')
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
    if estimate.value is None:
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
             points: Sequence[str]) -> dict:
    """
    Return the ``identify --json`` object (machine-read: other tools depend on its keys).

    Per parameter ``{"value", "ci95"}`` or ``{"value": null, "reason"}``; ``speed_kmh``,
    ``duration_s``, ``verdicts`` (against ``nominal``), ``warnings``; and beside them
    ``baseline`` (the nominal values), ``change`` (relative to them), ``segments``, ``points``.
    """
    answer: dict = {n: estimates[n].contract() for n in NAMES}
    answer.update(
        speed_kmh=float(speed_kmh), duration_s=float(duration_s),
        verdicts={n: verdict(estimates[n], nominal[n]) for n in NAMES},
        warnings=list(warnings), baseline={n: float(nominal[n]) for n in NAMES},
        change={n: (estimates[n].value / nominal[n] - 1.0)
                if estimates[n].value is not None else None for n in NAMES},
        segments=int(segments), points=list(points))
    return answer


def unidentified(reason: str) -> dict[str, Estimate]:
    """Every unknown without a value, for one reason (no speed, too little data)."""
    return {n: Estimate(n, None, None, reason) for n in NAMES}
