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
Frequency weightings of carbody acceleration: W_b (vertical, z) and W_d (horizontal, x, y).

Both travel with the band limiting of eq. (45) (0.4 Hz high pass, 100 Hz low pass). Two
constant sets (docs/model.md, "The two constant sets"):

* ``en12299``: the paper's eq. (45)-(46) with Q_3 = 0.8 (EN 12299), band limiting Q = 0.71.
  Reproduces the paper. W_d: f_3 = f_4 = 2 Hz, Q_4 = 0.63, K = 1.
* ``iso2631``: ISO 2631-4 / ISO 8041-1 W_b (band limiting with Q = 1/sqrt(2), H_t, H_s),
  the one vibration meters are tested against. It differs from the EN set by -7.5 % at 4 Hz
  and +13 % at 16 Hz. W_d is ISO 2631-1's (the same transition, band limiting 1/sqrt(2)).

Each weighting travels as a list of analogue second-order sections ``(b, a)`` in s
(coefficients highest power first), so the digital filter can be discretised section by
section with prewarping at each section's own frequency.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from ..errors import ParameterError, RateError

AnalogSection = tuple[np.ndarray, np.ndarray]

TWO_PI = 2.0 * math.pi
WEIGHTINGS = ('en12299', 'iso2631')      # constant sets (the config's choice list)
AXES = ('x', 'y', 'z')                   # carbody frame: x forward, y left, z up


def _quad(f: float, q: float) -> np.ndarray:
    """s^2 + (w/q) s + w^2, w = 2 pi f."""
    w = TWO_PI * f
    return np.array([1.0, w / q, w * w])


def band_limiting(q: float, f_high_pass: float = 0.4,
                  f_low_pass: float = 100.0) -> list[AnalogSection]:
    """Eq. (45): second-order high pass at f_1 and low pass at f_2 (Hz)."""
    w2 = TWO_PI * f_low_pass
    return [(np.array([1.0, 0.0, 0.0]), _quad(f_high_pass, q)),
            (np.array([0.0, 0.0, w2 * w2]), _quad(f_low_pass, q))]


def en12299_wb() -> list[AnalogSection]:
    """Eq. (46) with the EN 12299 constants, Q_3 = 0.8 included (docs/model.md)."""
    f3 = f4 = 16.0
    f5, f6 = 2.5, 4.0
    q2, q3, q4, k = 0.63, 0.8, 0.8, 0.4
    gain = TWO_PI * k * f4 ** 2 * f6 ** 2 / (f3 * f5 ** 2)
    return [(gain * np.array([0.0, 1.0, TWO_PI * f3]), _quad(f4, q2)),
            (_quad(f5, q3), _quad(f6, q4))]


def iso2631_wb() -> list[AnalogSection]:
    """ISO 2631-4 / ISO 8041-1 W_b: transition H_t times upward step H_s."""
    w3 = w4 = TWO_PI * 16.0
    w5, w6 = TWO_PI * 2.5, TWO_PI * 4.0
    q4, q5, q6 = 0.55, 0.9, 0.95
    k = 1.024 * (2.5 / 4.0) ** 2
    # H_t = (1 + s/w3) / (1 + s/(q4 w4) + s^2/w4^2), multiplied through by w4^2
    h_t = (np.array([0.0, w4 * w4 / w3, w4 * w4]), np.array([1.0, w4 / q4, w4 * w4]))
    h_s = (k * (w6 / w5) ** 2 * np.array([1.0, w5 / q5, w5 * w5]),
           np.array([1.0, w6 / q6, w6 * w6]))
    return [h_t, h_s]


def transition(f: float, q4: float = 0.63) -> list[AnalogSection]:
    """
    Acceleration-velocity transition H_t with f_3 = f_4 = ``f`` (Hz), K = 1.

    H_t = (1 + s/w3) / (1 + s/(Q_4 w4) + s^2/w4^2), multiplied through by w4^2.
    """
    w3 = w4 = TWO_PI * f
    return [(np.array([0.0, w4 * w4 / w3, w4 * w4]), np.array([1.0, w4 / q4, w4 * w4]))]


