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
The options more than one command takes: each declared here once, with its help and default.

A command module calls these in the order its ``--help`` lists them. Where a command words an
option its own way (``record --config``, ``play BAG``), it passes the help text in.
"""

from __future__ import annotations

import argparse

from ..bags.mcap_writer import COMPRESSIONS
from ..bags.writer import DEFAULT_COMPRESSION
from ..interface.topics import SPEED_TOPIC
from ..model.track import TRACK_QUALITIES

Parser = argparse.ArgumentParser

BAG_HELP = 'rosbag2 directory, or a .mcap, .db3 or .bag file (optionally .zstd)'
CONFIG_HELP = "ros__parameters YAML (default: the package's config/ride_comfort.yaml)"


def force(p: Parser) -> None:
    p.add_argument('--force', action='store_true', help='replace an existing output '
                   '(default: refuse to overwrite)')


def config(p: Parser, text: str = CONFIG_HELP) -> None:
    p.add_argument('--config', metavar='FILE', help=text)


def config_and_weighting(p: Parser) -> None:
    """Add ``--config`` and ``--weighting``, the two inputs of nearly every command."""
    config(p)
    p.add_argument('--weighting', choices=('en12299', 'iso2631'),
                   help='W_b constant set (default from the config: en12299)')


def bag(p: Parser, text: str = BAG_HELP) -> None:
    p.add_argument('bag', metavar='BAG', help=text)


def estimator_inputs(p: Parser) -> None:
    """Add the estimator's inputs; ``estimator_inputs.settings`` reads them."""
    p.add_argument('--topics', metavar='T1,T2,...', help='sensor_msgs/Imu topics '
                   '(default from config: the three carbody IMUs)')
    p.add_argument('--points', metavar='P1,P2,...', help='point name of each topic')
    p.add_argument('--sample-rate', metavar='HZ|auto',
                   help='IMU sample rate in Hz, or auto: measured from the header stamps '
                   '(default from config: auto)')
    p.add_argument('--mounting', metavar='SPEC[;SPEC...]',
                   help='sensor-to-carbody rotation, one for all points or one per '
                   "point: auto (roll, pitch from the median specific force), 'auto "
                   "yaw=DEG', or ROLL,PITCH,YAW in degrees (default from config: auto)")
    p.add_argument('--units', metavar='auto|m/s2|g', help="unit of the IMUs' "
                   'linear_acceleration: auto (m/s2 or g, from the median specific '
                   'force; neither: no value), m/s2 or g (default from config: auto)')
    p.add_argument('--stamps', metavar='auto|header|log', help='what times a sample: '
                   "auto (header stamps where they advance, else the bag's log time), "
                   'header or log (default from config: auto)')
    p.add_argument('--running', metavar='auto|speed|all', help='which blocks count: auto '
                   '(the speed rule where the bag has a speed or GNSS topic, else '
                   'standstills from the vibration, with a warning), speed (a speed source '
                   'required) or all (every block, stops too) (default from config: auto)')
    p.add_argument('--min-speed', metavar='KMH', help='running threshold in km/h: a block '
                   'counts when the speed is above it over the whole block (default from '
                   'config: 10)')
    p.add_argument('--speed-topic', metavar='auto|none|TOPIC', help='the speed source: auto '
                   '(a TwistStamped / TwistWithCovarianceStamped topic, else Odometry, by '
                   'type), none, or a topic (default from config: auto)')
    p.add_argument('--gnss-topic', metavar='auto|none|TOPIC', help='the NavSatFix topic of '
                   'the positions (and the speed where there is no other): auto, none or a '
                   'topic (default from config: auto)')
    p.add_argument('--seat', action='append', metavar='NAME=FLOOR,SEAT,BACKREST',
                   help="a seat's three Imu topics (floor, seat pan, backrest) for its "
                   "EN 12299 N_VA; repeatable; replaces the config's seats (default: the "
                   "config's, none)")


def evaluation(p: Parser, force_option: bool = True) -> None:
    """Add what a command evaluating bags ends with: estimator inputs, --force, config."""
    estimator_inputs(p)
    if force_option:
        force(p)
    config_and_weighting(p)


