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

"""The parameter contract: the YAML truth holds Table 2; bad values are one-line errors."""

import math
from pathlib import Path
import re

import numpy as np
import pytest
from ride_comfort_ros.config.parameters import (default_config_path, ESTIMATOR_NODE, load_config,
                                                replace_vehicle, SIMULATOR_NODE, SPECS,
                                                VEHICLE_PARAMETERS)
from ride_comfort_ros.errors import ModelError, ParameterError
from ride_comfort_ros.model.prediction import predict
from ride_comfort_ros.model.state_space import DiscreteVehicle, minimum_sample_rate
from ride_comfort_ros.model.track import KMH, ROUGHNESS_A
from ride_comfort_ros.model.vehicle import VehicleModel
import yaml

TABLE2 = {  # the paper's Table 2 in the contract's names (per-bogie conventions)
    'carbody_mass': 34.0e3, 'carbody_pitch_inertia': 1.96e6, 'bogie_mass': 3.20e3,
    'bogie_pitch_inertia': 2.05e3, 'carbody_length': 26.4, 'bogie_pivot_distance': 19.0,
    'bogie_wheelbase': 2.56, 'traction_height_carbody': 1.30, 'traction_height_bogie': 0.20,
    'secondary_vertical_stiffness': 1.20e6, 'traction_stiffness': 4.00e6,
    'secondary_pitch_stiffness': 256e3, 'secondary_vertical_damping': 34.3e3,
    'traction_damping': 50.0e3, 'secondary_pitch_damping': 2.00e3,
    'primary_vertical_stiffness': 4.40e6, 'primary_vertical_damping': 52.2e3,
    'bending_frequency': 8.0}


def test_package_config_holds_table2(vehicle):
    for name, value in TABLE2.items():
        assert getattr(vehicle, name) == value, name
    # zeta_mc from c_mc = 53.1 kN s/m, k_mc = 89.0 MN/m, m_mc = 35.2 t (Table 2)
    assert vehicle.bending_damping_ratio == pytest.approx(
        53.1e3 / (2 * math.sqrt(89.0e6 * 35.2e3)), abs=5e-5)
    assert vehicle.EI is None and vehicle.modal_mass is None


def _write(tmp_path: Path, mutate) -> Path:
    document = yaml.safe_load(default_config_path().read_text())
    mutate(document[SIMULATOR_NODE]['ros__parameters'], document)
    path = tmp_path / 'c.yaml'
    path.write_text(yaml.safe_dump(document))
    return path


@pytest.mark.parametrize('name,value,message', [
    ('carbody_mass', -1.0, "'carbody_mass' = -1: must be positive"),
    ('bogie_mass', float('nan'), "'bogie_mass' = nan: must be finite"),
    ('traction_damping', -5.0, "'traction_damping' = -5: must be non-negative"),
    ('secondary_vertical_stiffness', 'stiff', "'secondary_vertical_stiffness' = 'stiff': "
     'must be a number'),
    ('bending_damping_ratio', 1.5, "'bending_damping_ratio' = 1.5: must be in [0, 1)"),
    ('bogie_pivot_distance', 30.0, 'bogie pivots must lie inside the carbody'),
    ('bogie_wheelbase', 19.5, "'bogie_wheelbase' = 19.5: outside 1 to 5 m (a railway bogie)"),
    ('carbody_mass', True, "'carbody_mass' = true: must be a number"),    # was taken as 1 kg
    ('carbody_mass', 1e300, "'carbody_mass' = 1e+300: outside 5000 to 200000 kg"),
    ('bending_damping_ratio', 0.5, "'bending_damping_ratio' = 0.5: outside 0 to 0.2 (structural"),
    ('EI', 3.16e9, "give exactly one of 'bending_frequency'"),
    ('wheel_radius', 0.46, "unknown parameter 'wheel_radius' in section 'track_vehicle_sim'"),
])
def test_bad_value_names_key_and_rule(tmp_path, name, value, message):
    path = _write(tmp_path, lambda p, d: p.__setitem__(name, value))
    with pytest.raises(ParameterError) as info:
        load_config(path)
    text = str(info.value)
    assert message in text and str(path) in text and '\n' not in text


def test_documented_tables_state_the_contract_ranges():
    # one truth: the documented range column (docs/configuration.md, where the README's
    # parameter tables moved) is the contract's bounds, row by row
    page = (Path(__file__).resolve().parents[1] / 'docs' / 'configuration.md').read_text()
    rows = re.findall(r'^\| `(\w+)` \| [^|]* \| [^|]* \| ([^|]*) \|', page, re.M)
    cells = {name: cell.strip() for name, cell in rows}
    bounded = [s for s in SPECS.values() if s.bounds]
    assert len(bounded) >= 22
    for spec in bounded:
        assert cells[spec.name] == f'{spec.bounds[0]:g} – {spec.bounds[1]:g}', spec.name