def wd() -> list[AnalogSection]:
    """
    W_d (horizontal, seated and standing): transition H_t with f_3 = f_4 = 2 Hz, Q_4 = 0.63.

    The constants are the same in EN 12299 and ISO 2631-1, only the band limiting Q
    differs between the two sets.
    """
    return transition(2.0)


def wc() -> list[AnalogSection]:
    """
    W_c (backrest, x): transition H_t with f_3 = f_4 = 8 Hz, Q_4 = 0.63, K = 1, no step.

    ISO 2631-1 Table 3 and EN 12299 give the same constants; W_c is W_d's curve moved up
    two octaves (docs/methods.md).
    """
    return transition(8.0)


SPERLING = (0.588, 1.911, 0.25, 0.277, 1.563, 0.0368)   # B(f) constants (docs/methods.md)
SPERLING_LATERAL = 1.25                                  # B_y = 1.25 B_z


def sperling_sections(axis: str) -> list[AnalogSection]:
    """
    Sperling's ride-index weighting B(f) as analogue sections in s (x and y lateral, z vertical).

    B_z(f) = 0.588 sqrt((1.911 f^2 + (0.25 f^2)^2) / ((1 - 0.277 f^2)^2 + (1.563 f -
    0.0368 f^3)^2)) is |N(jf) / D(jf)| with N(p) = 0.25 p^2 + sqrt(1.911) p and D(p) =
    0.0368 p^3 + 0.277 p^2 + 1.563 p + 1, p = s / 2 pi: a rational filter, stable (D is
    Hurwitz), with a zero at 0 Hz that removes gravity. D is split into its real root and
    a quadratic. No band limiting: Sperling's curve has none of its own.
    """
    gain, n1, n2, d2, d1, d3 = SPERLING
    scale = gain * (SPERLING_LATERAL if axis in ('x', 'y') else 1.0)
    p = 1.0 / TWO_PI                       # p = s / (2 pi): coefficients of s^k get p^k
    roots = np.roots([d3, d2, d1, 1.0])
    real = roots[np.argmin(np.abs(roots.imag))].real
    quadratic = np.real(np.poly(roots[np.abs(roots - real) > 1e-9]))
    # D(p) = d3 (p - real) (p^2 + q1 p + q0); in s: p^k -> s^k p^k
    num = scale * np.array([n2 * p * p, math.sqrt(n1) * p, 0.0])
    den_quadratic = d3 * np.array([quadratic[0] * p * p, quadratic[1] * p, quadratic[2]])
    den_linear = np.array([0.0, p, -real])
    return [(num, den_quadratic), (np.array([0.0, 0.0, 1.0]), den_linear)]


def _band_q(name: str) -> float:
    if name == 'en12299':
        return 0.71
    if name == 'iso2631':
        return 1.0 / math.sqrt(2.0)
    raise ParameterError(f"weighting {name!r}: must be one of {', '.join(WEIGHTINGS)}")


CURVES = ('wc', 'sperling_x', 'sperling_y', 'sperling_z')   # beside the axes' W_d, W_b


def weighting_sections(name: str, axis: str = 'z') -> list[AnalogSection]:
    """
    Analogue sections of the named set for a carbody axis: W_ab on z, W_ad on x and y.

    ``axis`` may also name a curve of ``CURVES``: ``wc`` (W_c with the set's band
    limiting, a backrest's x) or ``sperling_<axis>`` (Sperling's B, the same in both sets).
    """
    q = _band_q(name)
    if axis == 'z':
        return band_limiting(q) + (en12299_wb() if name == 'en12299' else iso2631_wb())
    if axis in ('x', 'y'):
        return band_limiting(q) + wd()
    if axis == 'wc':
        return band_limiting(q) + wc()
    if axis in CURVES:
        return sperling_sections(axis[-1])
    raise ParameterError(f"axis {axis!r}: must be one of {', '.join(AXES + CURVES)}")


