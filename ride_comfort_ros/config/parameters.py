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
The parameter contract: names, units, rules, and loading of the one YAML truth.

Values live in ``config/ride_comfort.yaml`` only; this module holds what each name
means (unit, description, rule) so that the command line and the ROS nodes validate and
describe them the same way. Parameter names are public: scripts and nodes use them.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
import math
from pathlib import Path
import re
import sys
from typing import Any, Iterable, Mapping, Sequence

import yaml

from ..comfort.specific_force import UNITS
from ..comfort.stamps import STAMPS
from ..comfort.weighting import WEIGHTINGS
from ..errors import ParameterError
from ..interface.seats import ROLES, Seat
from ..model.track import MAX_SPEED_KMH, SECTION_RAMP, SPEED_LIMIT_REASON, TRACK_QUALITIES
from ..model.vehicle_parameters import VehicleParameters
from ..ride.running import MODES as RUNNING_MODES

PACKAGE_NAME = 'ride_comfort_ros'
CONFIG_FILE_NAME = 'ride_comfort.yaml'
SIMULATOR_NODE = 'track_vehicle_sim'
ESTIMATOR_NODE = 'comfort_estimator'
NODES = (SIMULATOR_NODE, ESTIMATOR_NODE)
ALL_NODES = '/**'
AUTO = 'auto'
# the estimator's seats (N_VA): ROS flattens the YAML mapping seats: {NAME: {floor: TOPIC,
# ...}} into the string parameters seats.NAME.floor etc., which a node can declare from its
# overrides; the command line reads the same flat names (one form for both)
SEATS = 'seats'
SEAT_NAME = re.compile(r'[A-Za-z][A-Za-z0-9_]*')    # a ROS parameter name token


