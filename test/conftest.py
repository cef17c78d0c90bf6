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
Shared test setup: the paper's vehicle and track, and loopback-only DDS.

Every test that starts DDS (test_nodes.py, test_launch.py) runs after this module, so the
environment below is in place before rclpy or a launched process starts: discovery stays
on localhost, interface lo, no multicast, peer 127.0.0.1.
"""

import os
import subprocess
import sys

from loopback_dds import use_loopback_dds
import pytest
from ride_comfort_ros.config.parameters import load_config
from ride_comfort_ros.model.track import ROUGHNESS_A
from ride_comfort_ros.model.vehicle import VehicleModel

use_loopback_dds()


@pytest.hookimpl(hookwrapper=True)
def pytest_pycollect_makemodule(module_path, parent):
    """
    Let a module-level skip skip its module, also where launch_testing is installed.

    launch_testing's hook imports every test module to look for a launch test; a module's
    ``pytest.skip(allow_module_level=True)`` (ament_copyright absent, no rosbag2) escaped
    that import and ended the collection of the whole session: "no tests collected". The
    module is collected as a plain one instead, whose import reports the skip.
    """
    outcome = yield
    try:
        outcome.get_result()
    except pytest.skip.Exception:
        outcome.force_result(pytest.Module.from_parent(parent, path=module_path))


@pytest.fixture
def cli(capsys):
    """
    Run ``ride-comfort ARGV`` in this process; return (exit status, stdout, stderr).

    In-process saves an interpreter start per case (~1.6 s). Anything that escapes main()
    other than argparse's exit would be a traceback in a shell, and fails the test here.
    """
    from ride_comfort_ros.cli.main import main

    def run(argv):
        capsys.readouterr()
        try:
            code = main([str(a) for a in argv])
        except SystemExit as exc:           # argparse: --help, usage errors
            code = exc.code
        out, err = capsys.readouterr()
        return code, out, err
    return run


@pytest.fixture
def busy_cores():
    """Keep every core busy with a spinning process for the test's duration."""
    # what CI's machine does to timing (two suites side by side on two cores, a reader
    # descheduled): a test that depends on it must pass under that load, not beside it
    spinners = [subprocess.Popen([sys.executable, '-c', 'while True: pass'])
                for _ in range(os.cpu_count() or 2)]
    yield
    for spinner in spinners:
        spinner.kill()
        spinner.wait()


@pytest.fixture(scope='session')
def config():
    return load_config()


@pytest.fixture(scope='session')
def vehicle(config):
    return config.vehicle


@pytest.fixture(scope='session')
def model(vehicle):
    return VehicleModel(vehicle)


@pytest.fixture(scope='session')
def low_track():
    """Section 7 uses the low-level track (docs/model.md)."""
    return ROUGHNESS_A['low']