def wb_sections(name: str) -> list[AnalogSection]:
    """Analogue sections of W_b alone (no band limiting)."""
    return weighting_sections(name)[2:]


def sections_response(sections: Sequence[AnalogSection], frequency: np.ndarray) -> np.ndarray:
    """Complex response of cascaded analogue sections at ``frequency`` (Hz)."""
    s = 1j * TWO_PI * np.asarray(frequency, dtype=float)
    response = np.ones_like(s)
    for b, a in sections:
        response = response * np.polyval(b, s) / np.polyval(a, s)
    return response


def weighting_magnitude(frequency: np.ndarray, name: str = 'en12299',
                        axis: str = 'z') -> np.ndarray:
    """|W(f)| of the named set and axis at ``frequency`` (Hz): W_ab on z, W_ad on x, y."""
    return np.abs(sections_response(weighting_sections(name, axis), frequency))


COMFORT_BAND = (0.5, 30.0)     # Hz: where the digital weighting must follow the analogue one
# ISO 8041 frequency-weighting tolerance, +12 % / -11 % (+-1 dB): the limit that applies
# from one octave above the lower to one octave below the upper band limit; applied here
# over the whole comfort band (stricter than the +-2 dB it allows at 0.5 Hz).
ISO8041_TOLERANCE = (0.89, 1.12)
WARN_DEVIATION = 0.02          # between 2 % and the ISO tolerance: usable, with a warning


def _bilinear(b: np.ndarray, a: np.ndarray, sample_rate: float,
              prewarp: np.ndarray) -> np.ndarray:
    """
    Map one second-order section through the bilinear transform, once per prewarp.

    Each ``prewarp`` (rad/s) gives one row of the result (m, 6), normalised to a0 = 1.

    With s = k (z - 1)/(z + 1), k = w / tan(w T / 2), a quadratic c0 s^2 + c1 s + c2 becomes
    (c0 k^2 + c1 k + c2) + 2 (c2 - c0 k^2) z^-1 + (c0 k^2 - c1 k + c2) z^-2 (times
    (1 + z^-1)^-2). Written out because ``scipy.signal.bilinear`` takes one k per call (1 ms)
    and the prewarp search needs 80 per section; the rows equal scipy's to 1e-12 (tests).
    """
    k = np.atleast_1d(prewarp) / np.tan(np.atleast_1d(prewarp) / (2.0 * sample_rate))

    def mapped(c: np.ndarray) -> np.ndarray:
        c0, c1, c2 = np.concatenate([np.zeros(3 - len(c)), c])
        k2 = k * k
        return np.stack([c0 * k2 + c1 * k + c2, 2.0 * (c2 - c0 * k2), c0 * k2 - c1 * k + c2],
                        axis=1)
    num, den = mapped(np.asarray(b, dtype=float)), mapped(np.asarray(a, dtype=float))
    return np.concatenate([num, den], axis=1) / den[:, :1]


def _matched_z(b: np.ndarray, a: np.ndarray, sample_rate: float) -> np.ndarray:
    """
    Map one section by the matched-z transform: poles and finite zeros by z = e^{sT}.

    Zeros at infinity go to z = 0 (a delay) rather than to Nyquist as in the bilinear
    transform, which keeps the magnitude near the 100 Hz band limit and W_d's roll-off
    right at low sample rates. The gain is set by the caller. scipy has no matched-z.
    """
    period = 1.0 / sample_rate
    finite = np.trim_zeros(np.asarray(b, dtype=float), 'f')
    zeros = np.roots(finite) if len(finite) > 1 else np.zeros(0)
    num = np.atleast_1d(np.real(np.poly(np.exp(zeros * period))))
    den = np.real(np.poly(np.exp(np.roots(a) * period)))
    return np.concatenate([num, np.zeros(3 - len(num)), den, np.zeros(3 - len(den))])