def json_output(p: Parser, text: str = 'print one JSON object') -> None:
    p.add_argument('--json', action='store_true', help=text)


def out_bag(p: Parser) -> None:
    p.add_argument('--out', required=True, metavar='BAG', help='bag directory to create '
                   '(its parent must exist)')


def out_directory(p: Parser, required: bool, contents: str = '') -> None:
    """Add ``--out DIR``; ``contents`` says what the directory will hold."""
    p.add_argument('--out', required=required, metavar='DIR',
                   help='directory to create (its parent must exist)'
                   + (f' with {contents}' if contents else ''))


def compression(p: Parser, sizes: str = '') -> None:
    """Add ``--compression``; ``sizes`` (': ...') tells what the choice costs on disk."""
    p.add_argument('--compression', choices=COMPRESSIONS, default=DEFAULT_COMPRESSION,
                   help=f'MCAP chunk compression (default {DEFAULT_COMPRESSION}{sizes})')


def speed(p: Parser, text: str = 'speed in km/h') -> None:
    p.add_argument('--speed', required=True, metavar='KMH', help=text)


def bag_speed(p: Parser, use: str = '') -> None:
    """Add the optional ``--speed`` of a recorded run; ``use`` says what it is for."""
    p.add_argument('--speed', metavar='KMH', help=f"the run's speed in km/h{use} (default: "
                   f"the bag's {SPEED_TOPIC}, else its metadata)")


def duration(p: Parser) -> None:
    p.add_argument('--duration', required=True, type=float, metavar='S',
                   help='simulated duration in seconds')


def seed(p: Parser) -> None:
    p.add_argument('--seed', type=int, metavar='N', help='track seed (default from config)')


def vehicle_and_track(p: Parser, lists: bool = False) -> None:
    """Add ``--set`` and ``--track``; ``lists``: a ``--set`` value may be a list (a grid)."""
    p.add_argument('--set', action='append', default=[], metavar='NAME=VALUE',
                   help='override a vehicle parameter (or track_roughness_A); '
                   + ('VALUE may be a comma-separated list; ' if lists else '')
                   + 'repeatable')
    p.add_argument('--track', choices=TRACK_QUALITIES, help='ORE B176 track quality level')


def route(p: Parser) -> None:
    """Add the route options; ``ride_inputs.route_settings`` reads them (over the config)."""
    p.add_argument('--route', metavar='default|FILE', help="run a route: 'default' (the "
                   "package's 500-km line) or a GeoJSON LineString file (lon, lat in degrees; "
                   '--speed is then the cruise speed; default from config: none)')
    p.add_argument('--reverse', action='store_true', default=None,
                   help='run the route from its end to its beginning')
    p.add_argument('--route-start', type=float, metavar='M', help='where the run departs, in '
                   'm along the route from its first position (default: its beginning in '
                   'the direction of travel)')
    p.add_argument('--stops', metavar='M1,M2,...', help='stations in m along the route '
                   'where the train stops (default from config: none)')
    p.add_argument('--dwell', type=float, metavar='S', help='seconds standing at each stop '
                   '(default from config: 120)')
    p.add_argument('--acceleration', type=float, metavar='M/S2', help='starting acceleration '
                   'in m/s^2 (default from config: 0.5)')
    p.add_argument('--deceleration', type=float, metavar='M/S2', help='braking rate to a '
                   'stop in m/s^2 (default from config: 0.7)')
    p.add_argument('--rough-section', action='append', metavar='START_M:END_M:FACTOR',
                   help='track whose roughness A is FACTOR times the rest from START_M to '
                   'END_M (m along the route; without a route, m from the start); '
                   'repeatable (default from config: none)')
    p.add_argument('--gnss-rate', type=float, metavar='HZ', help='GNSS fixes per second on a '
                   'route (default from config: 5)')
    p.add_argument('--gnss-noise', type=float, metavar='M', help='GNSS error, standard '
                   'deviation on east and north in m, twice it on up (default from config: '
                   '1.5)')
    p.add_argument('--gnss-correlation', type=float, metavar='S', help='correlation time of '
                   'the GNSS error in s, 0: white (default from config: 0)')