@dataclass(frozen=True)
class ParameterSpec:
    """What a user-set quantity is: its name, unit, meaning and validity rule."""

    name: str
    unit: str
    description: str
    kind: str = 'float'            # float | int | str | bool | str_list | rate | floats
    #                                | sections (the last two: lists, also as one string)
    rule: str = 'positive'         # positive | non_negative | ratio | any
    choices: tuple[str, ...] = ()
    optional: bool = False         # may be absent from the config (derived or unused)
    bounds: tuple[float, float] | None = None   # plausible range, in ``unit`` (inclusive)
    why: str = ''                  # what the range stands for (said in the error and docs)

    def check(self, value: Any, where: str) -> Any:
        """Return ``value`` converted to this parameter's type, or raise ParameterError."""
        label = f"{where}: parameter '{self.name}'"
        if self.kind == 'rate':       # Hz, or 'auto' (None): measured from the stamps
            if isinstance(value, str) and value.strip().lower() == AUTO:
                return None
            return dataclasses.replace(self, kind='float').check(value, where)
        if self.kind in ('floats', 'sections'):
            return self._check_list(value, label)
        if self.kind == 'float':
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                value = _parse_float(value, label)
            value = float(value)
            if not math.isfinite(value):
                raise ParameterError(f'{label} = {value}: must be finite')
            if self.rule == 'positive' and not value > 0.0:
                raise ParameterError(f'{label} = {value:g}: must be positive ({self.unit})')
            if self.rule == 'non_negative' and value < 0.0:
                raise ParameterError(f'{label} = {value:g}: must be non-negative ({self.unit})')
            if self.rule == 'ratio' and not 0.0 <= value < 1.0:
                raise ParameterError(f'{label} = {value:g}: must be in [0, 1)')
            self.check_bounds(value, label)
            return value
        if self.kind == 'int':
            if isinstance(value, str):
                try:
                    value = int(value, 0)
                except ValueError:
                    raise ParameterError(f'{label} = {value!r}: must be an integer') from None
            if isinstance(value, bool) or not isinstance(value, int):
                raise ParameterError(f'{label} = {value!r}: must be an integer')
            if self.rule == 'non_negative' and value < 0:
                raise ParameterError(f'{label} = {value}: must be non-negative')
            if self.rule == 'positive' and value <= 0:
                raise ParameterError(f'{label} = {value}: must be positive')
            return value
        if self.kind == 'bool':
            if isinstance(value, str) and value.lower() in ('true', 'false'):
                return value.lower() == 'true'
            if not isinstance(value, bool):
                raise ParameterError(f'{label} = {value!r}: must be true or false')
            return value
        if self.kind == 'str':
            value = str(value)
            if self.choices and value not in self.choices:
                raise ParameterError(
                    f"{label} = {value!r}: must be one of {', '.join(self.choices)}")
            return value
        if self.kind == 'str_list':
            if isinstance(value, str):
                value = [v for v in value.split(',') if v]
            if not isinstance(value, (list, tuple)) or not value or \
                    not all(isinstance(v, str) and v for v in value):
                raise ParameterError(f'{label} = {value!r}: must be a non-empty list of strings')
            return list(value)
        raise AssertionError(self.kind)

    def _check_list(self, value: Any, label: str) -> list:
        """
        Return a list of numbers (``floats``) or of ``START:END:FACTOR`` sections ('': none).

        Either as a list or as one comma-separated string (what a ROS string parameter, a
        launch argument or a command-line option carries). Each number follows ``rule``
        and ``bounds``; sections must not overlap with their ramps (``track.section_map``).
        """
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            value = [value]     # one stop given as '-p stops:=1000.0' arrives as a double
        items = [v.strip() for v in value.split(',')] if isinstance(value, str) else value
        if isinstance(items, (list, tuple)) and all(isinstance(v, str) for v in items):
            items = [v for v in items if v.strip()]
        if not isinstance(items, (list, tuple)):
            raise ParameterError(f'{label} = {value!r}: must be a list (or a comma-separated '
                                 'string)')
        number = dataclasses.replace(self, kind='float')
        if self.kind == 'floats':
            out = [number.check(v, label) for v in items]
            if sorted(out) != out or len(set(out)) != len(out):
                raise ParameterError(f'{label} = {value!r}: must increase strictly')
            return out
        sections = []
        for item in items:
            parts = item.split(':') if isinstance(item, str) else []
            if len(parts) != 3:
                raise ParameterError(f'{label}: {item!r}: expected START_M:END_M:FACTOR')
            start, end = (number.check(v, label) for v in parts[:2])
            factor = _parse_float(parts[2], label)
            if not (math.isfinite(factor) and 0.0 < factor <= MAX_SECTION_FACTOR):
                raise ParameterError(f'{label}: {item!r}: the factor must be within 0 '
                                     f'(exclusive) and {MAX_SECTION_FACTOR:g}')
            if not end > start:
                raise ParameterError(f'{label}: {item!r}: the end must lie beyond the start')
            sections.append((start, end, factor))
        sections.sort()
        for (_, end, _), (start, _, _) in zip(sections, sections[1:]):
            if start - end < 2 * SECTION_RAMP:
                raise ParameterError(f'{label} = {value!r}: sections closer than '
                                     f'{2 * SECTION_RAMP:g} m (their ramps would overlap)')
        return sections

    def text(self, value: Any) -> Any:
        """Return ``value`` as a ROS parameter carries it (the lists as one string)."""
        if self.kind == 'floats':
            return ', '.join(repr(float(v)) for v in value)
        if self.kind == 'sections':
            return ', '.join(f'{float(a)!r}:{float(b)!r}:{float(f)!r}' for a, b, f in value)
        return value

    def check_bounds(self, value: float, label: str) -> None:
        """Raise ParameterError when ``value`` lies outside ``bounds``."""
        if self.bounds is not None and not self.bounds[0] <= value <= self.bounds[1]:
            raise ParameterError(
                f'{label} = {value:g}: outside {self.range_text()}'
                + (f' ({self.why})' if self.why else ''))

    def range_text(self) -> str:
        """Return the plausible range as text, e.g. ``5000 to 200000 kg``."""
        assert self.bounds is not None, 'only a bounded parameter has a range'
        lo, hi = self.bounds
        unit = '' if self.unit in ('', '1') else f' {self.unit}'
        return f'{lo:g} to {hi:g}{unit}'


def _parse_float(value: Any, label: str) -> float:
    if isinstance(value, bool):    # YAML true/false: float(True) would be 1.0
        raise ParameterError(f'{label} = {str(value).lower()}: must be a number')
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ParameterError(f'{label} = {value!r}: must be a number') from None


S = ParameterSpec
MAX_SECTION_FACTOR = 100.0     # a rough section's factor on A: at most 100 (10x the rms)

# Table 2 of the paper, in the names of the public contract (SI units). The bounds are
# what a railway vehicle can be, wide around Table 2 (light-rail car to locomotive): far
# outside them the linear model is not a vehicle any more and its numbers overflow or
# vanish (carbody_mass = 1e300 broke the eigen-solver, 1e-30 gave nan). Inside them the
# prediction and the simulation are finite (test_parameters.py sweeps every corner).
BODY = 'a railway carbody: light-rail car to locomotive'
BOGIE = 'a railway bogie'
SUSPENSION = 'a railway suspension'
DAMPER = 'a railway damper; far beyond, the joint is rigid, not viscous'