# least-squares evaluations of the whole-design refinement (``_refined``). N_MV's curves
# take up to 400 (W_d stops there unconverged, 0.1 s); the methods' (ISO 2631's second set,
# Sperling's B) 50: their in-band error grows by at most 0.02 % (measured at 61-500 Hz:
# W_d 0.440 -> 0.455 % at 200 Hz) and a process designs them in a quarter of the time
REFINE_EVALUATIONS = 400
METHOD_EVALUATIONS = 50


def digital_sos(name: str, sample_rate: float, axis: str = 'z',
                evaluations: int = REFINE_EVALUATIONS) -> np.ndarray:
    """
    Design the axis's weighting as digital second-order sections (scipy ``sos``, (n, 6)).

    For each analogue section the candidate with the smallest largest magnitude error over
    the comfort band is kept: ``scipy.signal.bilinear`` prewarped at 80 frequencies (a 1-D
    search scipy does not offer; a fixed prewarp at the section's own pole leaves 0.8 % at
    30 Hz and 500 Hz, the search 0.3 %), or the matched-z section with its minimax gain,
    which wins for sections whose high-frequency zeros the bilinear transform would fold
    onto Nyquist (W_d at 200 Hz: 1.9 % instead of 3.9 %; at 100 Hz 7.9 % instead of 19.5 %).
    """
    band = np.linspace(*COMFORT_BAND, 300)
    candidates = TWO_PI * np.geomspace(0.3, 0.45 * sample_rate, 80)
    rows = []
    for b, a in weighting_sections(name, axis):
        analogue = np.abs(sections_response([(b, a)], band))
        matched = _matched_z(b, a, sample_rate)
        r = _biquad_magnitude(matched[None, :], band, sample_rate)[0] / analogue
        matched[:3] /= math.sqrt(r.min() * r.max())      # minimax gain
        options = np.vstack([_bilinear(b, a, sample_rate, candidates), matched[None, :]])
        error = np.abs(_biquad_magnitude(options, band, sample_rate) / analogue - 1.0)
        rows.append(options[int(np.argmin(error.max(axis=1)))])
    return _refined(np.array(rows), name, sample_rate, axis, evaluations)


UPPER_CHECK = 80.0          # Hz: above the comfort band, W_b still matters up to here


def _refined(sos: np.ndarray, name: str, sample_rate: float, axis: str,
             evaluations: int) -> np.ndarray:
    """
    Refine the section-wise design as a whole.

    The numerators of every section but the high
    pass (whose zeros at z = 1 reject gravity exactly) fitted by ``scipy.optimize
    .least_squares`` to the analogue log magnitude over 0.5-30 Hz, with a weaker pull
    towards it from 30 to 80 Hz (weight 0.3 above, 0.1 below the analogue, so that no
    out-of-band gain grows). Poles are not touched, so stability is kept. The section
    errors partly cancel: at 200 Hz the largest in-band deviation falls from 1.9 % to
    0.45 %, at 500 Hz from 0.3 % to 0.1 %. Kept only where it helps in band.
    """
    from scipy.optimize import least_squares
    inside = np.geomspace(*COMFORT_BAND, 200)
    above = np.linspace(COMFORT_BAND[1], min(UPPER_CHECK, 0.45 * sample_rate), 40)[1:]
    target_in = np.log(weighting_magnitude(inside, name, axis))
    target_above = np.log(weighting_magnitude(above, name, axis))

    def log_magnitude(numerators: np.ndarray, frequency: np.ndarray) -> np.ndarray:
        rows = sos.copy()
        rows[1:, :3] = numerators.reshape(-1, 3)
        return np.sum(np.log(_biquad_magnitude(rows, frequency, sample_rate)), axis=0)

    def gradient(numerators: np.ndarray, frequency: np.ndarray) -> np.ndarray:
        """Return d log|H| / d numerators, (f, 3 m): Re(z^-j / N(z)) per section."""
        z = np.exp(-1j * TWO_PI * frequency / sample_rate)[:, None]
        powers = np.hstack([np.ones_like(z), z, z * z])               # (f, 3)
        cols = []
        for c in numerators.reshape(-1, 3):
            cols.append(np.real(powers / (powers @ c)[:, None]))
        return np.hstack(cols)

    def residuals(numerators: np.ndarray) -> np.ndarray:
        d = log_magnitude(numerators, above) - target_above
        return np.concatenate([log_magnitude(numerators, inside) - target_in,
                               0.3 * np.maximum(d, 0.0) + 0.1 * np.minimum(d, 0.0)])

    def jacobian(numerators: np.ndarray) -> np.ndarray:
        d = log_magnitude(numerators, above) - target_above
        weight = np.where(d > 0.0, 0.3, 0.1)[:, None]
        return np.vstack([gradient(numerators, inside), weight * gradient(numerators, above)])

    start = sos[1:, :3].ravel()
    fit = least_squares(residuals, start, jac=jacobian, x_scale='jac', max_nfev=evaluations)
    before = np.max(np.abs(log_magnitude(start, inside) - target_in))
    after = np.max(np.abs(log_magnitude(fit.x, inside) - target_in))
    if not (np.all(np.isfinite(fit.x)) and after < before):
        return sos
    out = sos.copy()
    out[1:, :3] = fit.x.reshape(-1, 3)
    return out


