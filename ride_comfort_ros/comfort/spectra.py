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
Measured acceleration spectra: a streaming Welch average of a uniformly sampled record.

A record may be a day long, so it cannot be handed to ``scipy.signal.welch`` whole. The
stream is cut into runs of whole segments (Hann window, half overlap, mean removed per
segment: scipy's defaults); scipy averages each run and this class keeps the
segment-weighted mean of those averages. Over one contiguous stream that is scipy's Welch
estimate of the whole stream, up to the order of the sums (test_spectra.py). A
``restart`` (a gap, a new segment of the resampler) drops the unfinished segment, so no
segment ever spans a discontinuity.
"""

from __future__ import annotations

import numpy as np
from scipy import integrate, signal

SEGMENT = 10.0        # s: 0.1 Hz resolution, finer than the bending peak (2 zeta f ~ 0.3 Hz)


class WelchSpectrum:
    """One-sided PSD per channel ((unit)^2/Hz) of contiguous pieces: ``add``, ``restart``."""

    def __init__(self, rate: float, channels: int, segment: float = SEGMENT):
        self.rate = float(rate)
        self.nperseg = int(round(segment * rate))
        self.step = self.nperseg // 2
        self.segments = 0
        self._sum = np.zeros((self.nperseg // 2 + 1, channels))
        # the samples not yet in a whole segment, as the pieces they came in: joined only
        # once a segment is complete (a live node adds 75-250 samples per drain, and joining
        # at every call copied up to a whole segment each time)
        self._pieces: list[np.ndarray] = []
        self._held = 0

    def restart(self) -> None:
        """Drop the unfinished segment: the next sample does not follow the last one."""
        self._pieces, self._held = [], 0

    def add(self, values: np.ndarray) -> None:
        """Append samples (n, channels) that follow the previous ones without a gap."""
        values = np.array(values, dtype=float)          # a copy: the caller may reuse its array
        if not len(values):
            return
        self._pieces.append(values)
        self._held += len(values)
        if self._held < self.nperseg:
            return
        buffer = np.concatenate(self._pieces)
        whole = (len(buffer) - self.nperseg) // self.step + 1
        used = self.nperseg + (whole - 1) * self.step
        _, psd = signal.welch(buffer[:used], fs=self.rate, window='hann',
                              nperseg=self.nperseg, noverlap=self.nperseg - self.step,
                              detrend='constant', scaling='density', axis=0)
        self._sum += psd * whole
        self.segments += whole
        rest = buffer[whole * self.step:]
        self._pieces, self._held = [rest], len(rest)

    def take(self) -> 'WelchSpectrum':
        """
        Return the average so far, and start a new one here (the next period's).

        The unfinished segment stays: the stream goes on, only the average restarts.
        """
        done = WelchSpectrum.__new__(WelchSpectrum)
        done.__dict__.update(self.__dict__, _sum=self._sum.copy(), _pieces=[], _held=0)
        self._sum = np.zeros_like(self._sum)
        self.segments = 0
        return done

    @property
    def frequency(self) -> np.ndarray:
        """Hz, 0 to the Nyquist frequency in steps of 1/segment."""
        return np.fft.rfftfreq(self.nperseg, 1.0 / self.rate)

    def psd(self) -> np.ndarray:
        """Mean over every whole segment so far (NaN before the first)."""
        if not self.segments:
            return np.full_like(self._sum, np.nan)
        return self._sum / self.segments


def vertical_spectra(signals: dict, rate: float, segment: float) -> dict[str, WelchSpectrum]:
    """Point -> WelchSpectrum of a vertical record (x, y zero), as the estimator keeps them."""
    out = {}
    for point, z in signals.items():
        z = np.asarray(z, dtype=float)
        spectrum = WelchSpectrum(rate, 3, segment)
        spectrum.add(np.column_stack([np.zeros_like(z), np.zeros_like(z), z]))
        out[point] = spectrum
    return out


def band_rms(frequency: np.ndarray, psd: np.ndarray, low: float, high: float) -> np.ndarray:
    """Return the rms (unit) of a one-sided PSD's part between ``low`` and ``high`` Hz."""
    inside = (frequency >= low) & (frequency <= high)
    return np.sqrt(integrate.trapezoid(psd[inside], frequency[inside], axis=0))
