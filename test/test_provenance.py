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


"""Every bag the project writes says how it was made; replay shows it; --version."""

import dataclasses
import json
import shutil
import subprocess
import sys

from mcap.reader import make_reader
import pytest
from ride_comfort_ros.bags.reader import custom_data, open_bag
from ride_comfort_ros.bags.writer import BagWriter
from ride_comfort_ros.cli.main import main
from ride_comfort_ros.config.parameters import default_config_path, load_config
from ride_comfort_ros.interface.messages import float64_message
from ride_comfort_ros.interface.provenance import parse
from rosbags.rosbag2 import Reader
import yaml


@pytest.fixture(scope='module')
def run(tmp_path_factory):
    """Run a 40-s simulate and its replay --out; return both, the argv and the JSON."""
    tmp = tmp_path_factory.mktemp('prov')
    bag, out = tmp / 'sim', tmp / 'eval'
    argv = ['simulate', '--speed', '230', '--duration', '40', '--seed', '7', '--track',
            'high', '--out', str(bag)]
    assert main(argv) == 0
    done = subprocess.run([sys.executable, '-m', 'ride_comfort_ros.cli', 'replay', str(bag),
                           '--out', str(out), '--json'], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return bag, out, argv, json.loads(done.stdout)


def _records(mcap_path, name='ride_comfort'):
    with open(mcap_path, 'rb') as f:
        return [m.metadata for m in make_reader(f).iter_metadata() if m.name == name]


def test_simulated_bag_carries_its_making(run):
    bag, _, argv, replayed = run
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    made = parse(info['custom_data'])
    assert made['package'] == 'ride_comfort_ros' and made['kind'] == 'simulation'
    assert 'vehicle_id' not in made                 # the package config names no vehicle
    assert made['command'] == 'ride-comfort ' + ' '.join(argv)
    assert (made['speed_kmh'], made['seed'], made['track']) == ('230', '7', 'high')
    assert made['track_roughness_A'] == '4.032e-07' and made['weighting'] == 'en12299'
    assert made['sample_rate_hz'] == '500' and made['duration_s'] == '40'
    vehicle = {k: v for k, v in dataclasses.asdict(load_config().vehicle).items()
               if v is not None}
    assert made['vehicle'] == vehicle
    # the summary at close is what replay computes from the bag, value for value
    for key in ('n_mv_en12299', 'n_mv_gaussian', 'valid_blocks'):
        assert made['summary'][key] == replayed[key], key
    assert set(made['summary']['predicted']) == {'centre', 'front', 'rear'}
    # the same in the MCAP: the record at open (no summary yet) and at close (= the yaml)
    opened, closed = _records(bag / 'sim.mcap')
    assert 'summary' not in opened and opened['command'] == made['command']
    assert closed == info['custom_data']
    # rosbags (0.11) parses custom_data but does not expose it; it reads the bag and its
    # distribution, and the mcap library above read the records themselves
    with Reader(bag) as reader:
        assert reader.ros_distro == 'jazzy' and reader.message_count == info['message_count']


def test_the_vehicle_id_of_the_config_is_in_the_bag(tmp_path):
    # issue 20, 1: vehicle_id (a /** parameter) names the vehicle in the provenance; the
    # package config has none, so its bags carry no such key (test above: not in `made`)
    config = tmp_path / 'veh.yaml'
    text = default_config_path().read_text()
    assert "    vehicle_id: ''" in text
    config.write_text(text.replace("    vehicle_id: ''", '    vehicle_id: ICE-4711'))
    bag = tmp_path / 'sim'
    assert main(['simulate', '--speed', '230', '--duration', '2', '--config', str(config),
                 '--out', str(bag)]) == 0
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert parse(info['custom_data'])['vehicle_id'] == 'ICE-4711'


def test_replay_shows_it_and_its_comfort_bag_carries_its_own(run):
    bag, out, argv, replayed = run
    assert replayed['provenance']['command'] == 'ride-comfort ' + ' '.join(argv)
    assert replayed['provenance']['vehicle']['carbody_mass'] == 34000.0
    info = yaml.safe_load((out / 'comfort_bag' / 'metadata.yaml').read_text())[
        'rosbag2_bagfile_information']
    made = parse(info['custom_data'])
    assert made['kind'] == 'evaluation' and made['source_bag'] == str(bag)
    assert made['summary']['n_mv_en12299'] == replayed['n_mv_en12299']
    done = subprocess.run([sys.executable, '-m', 'ride_comfort_ros.cli', 'replay', str(bag)],
                          capture_output=True, text=True)
    assert f"  made by ride_comfort_ros {made['version']}: ride-comfort simulate " in done.stdout
    assert '(speed_kmh 230, seed 7, track high, weighting en12299)' in done.stdout


def test_a_bag_cut_before_its_close_still_says_how_it_was_made(tmp_path):
    # kill -9: no metadata.yaml, no summary; the record written at open is read instead
    w = BagWriter(tmp_path / 'b', custom_data={'package': 'ride_comfort_ros', 'seed': '3'})
    w.add_topic('/x', 'std_msgs/msg/Float64')
    for i in range(10):
        w.write('/x', 10 ** 9 + i, float64_message(float(i)))
    w._mcap.flush()
    shutil.copytree(tmp_path / 'b.partial', tmp_path / 'left')    # what a kill leaves
    w.close()
    assert not (tmp_path / 'left' / 'metadata.yaml').exists()
    assert custom_data(open_bag(tmp_path / 'left')) == {'package': 'ride_comfort_ros',
                                                        'seed': '3'}
    assert custom_data(open_bag(tmp_path / 'b'))['seed'] == '3'


def test_a_bag_from_elsewhere_has_none(tmp_path):
    with BagWriter(tmp_path / 'b') as w:
        w.add_topic('/x', 'std_msgs/msg/Float64')
        w.write('/x', 1, float64_message(1.0))
    assert custom_data(open_bag(tmp_path / 'b')) == {}


def test_version():
    done = subprocess.run([sys.executable, '-m', 'ride_comfort_ros.cli', '--version'],
                          capture_output=True, text=True)
    assert done.returncode == 0 and done.stdout.startswith('ride-comfort ')
    version = done.stdout.split()[1]
    assert version[0].isdigit() or version == 'unknown'
