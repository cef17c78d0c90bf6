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

"""The sensor frame: units and mounting, given or read once off the window's samples."""

import math

import numpy as np
from ride_comfort_ros.comfort.mounting import MountingSpec
from ride_comfort_ros.comfort.sensor_frame import SensorFrame
from ride_comfort_ros.comfort.specific_force import G0


def tilted(n=200, pitch_deg=5.0, scale=1.0):
    """Gravity seen by a sensor pitched by ``pitch_deg``, plus small noise, over ``scale``."""
    rng = np.random.default_rng(3)
    p = math.radians(pitch_deg)
    g = G0 * np.array([-math.sin(p), 0.0, math.cos(p)])
    return (g + rng.normal(0.0, 0.05, (n, 3))) / scale


def test_given_mounting_and_units_leave_nothing_to_read():
    frame = SensorFrame(MountingSpec(False, 1.0, 2.0, 3.0), 'g')
    assert frame.known and frame.mounting.source == 'given'
    assert frame.force_units.scale == G0
    assert frame.scaled(np.ones((1, 3))).tolist() == [[G0, G0, G0]]
    # with an auto mounting, given units are still checked for gravity with it
    assert SensorFrame(None, 'g').force_units is None


def test_units_then_mounting_are_read_off_the_window_only():
    # g samples, pitched by 5 degrees, then twice as many that are neither m/s^2 nor g and
    # lie along x: read off all samples, they would refuse the point or tip the mounting
    frame, notes = SensorFrame(None, 'auto'), []
    force = np.concatenate([tilted(scale=G0), np.tile([[2.0, 0.0, 0.0]], (400, 1))])
    window = np.arange(600) < 200
    assert not frame.known
    assert frame.scaled(force) is force                  # held samples stay unscaled
    out = frame.settle(force, window, notes, 'p')
    assert np.array_equal(out, force * G0)
    assert notes == ['p: units: g detected: median |f| 1.00; scaled by 9.80665 to m/s^2']
    assert frame.known and frame.mounting.source == 'auto'
    assert abs(frame.mounting.pitch_deg - 5.0) < 0.1       # noise 0.05 m/s^2 over 200
    assert abs(frame.mounting.roll_deg) < 0.1


def test_with_a_given_mounting_only_the_units_are_read():
    frame, notes = SensorFrame(MountingSpec(False, 0.0, 0.0, 0.0), 'auto'), []
    assert frame.force_units is None and not frame.known
    out = frame.settle(tilted(), np.ones(200, bool), notes, 'p')
    assert frame.force_units.scale == 1.0 and frame.mounting.source == 'given'
    assert notes == [] and out.shape == (200, 3)


def test_a_signal_without_gravity_is_refused_with_an_auto_mounting():
    frame, notes = SensorFrame(None, 'auto'), []
    noise = np.random.default_rng(4).normal(0.0, 0.3, (500, 3))
    assert frame.settle(noise, np.ones(500, bool), notes, 'p') is None
    assert frame.force_units.refusal.startswith('no gravity in the signal')
    assert frame.mounting is None and notes == []