def _biquad_magnitude(rows: np.ndarray, frequency: np.ndarray, sample_rate: float
                      ) -> np.ndarray:
    """|H| of each sos row (m, 6) at ``frequency`` (Hz): all candidates in one array op."""
    z = np.exp(-1j * TWO_PI * frequency / sample_rate)[None, :]
    num = rows[:, 0:1] + rows[:, 1:2] * z + rows[:, 2:3] * z * z
    den = rows[:, 3:4] + rows[:, 4:5] * z + rows[:, 5:6] * z * z
    return np.abs(num / den)


_SOS_CACHE: dict[tuple[str, float, str, int], np.ndarray] = {}


def cached_digital_sos(name: str, sample_rate: float, axis: str = 'z',
                       evaluations: int = REFINE_EVALUATIONS) -> np.ndarray:
    """``digital_sos`` once per (set, rate, axis, evaluations): a design takes ~0.1 s."""
    # x, y share W_d; Sperling's x and y share B_y, and B does not depend on the set
    key = (name, float(sample_rate), 'x' if axis == 'y' else axis, evaluations)
    if axis.startswith('sperling_'):
        key = ('sperling', float(sample_rate), 'sperling_z' if axis == 'sperling_z'
               else 'sperling_x', evaluations)
    if key not in _SOS_CACHE:
        _SOS_CACHE[key] = digital_sos(name, sample_rate, axis, evaluations)
    return _SOS_CACHE[key].copy()


def digital_deviation(name: str, sample_rate: float, axis: str = 'z',
                      evaluations: int = REFINE_EVALUATIONS) -> tuple[float, float]:
    """
    (lowest, highest) ratio |digital| / |analogue| over the comfort band (0.5-30 Hz).

    1.0 is perfect; ISO 8041 allows 0.89-1.12. Below ~100 Hz the 100 Hz band-limiting pole
    lies beyond Nyquist and the ratio drifts away from 1 near 30 Hz.
    """
    from scipy import signal
    band = np.linspace(*COMFORT_BAND, 600)
    _, h = signal.sosfreqz(cached_digital_sos(name, sample_rate, axis, evaluations), worN=band,
                           fs=sample_rate)
    ratio = np.abs(h) / weighting_magnitude(band, name, axis)
    return float(ratio.min()), float(ratio.max())