VEHICLE_PARAMETERS: tuple[ParameterSpec, ...] = (
    S('carbody_mass', 'kg', 'carbody mass m_c', bounds=(5.0e3, 2.0e5), why=BODY),
    S('carbody_pitch_inertia', 'kg*m^2', 'carbody pitch moment of inertia J_c',
      bounds=(1.0e4, 1.0e8), why=BODY),
    S('carbody_length', 'm', 'carbody (equivalent beam) length L', bounds=(5.0, 40.0),
      why=BODY),
    S('bogie_pivot_distance', 'm', 'distance between bogie pivots 2a_c', bounds=(2.0, 35.0),
      why=BODY),
    S('bending_frequency', 'Hz', 'first symmetric vertical bending frequency of the carbody '
      '(give this or EI)', optional=True, bounds=(3.0, 40.0),
      why='below, the body would bend at its suspension frequencies; above, it is rigid '
      'in the comfort band'),
    S('EI', 'N*m^2', 'carbody bending stiffness EI (give this or bending_frequency)',
      optional=True, bounds=(1.0e7, 1.0e12), why=BODY),
    S('bending_damping_ratio', '1', 'modal damping ratio zeta_mc of the bending mode',
      rule='ratio', bounds=(0.0, 0.2),
      why='structural damping of a carbody: measured 0.5-5 %'),
    S('modal_mass', 'kg', 'modal mass m_mc of the bending mode '
      '(default rho * integral of X_c^2)', optional=True, bounds=(1.0e3, 4.0e5), why=BODY),
    S('bogie_mass', 'kg', 'bogie (suspended) mass m_b', bounds=(5.0e2, 2.0e4), why=BOGIE),
    S('bogie_pitch_inertia', 'kg*m^2', 'bogie pitch moment of inertia J_b',
      bounds=(1.0e2, 5.0e4), why=BOGIE),
    S('bogie_wheelbase', 'm', 'bogie wheelbase 2a_b', bounds=(1.0, 5.0), why=BOGIE),
    S('traction_height_carbody', 'm', 'height h_c of the traction rod below the carbody '
      'neutral axis', bounds=(0.0, 3.0), why=BODY),
    S('traction_height_bogie', 'm', 'height h_b of the traction rod above the bogie centre '
      'of gravity', bounds=(0.0, 2.0), why=BOGIE),
    S('traction_stiffness', 'N/m', 'longitudinal traction stiffness 2k_xc, one bogie',
      bounds=(1.0e4, 1.0e9), why=SUSPENSION),
    S('traction_damping', 'N*s/m', 'longitudinal traction damping 2c_xc, one bogie',
      rule='non_negative', bounds=(0.0, 1.0e7), why=DAMPER),
    S('secondary_vertical_stiffness', 'N/m', 'secondary vertical stiffness 2k_zc, one bogie',
      bounds=(1.0e5, 1.0e8), why=SUSPENSION),
    S('secondary_vertical_damping', 'N*s/m', 'secondary vertical damping 2c_zc, one bogie',
      rule='non_negative', bounds=(0.0, 1.0e6), why=DAMPER),
    S('secondary_pitch_stiffness', 'N*m/rad', 'secondary pitch stiffness 2k_theta_c, '
      'one bogie', bounds=(1.0e3, 1.0e8), why=SUSPENSION),
    S('secondary_pitch_damping', 'N*m*s/rad', 'secondary pitch damping 2c_theta_c, one bogie',
      rule='non_negative', bounds=(0.0, 1.0e7), why=DAMPER),
    S('primary_vertical_stiffness', 'N/m', 'primary vertical stiffness 4k_zb, one bogie '
      '(both axles)', bounds=(1.0e5, 1.0e9), why=SUSPENSION),
    S('primary_vertical_damping', 'N*s/m', 'primary vertical damping 4c_zb, one bogie '
      '(both axles)', rule='non_negative', bounds=(0.0, 1.0e6), why=DAMPER),
)


SHARED_PARAMETERS: tuple[ParameterSpec, ...] = (
    S('weighting', '', 'constant set of the weightings W_b and W_d', kind='str',
      choices=WEIGHTINGS),
    S('vehicle_id', '', "this vehicle's name: in the diagnostics' hardware_id and a recorded "
      "bag's provenance ('': none)", kind='str'),
)
SAMPLE_RATE = S('sample_rate', 'Hz', 'IMU sample rate: simulated (a number), or expected by '
                'the estimator (a number, or auto: measured from the header stamps)',
                kind='rate')