def test_wheelbase_inside_the_pivots(tmp_path):
    def mutate(p, d):
        p.update(bogie_pivot_distance=4.0, bogie_wheelbase=4.5)
    with pytest.raises(ParameterError, match="'bogie_wheelbase' = 4.5 m: must be smaller than"):
        load_config(_write(tmp_path, mutate))


def _corners_and_samples():
    """Each bounded vehicle parameter at each bound, then 300 seeded log-uniform vehicles."""
    specs = [s for s in VEHICLE_PARAMETERS if s.name not in ('EI', 'modal_mass')]
    cases = [{s.name: b} for s in specs for b in s.bounds]
    rng = np.random.default_rng(1)
    for _ in range(300):
        cases.append({s.name: float(np.exp(rng.uniform(*np.log(s.bounds))) if s.bounds[0] > 0
                                    else rng.uniform(*s.bounds)) for s in specs})
    return cases


def test_every_vehicle_within_the_bounds_is_finite(vehicle):
    # The bounds promise: inside them the model is a vehicle. Every corner (one parameter
    # at a bound) and 300 random vehicles inside the box predict finite, positive N_MV at
    # 1, 100 and 500 km/h and discretise stably at their own minimum rate. Measured: 218
    # of the 342 pass the geometry/bending rules, none fails; the highest rate asked is
    # 3.7e5 Hz (primary 1e9 N/m on a 500 kg bogie).
    built = 0
    for case in _corners_and_samples():
        try:
            params = replace_vehicle(vehicle, 'sweep', **case)
        except ParameterError:
            continue                # geometry or bending-frequency rule: refused, not computed
        model = VehicleModel(params)
        n_mv = predict(model, np.array([1.0, 100.0, 500.0]) * KMH, ROUGHNESS_A['low']).n_mv
        assert np.all(np.isfinite(n_mv)) and np.all(n_mv > 0), case
        discrete = DiscreteVehicle(model, minimum_sample_rate(model))
        assert np.max(np.abs(discrete.poles)) < 1.0, case
        built += 1
    assert built >= 200          # the sweep must actually reach the model


@pytest.mark.parametrize('mass', [1e300, 1e-30])
def test_a_vehicle_beyond_the_bounds_is_a_model_error_not_a_number(vehicle, mass):
    """Past the contract (a library caller): one ModelError naming the cause, never NaN."""
    params = vehicle.replace(carbody_mass=mass)      # the dataclass checks nothing
    with pytest.raises(ModelError, match='overflow the model'):
        predict(VehicleModel(params), 70.0, ROUGHNESS_A['low'])
    with pytest.raises(ModelError):
        model = VehicleModel(params)
        DiscreteVehicle(model, 2000.0)


@pytest.mark.parametrize('name', [s.name for s in VEHICLE_PARAMETERS if not s.optional]
                         + ['bending_frequency'])
def test_missing_required_key(tmp_path, name):
    # bending_frequency is optional only when EI replaces it
    path = _write(tmp_path, lambda p, d: p.pop(name))
    with pytest.raises(ParameterError, match=f"'{name}'"):
        load_config(path)


def test_ei_instead_of_frequency(tmp_path):
    def swap(p, d):
        p.pop('bending_frequency')
        p['EI'] = 3.16e9
    vehicle = load_config(_write(tmp_path, swap)).vehicle
    assert vehicle.EI == 3.16e9 and vehicle.bending_frequency is None


def test_estimator_lists_must_match(tmp_path):
    path = _write(tmp_path, lambda p, d: d[ESTIMATOR_NODE]['ros__parameters'].__setitem__(
        'point_names', ['centre']))
    with pytest.raises(ParameterError, match="'imu_topics' and 'point_names'"):
        load_config(path)


def test_unreadable_files(tmp_path):
    with pytest.raises(ParameterError, match='not found'):
        load_config(tmp_path / 'missing.yaml')
    bad = tmp_path / 'bad.yaml'
    bad.write_text('track_vehicle_sim: [unclosed\n')
    with pytest.raises(ParameterError, match='not valid YAML at line'):
        load_config(bad)


def test_override_replaces_the_alternative(vehicle):
    stiff = vehicle.replace(EI=6.0e9)
    assert stiff.bending_frequency is None and stiff.EI == 6.0e9
    with pytest.raises(ParameterError, match='both set'):
        vehicle.replace(EI=6.0e9, bending_frequency=9.0)


