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
Condition monitoring as a stream: the vehicle identified from every period of data.

The estimator's points keep their measured spectra (``PointEstimator.take_spectrum``);
every ``period`` seconds of data this takes them, with the speeds heard in that period, as
a ``Period``, and ``identify`` fits it (about a second of CPU: the node runs it beside its
intake, not in it). ROS-free, so it is tested without DDS.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .identification import contract, fit_spectra, unidentified
from ..comfort.estimator import ComfortMonitor
from ..comfort.spectra import WelchSpectrum
from ..errors import IdentificationError
from ..model.track import KMH
from ..model.vehicle_parameters import VehicleParameters

NS = 1_000_000_000
SPEED_SPREAD = 0.05       # relative speed range over a period beyond which it is said


@dataclass(frozen=True)
class Period:
    """What one period of data gave: spectra per point, speeds (m/s), its span (ns)."""

    spectra: dict[str, WelchSpectrum]
    speeds: np.ndarray
    start_ns: int
    end_ns: int


class ConditionMonitor:
    """``add_speeds`` and ``step`` as data arrive; ``step`` returns a due ``Period``."""

    def __init__(self, base: VehicleParameters, roughness: float, nominal: dict[str, float],
                 period: float):
        self.base, self.roughness, self.nominal = base, float(roughness), dict(nominal)
        self.period_ns = int(round(period * NS))
        self._start: int | None = None
        self._speeds: list[float] = []

    def add_speeds(self, speeds) -> None:
        """Speeds (m/s) heard since the last call."""
        self._speeds.extend(float(s) for s in speeds)

    def waiting(self, newest_ns: int | None) -> str:
        """How much of the first period is still to come (for the diagnostics)."""
        if self._start is None or newest_ns is None:
            return f'waiting for data: identifies every {self.period_ns / NS / 60:g} min of it'
        done = (newest_ns - self._start) / NS
        return (f'collecting: {done / 60:.1f} of {self.period_ns / NS / 60:g} min of data for '
                'the next identification')

    def step(self, monitor: ComfortMonitor, newest_ns: int,
             points: Sequence[str] | None = None) -> Period | None:
        """
        Take the period's spectra once ``newest_ns`` (the latest stamp) completes it.

        ``points``: the carbody points to identify from (None: all); a seat's own sensors
        are no point of the vehicle model.
        """
        if self._start is None:
            self._start = int(newest_ns)
            return None
        if newest_ns - self._start < self.period_ns:
            return None
        spectra = {p: s for p, est in monitor.estimators.items()
                   if (points is None or p in points)
                   and (s := est.take_spectrum()) is not None and s.segments}
        period = Period(spectra, np.array(self._speeds), self._start, int(newest_ns))
        self._start, self._speeds = int(newest_ns), []
        return period

    def identify(self, period: Period) -> dict:
        """Identify the vehicle from one period: the ``identify --json`` object."""
        duration = (period.end_ns - period.start_ns) / NS
        points = list(period.spectra)
        if not len(period.speeds):
            why = 'no /vehicle/speed in this period: the fit needs the speed'
            return contract(unidentified(why), self.nominal, float('nan'), duration, [], 0,
                            points, why=why)
        speed = float(np.mean(period.speeds))
        warnings = []
        if np.ptp(period.speeds) > SPEED_SPREAD * speed:
            warnings.append(f'the speed varied from {period.speeds.min() / KMH:.0f} to '
                            f'{period.speeds.max() / KMH:.0f} km/h; the fit assumes the mean')
        try:
            result = fit_spectra(period.spectra, self.base, speed, self.roughness)
        except IdentificationError as exc:
            return contract(unidentified(str(exc)), self.nominal, speed / KMH, duration,
                            warnings, 0, points, why=str(exc))
        return contract(result.estimates, self.nominal, speed / KMH, duration,
                        warnings + result.warnings, result.segments, points,
                        result.track_shape, result.adequacy)