RUN_PARAMETERS: tuple[ParameterSpec, ...] = (
    S('speed_kmh', 'km/h', 'running speed (0: standing, no track excitation)',
      rule='non_negative', bounds=(0.0, MAX_SPEED_KMH), why=SPEED_LIMIT_REASON),
    S('track_quality', '', 'ORE B176 track quality level', kind='str', choices=TRACK_QUALITIES),
    S('track_roughness_A', 'rad*m', 'track roughness coefficient A of the ORE B176 PSD '
      '(overrides track_quality)', optional=True, bounds=(1.0e-9, 1.0e-4),
      why='ORE B176 levels are 4.0e-7 (high) and 1.1e-6 (low)'),
    S('seed', '', 'seed of the track irregularity generator', kind='int', rule='non_negative'),
    S('duration', 's', 'simulated duration, 0 = unbounded', rule='non_negative'),
    S('publish_clock', '', 'publish /clock and run faster than real time', kind='bool',
      rule='any'),
    S('wait_for_subscribers', '', 'hold the first sample until every IMU topic has this '
      'many subscribers (0: start at once)', kind='int', rule='non_negative', optional=True),
    S('rate_factor', '1', 'simulated seconds per wall-clock second with publish_clock, '
      '0 = as fast as possible', rule='non_negative'),
    SAMPLE_RATE,
)

TRAIN = 'a passenger train: service rates 0.3-1.2 m/s^2'
ROUTE_PARAMETERS: tuple[ParameterSpec, ...] = (
    S('route', '', "the route the train runs ('': none, the constant-speed run at speed_kmh; "
      "'default': the package's 500-km line; or a GeoJSON LineString file)", kind='str'),
    S('route_reversed', '', 'run the route from its end to its beginning', kind='bool',
      rule='any'),
    S('route_start', 'm', 'route coordinate (m along the line from its first position) where '
      'the run departs (default: the beginning in the direction of travel)',
      rule='non_negative', optional=True),
    S('stops', 'm', 'stations, in route coordinates, where the train stops for dwell_time '
      "('': none; a list, or one comma-separated string)", kind='floats',
      rule='non_negative'),
    S('dwell_time', 's', 'time standing at each stop', rule='non_negative',
      bounds=(0.0, 3600.0), why='a station stop, at most an hour'),
    S('acceleration', 'm/s^2', 'starting acceleration, up to the cruise speed_kmh',
      bounds=(0.05, 1.5), why=TRAIN),
    S('deceleration', 'm/s^2', 'braking rate to a stop', bounds=(0.05, 1.5), why=TRAIN),
    S('rough_sections', 'm', 'sections START_M:END_M:FACTOR (route coordinates) where the '
      "roughness A is FACTOR times the track's ('': none; a list, or one comma-separated "
      'string)', kind='sections', rule='non_negative'),
    S('gnss_rate', 'Hz', 'GNSS fixes per second of data, on a route', bounds=(0.1, 50.0),
      why='GNSS receivers give 1-20 fixes a second'),
    S('gnss_noise', 'm', 'standard deviation of the GNSS error on east and north (twice it '
      'on up)', rule='non_negative', bounds=(0.0, 100.0),
      why='a GNSS fix is within a few metres, 100 m is a lost receiver'),
    S('gnss_correlation_time', 's', 'correlation time of the GNSS error (0: white from fix '
      'to fix)', rule='non_negative', bounds=(0.0, 3600.0),
      why='GNSS errors wander over seconds to an hour'),
)

ESTIMATOR_PARAMETERS: tuple[ParameterSpec, ...] = (
    S('imu_topics', '', 'sensor_msgs/Imu topics, one per carbody point', kind='str_list',
      rule='any'),
    S('point_names', '', 'name of each carbody point, in the order of imu_topics',
      kind='str_list', rule='any'),
    S('block_duration', 's', 'EN 12299 rms block length'),
    S('evaluation_blocks', '', 'blocks in one EN 12299 evaluation period', kind='int'),
    S('stale_timeout', 's', 'silence on a topic before its diagnostics go STALE'),
    S('identify_period', 's', 'seconds of data between identifications of the vehicle '
      '(0: none)', rule='non_negative'),
    S('identify_baseline', '', 'ros__parameters YAML of the nominal vehicle and track, the '
      "identification's start and its verdicts' reference ('': the package config)",
      kind='str'),
    S('mounting', 'deg', 'sensor-to-carbody rotation per point, in the order of imu_topics: '
      "'auto' (roll and pitch from the median specific force, yaw 0), 'auto yaw=DEG', or "
      "'ROLL,PITCH,YAW' (intrinsic Z-Y-X)", kind='str_list', rule='any'),
    S('units', '', "unit of the IMUs' linear_acceleration: auto (m/s^2 or g, read off the "
      'median specific force of the mounting window; neither: no value), m/s2 or g',
      kind='str', choices=UNITS),
    S('stamps', '', 'what times a sample: auto (the header stamp where the stamps advance, '
      "else the bag's log time; live, the receive time), header or log", kind='str',
      choices=STAMPS),
    S('running', '', 'which blocks count: auto (the speed rule where there is a speed or '
      'GNSS source, else standstills from the vibration, with a warning), speed (a speed '
      'source required) or all (every block)', kind='str', choices=RUNNING_MODES),
    S('min_speed_kmh', 'km/h', 'running threshold: a block counts when the speed is above '
      'it over the whole block', rule='non_negative', bounds=(0.0, 100.0),
      why='a running threshold above 100 km/h would exclude whole lines'),
    S('speed_topic', '', 'the speed source: auto (a twist topic, else odometry, by type), '
      'none, or a topic name', kind='str'),
    S('gnss_topic', '', 'the sensor_msgs/NavSatFix topic of the positions: auto (by type), '
      'none, or a topic name', kind='str'),
    S('speed_class_kmh', 'km/h', 'width of the speed classes N_MV is given per',
      bounds=(1.0, 100.0), why='classes of 1 to 100 km/h'),
    SAMPLE_RATE,
)