def test_cli_and_launch_resolve_a_file_alike(tmp_path):
    # the case: sample_rate only in the estimator's section (written '/name', as
    # ROS 2 allows), a shared value in '/**' overridden by one node's own section. The
    # command line (load_config) and the launch helper read the same values for each node.
    from ride_comfort_ros.config.launch_support import config_parameter

    def mutate(p, d):
        d['/comfort_estimator'] = d.pop(ESTIMATOR_NODE)
        d['/comfort_estimator']['ros__parameters']['sample_rate'] = 250.0
        d['/**']['ros__parameters']['weighting'] = 'iso2631'
        p['weighting'] = 'en12299'
    path = _write(tmp_path, mutate)
    config = load_config(path)
    assert config.node(ESTIMATOR_NODE)['sample_rate'] == 250.0
    assert config.node(SIMULATOR_NODE)['sample_rate'] == 500.0
    assert config.node(ESTIMATOR_NODE)['weighting'] == 'iso2631'
    assert config.node(SIMULATOR_NODE)['weighting'] == 'en12299'
    for node in (SIMULATOR_NODE, ESTIMATOR_NODE):
        for name, value in config.node(node).items():
            launch_value = config_parameter(str(path), node, name)
            if SPECS[name].kind == 'rate' and launch_value == 'auto':
                launch_value = None
            if SPECS[name].kind in ('floats', 'sections'):   # the text the node checks
                launch_value = SPECS[name].check(launch_value, 'launch')
            assert launch_value == value, (node, name)


def test_launch_helper_reads_a_partial_file_over_the_package_one(tmp_path):
    # a node takes a partial file over its package defaults; so does the launch helper
    from ride_comfort_ros.config.launch_support import config_parameter
    path = tmp_path / 'partial.yaml'
    path.write_text('track_vehicle_sim:\n  ros__parameters:\n    publish_clock: true\n')
    assert config_parameter(str(path), SIMULATOR_NODE, 'publish_clock') is True
    assert config_parameter(str(path), ESTIMATOR_NODE, 'point_names') == [
        'centre', 'front', 'rear']
    path.write_text('track_vehicle_sim:\n  ros__parameters:\n    wheel_radius: 0.46\n')
    with pytest.raises(ParameterError, match="unknown parameter 'wheel_radius'"):
        config_parameter(str(path), SIMULATOR_NODE, 'publish_clock')


@pytest.mark.parametrize('key,matched', [
    # the node's fully qualified names: root, one namespace, two, and the other node
    ('comfort_estimator', (True, False, False, False)),          # no '/': at the root
    ('/comfort_estimator', (True, False, False, False)),
    ('/**/comfort_estimator', (True, True, True, False)),        # any namespace
    ('/*/comfort_estimator', (False, True, False, False)),       # exactly one
    ('/veh1/comfort_estimator', (False, True, False, False)),
    ('veh1/comfort_estimator', (False, True, False, False)),
    ('/**', (True, True, True, True)),
    ('/veh1/*', (False, True, False, True)),
])
def test_sections_match_node_names_as_rclpy_does(key, matched):
    # rclpy's node.cpp: a leading '/' added, '/*' -> '(/\w+)' ('/**' -> '(/\w+)*'), the
    # whole fully qualified name matched
    from ride_comfort_ros.config.parameters import section_matches
    names = ('/comfort_estimator', '/veh1/comfort_estimator', '/a/b/comfort_estimator',
             '/veh1/track_vehicle_sim')
    assert tuple(section_matches(key, n) for n in names) == matched


def test_a_wildcard_section_applies_in_file_order_to_cli_and_launch(tmp_path, cli):
    # issue 20: '/**/comfort_estimator' was refused everywhere; a section for one namespace
    # reaches only that vehicle, and a later matching section wins over an earlier one
    from ride_comfort_ros.config.launch_support import config_parameter
    path = tmp_path / 'vehicles.yaml'
    path.write_text(default_config_path().read_text() + (
        '/**/comfort_estimator:\n  ros__parameters:\n    stale_timeout: 7.0\n'
        '/veh1/comfort_estimator:\n  ros__parameters:\n    stale_timeout: 9.0\n'))
    assert load_config(path).node(ESTIMATOR_NODE)['stale_timeout'] == 7.0      # root
    assert config_parameter(str(path), ESTIMATOR_NODE, 'stale_timeout') == 7.0
    assert config_parameter(str(path), ESTIMATOR_NODE, 'stale_timeout', '/veh1') == 9.0
    assert config_parameter(str(path), ESTIMATOR_NODE, 'stale_timeout', '/veh2') == 7.0
    path.write_text(default_config_path().read_text()
                    + '/**/comfort_estimator:\n  ros__parameters:\n    speed_kmh: 3.0\n')
    code, _, err = cli(['predict', '--speed', '200', '--config', path])
    assert code == 2 and "unknown parameter 'speed_kmh' in section '/**/comfort_estimator'" \
        in err
    path.write_text('/veh1/other_node:\n  ros__parameters:\n    a: 1\n')
    code, _, err = cli(['predict', '--speed', '200', '--config', path])
    assert code == 2 and "unknown section '/veh1/other_node'" in err
