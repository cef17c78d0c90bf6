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

"""One named exception per failure kind; each message is one line naming where."""


class RideComfortError(Exception):
    """Base of every error this package raises on purpose (bad input, not bugs)."""


class ParameterError(RideComfortError, ValueError):
    """A configuration value is missing, unknown, of the wrong type or breaks a rule."""


class ModelError(RideComfortError):
    """The vehicle model cannot be built or discretised as asked (e.g. rate too low)."""


class BagError(RideComfortError):
    """A bag is missing, unreadable, truncated or holds no usable topic."""


class RateError(RideComfortError):
    """A sample rate at which the digital weightings cannot meet ISO 8041's tolerance."""


class OutputError(RideComfortError):
    """An output cannot be created where asked: it exists, its directory is missing, or disk."""


class StampError(RideComfortError, ValueError):
    """A time stamp that a ROS message cannot carry (beyond int32 seconds)."""


class IdentificationError(RideComfortError, ValueError):
    """A record that the vehicle cannot be identified from (too short, unknown points)."""