SPECS: dict[str, ParameterSpec] = {
    s.name: s for s in VEHICLE_PARAMETERS + SHARED_PARAMETERS + RUN_PARAMETERS
    + ROUTE_PARAMETERS + ESTIMATOR_PARAMETERS}
VEHICLE_NAMES = tuple(s.name for s in VEHICLE_PARAMETERS)
SECTIONS = {
    ALL_NODES: SHARED_PARAMETERS + (SAMPLE_RATE,),
    SIMULATOR_NODE: VEHICLE_PARAMETERS + RUN_PARAMETERS + ROUTE_PARAMETERS
    + SHARED_PARAMETERS,
    ESTIMATOR_NODE: ESTIMATOR_PARAMETERS + SHARED_PARAMETERS,
}


def replace_vehicle(vehicle: VehicleParameters, where: str, **changes: Any
                    ) -> VehicleParameters:
    """
    Return ``vehicle`` with ``changes`` applied and validated (errors name ``where``).

    Setting ``EI`` drops ``bending_frequency`` and vice versa (``VehicleParameters.replace``).
    """
    if 'EI' in changes and 'bending_frequency' in changes:
        raise ParameterError(
            f"{where}: parameters 'EI' and 'bending_frequency' both set: give one only")
    values = dataclasses.asdict(vehicle.replace(**changes))
    return vehicle_from_mapping({k: v for k, v in values.items() if v is not None}, where)


def vehicle_from_mapping(values: Mapping[str, Any], where: str) -> VehicleParameters:
    """Validate a name → value mapping of vehicle parameters (one-line ParameterError)."""
    unknown = sorted(set(values) - set(VEHICLE_NAMES))
    if unknown:
        raise ParameterError(f"{where}: unknown vehicle parameter '{unknown[0]}'")
    checked: dict[str, Any] = {}
    for spec in VEHICLE_PARAMETERS:
        if spec.name in values and values[spec.name] is not None:
            checked[spec.name] = spec.check(values[spec.name], where)
        elif not spec.optional:
            raise ParameterError(f"{where}: parameter '{spec.name}' is missing ({spec.unit})")
    has_f, has_ei = 'bending_frequency' in checked, 'EI' in checked
    if has_f == has_ei:
        raise ParameterError(
            f"{where}: give exactly one of 'bending_frequency' (Hz) and 'EI' (N*m^2)"
            + (', not both' if has_f else ''))
    _check_geometry(checked, where)
    vehicle = VehicleParameters(**checked)
    _check_bending(vehicle, where)
    return vehicle


def _check_bending(vehicle: VehicleParameters, where: str) -> None:
    """Hold the bending frequency that an EI (or a modal mass) gives to the same range."""
    from ..model.vehicle import bending_modal
    if vehicle.EI is None and vehicle.modal_mass is None:
        return
    frequency = bending_modal(vehicle).frequency
    spec = SPECS['bending_frequency']
    assert spec.bounds is not None
    if not spec.bounds[0] <= frequency <= spec.bounds[1]:
        given = ' and '.join(f"'{n}' = {getattr(vehicle, n):g}"
                             for n in ('EI', 'modal_mass') if getattr(vehicle, n) is not None)
        verb = 'gives' if ' and ' not in given else 'give'
        raise ParameterError(f'{where}: {given} {verb} a bending frequency of {frequency:.3g} Hz: '
                             f'outside {spec.range_text()} ({spec.why})')