def rate_assessment(name: str, sample_rate: float) -> tuple[float, str]:
    """
    Largest deviation of the digital weightings (all axes) at ``sample_rate``, and a warning.

    Raises RateError when a weighting leaves the ISO 8041 tolerance anywhere in 0.5-30 Hz;
    the warning is '' when every axis is within ``WARN_DEVIATION`` (2 %).
    """
    if not (math.isfinite(sample_rate) and sample_rate > 2 * COMFORT_BAND[1]):
        raise RateError(f'sample rate {sample_rate:g} Hz: cannot represent the comfort band '
                        f'up to {COMFORT_BAND[1]:g} Hz')
    worst, where = 0.0, 'z'
    for axis in AXES[1:]:          # x and y share W_d
        lo, hi = digital_deviation(name, sample_rate, axis)
        if lo < ISO8041_TOLERANCE[0] or hi > ISO8041_TOLERANCE[1]:
            raise RateError(
                f'sample rate {sample_rate:g} Hz: the digital {name} weighting of axis '
                f'{axis} deviates {100 * (lo - 1 if 1 - lo > hi - 1 else hi - 1):+.1f} % from '
                'the analogue in 0.5-30 Hz, outside the ISO 8041 tolerance (+12 %/-11 %)')
        if max(1 - lo, hi - 1) > worst:
            worst, where = max(1 - lo, hi - 1), axis
    warning = '' if worst <= WARN_DEVIATION else (
        f'sample rate {sample_rate:g} Hz: the digital {name} weighting deviates up to '
        f'{100 * worst:.1f} % from the analogue in 0.5-30 Hz (axis {where}); within ISO 8041')
    return worst, warning


class WeightingFilter:
    """
    Causal streaming W_ab filter (never filtfilt: that would square the weighting).

    ``step(x) -> y`` over chunks with persistent state; ``x`` is (n,) or (n, channels), the
    channels filtered alike in one call. The state starts at the steady state of the first
    sample, so a constant offset (gravity on a real accelerometer) gives no start-up
    transient: W_ab has no DC gain. ``reset`` does the same after a gap.
    """

    def __init__(self, name: str, sample_rate: float, axis: str = 'z',
                 evaluations: int = REFINE_EVALUATIONS):
        from scipy import signal
        self.sos = cached_digital_sos(name, sample_rate, axis, evaluations)
        self._steady = signal.sosfilt_zi(self.sos)      # state for a unit constant input
        self._state: np.ndarray | None = None

    def reset(self) -> None:
        """Forget the state; the next sample initialises it again."""
        self._state = None

    def step(self, x: np.ndarray) -> np.ndarray:
        from scipy import signal
        x = np.asarray(x, dtype=float)
        if x.size == 0:
            return x.copy()
        if self._state is None:
            first = np.asarray(x[0])
            self._state = self._steady[..., None] * first if first.ndim else \
                self._steady * first
        y, self._state = signal.sosfilt(self.sos, x, axis=0, zi=self._state)
        return y


class CarbodyWeighting:
    """
    The three axes at once: W_d on x and y (one ``sosfilt`` call for both), W_ab on z.

    ``step(f) -> y`` with ``f`` (n, 3) in the carbody frame; two ``WeightingFilter``s. A
    ``backrest`` sensor has W_c on x (EN 12299's a_XD for N_VA), so x and y run apart.
    """

    def __init__(self, name: str, sample_rate: float, backrest: bool = False,
                 evaluations: int = REFINE_EVALUATIONS):
        self.x = WeightingFilter(name, sample_rate, 'wc', evaluations) if backrest else None
        self.xy = WeightingFilter(name, sample_rate, 'x', evaluations)
        self.z = WeightingFilter(name, sample_rate, 'z', evaluations)

    def reset(self) -> None:
        if self.x is not None:
            self.x.reset()
        self.xy.reset()
        self.z.reset()

    def step(self, f: np.ndarray) -> np.ndarray:
        y = np.empty((len(f), 3))
        if len(f):
            if self.x is None:
                y[:, :2] = self.xy.step(f[:, :2])
            else:
                y[:, 0] = self.x.step(f[:, 0])
                y[:, 1] = self.xy.step(f[:, 1])
            y[:, 2] = self.z.step(f[:, 2])
        return y
