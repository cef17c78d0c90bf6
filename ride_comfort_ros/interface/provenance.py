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
How a bag was made: the ``custom_data`` every bag the project writes carries.

rosbag2's ``custom_data`` is a map of strings, so structured values (the vehicle, the
summary) are JSON text. The same map is the MCAP metadata record ``ride_comfort`` (written
when the bag opens and again at its close) and ``metadata.yaml``'s ``custom_data``.
Keys are public: tools read them.
"""

from __future__ import annotations

import dataclasses
import json
import shlex
from typing import Any, Mapping, Sequence

from ..bags.writer import package_version
from ..model.vehicle_parameters import VehicleParameters
from ..outputs import strict_json

JSON_KEYS = ('vehicle', 'summary', 'route', 'rough_sections')


def _json(value: Any) -> str:
    return strict_json(value, sort_keys=True)


def base(command: Sequence[str], kind: str, vehicle_id: str = '') -> dict[str, str]:
    """Return what every bag says: package, version, command line, kind (and the vehicle)."""
    return {'package': 'ride_comfort_ros', 'version': package_version(),
            'command': shlex.join(command), 'kind': kind,
            **({'vehicle_id': vehicle_id} if vehicle_id else {})}


def simulated_run(command: Sequence[str], vehicle: VehicleParameters, speed_kmh: float,
                  seed: int, track: str, roughness: float, weighting: str,
                  sample_rate: float, duration: float, vehicle_id: str = '',
                  route: Mapping[str, str] | None = None) -> dict[str, str]:
    """
    Provenance of a ``simulate`` bag (units in the key names: SI but km/h).

    ``route``: the ``route`` and ``rough_sections`` keys (JSON text) of a run on a route or
    with rough sections (``pipeline.route.RouteSettings.provenance``); ``speed_kmh`` is
    then the cruise speed.
    """
    vehicle_values = {k: v for k, v in dataclasses.asdict(vehicle).items() if v is not None}
    return {**base(command, 'simulation', vehicle_id), 'vehicle': _json(vehicle_values),
            'speed_kmh': f'{speed_kmh:g}', 'seed': str(seed), 'track': track,
            'track_roughness_A': f'{roughness:.6g}', 'weighting': weighting,
            'sample_rate_hz': f'{sample_rate:g}', 'duration_s': f'{duration:g}',
            **(route or {})}


def evaluation(command: Sequence[str], source: str, weighting: str) -> dict[str, str]:
    """Provenance of a ``replay --out`` comfort bag: what was evaluated, and how."""
    return {**base(command, 'evaluation'), 'source_bag': source, 'weighting': weighting}


def summary_entry(summary: Mapping[str, Any]) -> dict[str, str]:
    """Return the per-point whole-record summary entry, added at the close."""
    return {'summary': _json(summary)}


def parse(custom: Mapping[str, str]) -> dict[str, Any]:
    """custom_data with its JSON values decoded (a value that is not JSON is kept as text)."""
    out: dict[str, Any] = dict(custom)
    for key in JSON_KEYS:
        if key in out:
            try:
                out[key] = json.loads(out[key])
            except (TypeError, ValueError):
                pass
    return out


def describe(custom: Mapping[str, str]) -> str:
    """One line for ``replay``: who made the bag and how ('' for a bag from elsewhere)."""
    if custom.get('package') != 'ride_comfort_ros':
        return ''
    what = [f"ride_comfort_ros {custom.get('version', '?')}"]
    if custom.get('command'):
        what.append(custom['command'])
    keys = ('speed_kmh', 'seed', 'track', 'weighting', 'source_bag')
    details = [f'{k} {custom[k]}' for k in keys if k in custom]
    return ': '.join(what) + (f" ({', '.join(details)})" if details else '')