def _check_geometry(v: Mapping[str, float], where: str) -> None:
    if not v['bogie_pivot_distance'] < v['carbody_length']:
        raise ParameterError(
            f"{where}: parameter 'bogie_pivot_distance' = {v['bogie_pivot_distance']:g} m: "
            f'bogie pivots must lie inside the carbody (carbody_length = '
            f"{v['carbody_length']:g} m)")
    if not v['bogie_wheelbase'] < v['bogie_pivot_distance']:
        raise ParameterError(
            f"{where}: parameter 'bogie_wheelbase' = {v['bogie_wheelbase']:g} m: must be "
            f"smaller than bogie_pivot_distance = {v['bogie_pivot_distance']:g} m")


@dataclass(frozen=True)
class Config:
    """
    A loaded configuration file: the vehicle, and each node's checked values.

    A node sees its own section over ``/**`` (``node``), exactly as ROS 2 resolves a
    parameters file; the command line asks the node whose job it does (``simulate``: the
    simulator, ``replay``: the estimator).
    """

    vehicle: VehicleParameters
    nodes: Mapping[str, Mapping[str, Any]]    # node name -> parameter name -> value
    path: Path
    seats: tuple[Seat, ...] = ()              # the estimator's (``check_seats``)

    def node(self, name: str) -> Mapping[str, Any]:
        return self.nodes[name]

    @property
    def settings(self) -> dict[str, Any]:
        """Every node's values in one mapping (the simulator's where both have a name)."""
        return {**self.nodes[ESTIMATOR_NODE], **self.nodes[SIMULATOR_NODE]}

    def __getitem__(self, name: str) -> Any:
        return self.settings[name]

    def get(self, name: str, default: Any = None) -> Any:
        return self.settings.get(name, default)


def default_config_path() -> Path:
    """Path of the package's own config file, in a source tree, a pip or a colcon install."""
    source_tree = Path(__file__).resolve().parents[2]     # ride_comfort_ros/config/ -> root
    candidates = [source_tree / 'config' / CONFIG_FILE_NAME,
                  Path(sys.prefix) / 'share' / PACKAGE_NAME / 'config' / CONFIG_FILE_NAME]
    try:  # a colcon/ament install: the share directory is found through the ament index
        from ament_index_python.packages import get_package_share_directory
        candidates.append(
            Path(get_package_share_directory(PACKAGE_NAME)) / 'config' / CONFIG_FILE_NAME)
    except Exception:  # noqa: BLE001 - ament is optional; absence only removes a candidate
        pass
    for path in candidates:
        if path.is_file():
            return path
    raise ParameterError(
        f'package config {CONFIG_FILE_NAME} not found (looked in '
        + ', '.join(str(p.parent) for p in candidates) + ')')


def read_document(path: Path) -> Any:
    """Parse a YAML parameters file (one-line ParameterError when it cannot be)."""
    try:
        return yaml.safe_load(path.read_text())
    except FileNotFoundError:
        raise ParameterError(f'config file {path}: not found') from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ParameterError(f'config file {path}: cannot be read ({exc})') from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, 'problem_mark', None)
        at = f' at line {mark.line + 1}' if mark is not None else ''
        raise ParameterError(f'config file {path}: not valid YAML{at}') from None


def load_config(path: str | Path | None = None) -> Config:
    """Load and validate a ``ros__parameters`` YAML file (default: the package's own)."""
    path = Path(path) if path is not None else default_config_path()
    document = read_document(path)
    raw = read_sections(document, f'config file {path}')
    where = f'config file {path}'
    nodes = {}
    for node in (SIMULATOR_NODE, ESTIMATOR_NODE):
        merged = node_view(raw, node)
        values = {}
        for spec in SECTIONS[node]:
            if spec.name in VEHICLE_NAMES:
                continue
            if spec.name in merged:
                values[spec.name] = spec.check(merged[spec.name], f'{where} ({node})')
            elif not spec.optional:
                raise ParameterError(f"{where}: parameter '{spec.name}' is missing "
                                     f"(section '{node}' or '/**')")
        nodes[node] = values
    vehicle = vehicle_from_mapping(
        {k: v for k, v in node_view(raw, SIMULATOR_NODE).items() if k in VEHICLE_NAMES}, where)
    if nodes[SIMULATOR_NODE]['sample_rate'] is None:
        raise ParameterError(f"{where} ({SIMULATOR_NODE}): parameter 'sample_rate' = auto: "
                             'the simulator needs a rate in Hz (auto is for the estimator)')
    estimator = nodes[ESTIMATOR_NODE]
    seats = check_seats(
        {k: v for k, v in node_view(raw, ESTIMATOR_NODE).items() if k.startswith(SEATS + '.')},
        f'{where} ({ESTIMATOR_NODE})')
    check_point_topics(estimator['imu_topics'], estimator['point_names'], where)
    check_mountings(estimator['mounting'], estimator['point_names'], where)
    return Config(vehicle=vehicle, nodes=nodes, path=path, seats=seats)


