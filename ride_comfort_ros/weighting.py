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
Frequency weighting W_ab = W_a * W_b of vertical carbody acceleration.

Two constant sets (ERRATA, "The two W_b constant sets"):

* ``en12299``: the paper's eq. (45)-(46) with Q_3 = 0.8 (EN 12299). Reproduces the paper.
* ``iso2631``: ISO 2631-4 / ISO 8041-1 W_b (band limiting with Q = 1/sqrt(2), H_t, H_s),
  the one vibration meters are tested against. It differs from the EN set by -7.5 % at 4 Hz
  and +13 % at 16 Hz.

Each weighting travels as a list of analogue second-order sections ``(b, a)`` in s
(coefficients highest power first), so the digital filter can be discretised section by
section with prewarping at each section's own frequency.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from .errors import ParameterError
from .parameters import WEIGHTINGS

AnalogSection = tuple[np.ndarray, np.ndarray]

TWO_PI = 2.0 * math.pi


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
    """Eq. (46) with the EN 12299 constants, Q_3 = 0.8 included (ERRATA item 8)."""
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


def weighting_sections(name: str) -> list[AnalogSection]:
    """Analogue sections of W_ab for the named constant set."""
    if name == 'en12299':
        return band_limiting(q=0.71) + en12299_wb()
    if name == 'iso2631':
        return band_limiting(q=1.0 / math.sqrt(2.0)) + iso2631_wb()
    raise ParameterError(f"weighting {name!r}: must be one of {', '.join(WEIGHTINGS)}")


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


def weighting_magnitude(frequency: np.ndarray, name: str = 'en12299') -> np.ndarray:
    """|W_ab(f)| of the named set at ``frequency`` (Hz)."""
    return np.abs(sections_response(weighting_sections(name), frequency))


COMFORT_BAND = (0.5, 30.0)     # Hz: where the digital W_ab must follow the analogue one


def _bilinear(b: np.ndarray, a: np.ndarray, sample_rate: float,
              prewarp: float) -> np.ndarray:
    """One section through the bilinear transform made exact at ``prewarp`` (rad/s)."""
    from scipy import signal
    k = prewarp / math.tan(prewarp / (2.0 * sample_rate))   # s = k (z - 1) / (z + 1)
    bz, az = signal.bilinear(b, a, fs=k / 2.0)
    return np.concatenate([bz, az]) / az[0]


def digital_sos(name: str, sample_rate: float) -> np.ndarray:
    """
    W_ab as digital second-order sections (scipy ``sos`` array, shape (4, 6)).

    Each analogue section goes through ``scipy.signal.bilinear`` prewarped at the frequency
    that minimises its largest magnitude error over the comfort band (a 1-D search that
    scipy does not offer; a fixed prewarp at the section's own pole leaves 0.8 % at 30 Hz
    and 500 Hz, the search 0.3 %). See the tests for the figures at 200 and 500 Hz.
    """
    from scipy import signal
    band = np.linspace(*COMFORT_BAND, 300)
    candidates = TWO_PI * np.geomspace(0.3, 0.45 * sample_rate, 80)
    rows = []
    for b, a in weighting_sections(name):
        analogue = np.abs(sections_response([(b, a)], band))

        def worst(row: np.ndarray) -> float:
            _, h = signal.sosfreqz(row[None, :], worN=band, fs=sample_rate)
            return float(np.max(np.abs(np.abs(h) / analogue - 1.0)))
        rows.append(min((_bilinear(b, a, sample_rate, w) for w in candidates), key=worst))
    return np.array(rows)


_SOS_CACHE: dict[tuple[str, float], np.ndarray] = {}


def cached_digital_sos(name: str, sample_rate: float) -> np.ndarray:
    """``digital_sos`` computed once per (set, rate): the prewarp search takes ~0.2 s."""
    key = (name, float(sample_rate))
    if key not in _SOS_CACHE:
        _SOS_CACHE[key] = digital_sos(name, sample_rate)
    return _SOS_CACHE[key].copy()


class WeightingFilter:
    """
    Causal streaming W_ab filter (never filtfilt: that would square the weighting).

    ``step(x) -> y`` over chunks with persistent state. The state starts at the steady
    state of the first sample, so a constant offset (gravity on a real accelerometer) gives
    no start-up transient: W_ab has no DC gain. ``reset`` does the same after a gap.
    """

    def __init__(self, name: str, sample_rate: float):
        from scipy import signal
        self.sos = cached_digital_sos(name, sample_rate)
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
            self._state = self._steady * x[0]
        y, self._state = signal.sosfilt(self.sos, x, zi=self._state)
        return y