# A section key as rclpy matches it against a node's fully qualified name (rclpy's
# node.cpp, _populate_node_parameters_from_rcl_params): a leading '/' is added, then every
# '/*' becomes '(/\w+)', so '/*' is one name token and '/**' any number of them
# ('/**/comfort_estimator' matches it in any namespace, 'comfort_estimator' at the root
# only); the sections that match apply in the file's order, a later value over an earlier.
_TOKEN = re.compile(r'^(/(\w+|\*|\*\*))+$')


def section_matches(key: str, fully_qualified_name: str) -> bool:
    """Tell whether the section ``key`` applies to the node ``fully_qualified_name``."""
    name = key if key.startswith('/') else '/' + key
    return re.fullmatch(name.replace('/*', r'(/\w+)'), fully_qualified_name) is not None


def read_sections(document: Any, where: str) -> list[tuple[str, dict[str, Any]]]:
    """
    Return the (key, ``ros__parameters``) sections in file order, each checked (else one line).

    A key is a node name, ``/`` and namespaces before it, with ``*`` and ``**`` as ROS 2
    allows (``section_matches``); it must be able to name one of the package's nodes, and
    its parameters must be ones every node it can name has.
    """
    if not isinstance(document, dict):
        raise ParameterError(f'{where}: expected a mapping of node sections')
    sections = []
    for given, body in document.items():
        nodes = _named_nodes(given)
        if not nodes:
            raise ParameterError(
                f"{where}: unknown section '{given}' (expected a section for "
                f"{', '.join(NODES)} or all nodes, e.g. {', '.join(SECTIONS)}, "
                f'/**/{ESTIMATOR_NODE}, /train_1/{ESTIMATOR_NODE})')
        params = body.get('ros__parameters') if isinstance(body, dict) else None
        if not isinstance(params, dict):
            raise ParameterError(f"{where}: section '{given}' has no ros__parameters mapping")
        allowed = {s.name for s in SECTIONS[nodes[0] if len(nodes) == 1 else ALL_NODES]}
        params = _flat_seats(params, f"{where}: section '{given}'")
        for name in params:
            seats = nodes == (ESTIMATOR_NODE,) and name.startswith(SEATS + '.')
            if name not in allowed and not seats:
                raise ParameterError(
                    f"{where}: unknown parameter '{name}' in section '{given}'")
        sections.append((given, dict(params)))
    return sections


def _flat_seats(params: Mapping[str, Any], where: str) -> dict[str, Any]:
    """Return ``params`` with a ``seats`` mapping as ROS flattens it: ``seats.NAME.ROLE``."""
    out = {}
    for name, value in params.items():
        if name != SEATS:
            out[name] = value
            continue
        if not isinstance(value, dict):
            raise ParameterError(f"{where}: '{SEATS}' = {value!r}: must be a mapping "
                                 'NAME: {floor: TOPIC, seat: TOPIC, backrest: TOPIC}')
        for seat, roles in value.items():
            if not isinstance(roles, dict):
                raise ParameterError(f"{where}: seat '{seat}' = {roles!r}: must be a mapping "
                                     f"of {', '.join(ROLES)} topics")
            out.update((f'{SEATS}.{seat}.{role}', topic) for role, topic in roles.items())
    return out


def check_seats(flat: Mapping[str, Any], where: str) -> tuple[Seat, ...]:
    """
    Return the seats of the flat ``seats.NAME.ROLE`` -> topic parameters (one line if wrong).

    Each name a ROS name token, each of the three roles there once with a topic of its own
    (a non-empty string), no other key.
    """
    topics: dict[str, dict[str, str]] = {}
    for key, topic in flat.items():
        parts = key.split('.')
        if len(parts) != 3 or parts[0] != SEATS:
            raise ParameterError(f"{where}: parameter '{key}': expected "
                                 f"{SEATS}.NAME.{'|'.join(ROLES)}")
        _, name, role = parts
        if not SEAT_NAME.fullmatch(name):
            raise ParameterError(f'{where}: seat name {name!r}: must be a letter, then '
                                 'letters, digits or _')
        if role not in ROLES:
            raise ParameterError(f"{where}: seat '{name}': unknown key '{role}' (expected "
                                 f"{', '.join(ROLES)})")
        if not isinstance(topic, str) or not topic.strip() or ',' in topic:
            raise ParameterError(f"{where}: seat '{name}': {role} = {topic!r}: must be an Imu "
                                 'topic name')
        topics.setdefault(name, {})[role] = topic.strip()
    seats = []
    for name, given in topics.items():
        missing = [r for r in ROLES if r not in given]
        if missing:
            raise ParameterError(f"{where}: seat '{name}': no {missing[0]} topic (a seat needs "
                                 f"{', '.join(ROLES)})")
        twice = sorted({t for t in given.values() if list(given.values()).count(t) > 1})
        if twice:
            raise ParameterError(f"{where}: seat '{name}': topic {twice[0]} given for two of "
                                 'its sensors (floor, seat pan and backrest are three)')
        seats.append(Seat(name, **given))
    return tuple(seats)


def seat_parameters(seats: Iterable[Seat]) -> dict[str, str]:
    """Return the flat ``seats.NAME.ROLE`` -> topic parameters of ``seats`` (as ROS has them)."""
    return {f'{SEATS}.{seat.name}.{role}': seat.topic(role) for seat in seats for role in ROLES}


def parse_seat_options(items: Iterable[str], where: str = '--seat') -> tuple[Seat, ...]:
    """Return the seats of ``NAME=FLOOR,SEAT,BACKREST`` strings (one line if wrong)."""
    seats: list[Seat] = []
    for item in items:
        name, sep, raw = item.partition('=')
        topics = [t.strip() for t in raw.split(',')]
        if not sep or len(topics) != len(ROLES) or not all(topics):
            raise ParameterError(f'{where} {item!r}: expected NAME=FLOOR,SEAT,BACKREST '
                                 '(three Imu topics)')
        if any(s.name == name.strip() for s in seats):
            raise ParameterError(f"{where}: seat '{name.strip()}' given twice")
        seats += check_seats({f'{SEATS}.{name.strip()}.{r}': t for r, t in zip(ROLES, topics)},
                             f'{where} {item!r}')
    return tuple(seats)


def _named_nodes(key: Any) -> tuple[str, ...]:
    """Return the package's nodes a section key can name, any namespace ((): none)."""
    if not isinstance(key, str) or not _TOKEN.match(key if key.startswith('/') else '/' + key):
        return ()
    last = key.rsplit('/', 1)[-1]
    return NODES if last in ('*', '**') else (last,) if last in NODES else ()


def node_view(sections: Sequence[tuple[str, Mapping[str, Any]]], node: str,
              namespace: str = '/') -> dict[str, Any]:
    """
    Return what the node ``namespace``/``node`` sees of a parameters file, as rclpy does.

    Every section that matches its fully qualified name, in file order, a later value over
    an earlier. The one resolver for the command line (``load_config``) and the launch
    files (``launch_support.config_parameter``).
    """
    name = namespace.rstrip('/') + '/' + node
    values: dict[str, Any] = {}
    for key, params in sections:
        if section_matches(key, name):
            values.update(params)
    return values


def check_mountings(mountings: list[str], points: list[str], where: str) -> list:
    """One mounting per point (or one for all); each parsed (``mounting.parse_mounting``)."""
    from ..comfort.mounting import parse_mounting
    if len(mountings) not in (1, len(points)):
        raise ParameterError(f"{where}: 'mounting' has {len(mountings)} entries for "
                             f'{len(points)} points (give one, or one per point)')
    specs = [parse_mounting(m, f"{where}: parameter 'mounting'") for m in mountings]
    return specs * len(points) if len(specs) == 1 else specs


def check_point_topics(topics: list[str], points: list[str], where: str) -> None:
    """One point name per IMU topic, or a one-line ParameterError naming ``where``."""
    if len(topics) != len(points):
        raise ParameterError(
            f"{where}: 'imu_topics' and 'point_names' differ in length ('imu_topics' has "
            f"{len(topics)} entries, 'point_names' {len(points)})")
    for name, values in (('imu_topics', topics), ('point_names', points)):
        twice = sorted({v for v in values if values.count(v) > 1})
        if twice:      # merged silently, two sensors' samples would interleave
            raise ParameterError(f"{where}: '{name}' lists {twice[0]!r} twice")


def parse_assignments(items: Iterable[str], where: str = '--set') -> dict[str, list[str]]:
    """Split ``NAME=V1,V2,...`` strings into name → list of raw value strings."""
    out: dict[str, list[str]] = {}
    for item in items:
        name, sep, raw = item.partition('=')
        name = name.strip()
        if not sep or not name or not raw.strip():
            raise ParameterError(f'{where} {item!r}: expected NAME=VALUE[,VALUE...]')
        if name not in SPECS:
            raise ParameterError(f"{where} {item!r}: unknown parameter '{name}'")
        if name in out:
            raise ParameterError(f"{where}: parameter '{name}' given twice")
        out[name] = [v.strip() for v in raw.split(',')]
        if not all(out[name]):
            raise ParameterError(f'{where} {item!r}: empty value in the list')
    return out
