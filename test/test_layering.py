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
Dependencies point one way: the rooms of the package are layered, and no import runs back up.

The order, lowest first, is the one the subpackages' docstrings state. A module may import its
own room and any room below it; the science (comfort, model, condition) and the bags import
no ROS, and only the nodes import rclpy (the CLI reaches ROS through them).
"""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / 'ride_comfort_ros'
BASE = ('errors', 'interrupts', 'outputs')
# lowest first: each room may import the rooms before it in this list, and itself
ORDER = ('base', 'comfort', 'ride', 'model', 'condition', 'interface', 'config', 'pipeline',
         'reports', 'fleet', 'nodes', 'cli')
BAGS = 'bags'           # file formats and codecs: above the base only, beside the science
ROOMS = ORDER[1:] + (BAGS,)
ROS = {'rclpy', 'rosidl_runtime_py', 'launch', 'launch_ros', 'sensor_msgs', 'std_msgs',
       'diagnostic_msgs', 'geometry_msgs', 'rosgraph_msgs'}


def room_of(module: str) -> str:
    """Give the room of a dotted module name inside the package (``base`` for the root)."""
    parts = module.split('.')
    return 'base' if len(parts) < 2 or parts[1] in BASE else parts[1]


def allowed(room: str) -> set[str]:
    """Give the rooms a room may import."""
    if room == BAGS:
        return {'base', BAGS}
    below = set(ORDER[:ORDER.index(room) + 1])
    # everything from the interface up may read the bags
    return below | ({BAGS} if ORDER.index(room) >= ORDER.index('interface') else set())


def modules():
    """Give every module of the package with its dotted name."""
    for path in sorted(PACKAGE.rglob('*.py')):
        rel = path.relative_to(PACKAGE.parent).with_suffix('')
        parts = list(rel.parts)
        is_package = parts[-1] == '__init__'
        if is_package:
            parts = parts[:-1]
        yield '.'.join(parts), path, is_package


def imports(module: str, path: Path, is_package: bool):
    """Give the dotted package modules and the top-level outside packages a module imports."""
    inside, outside = set(), set()
    package = module if is_package else module.rsplit('.', 1)[0]
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split('.')[:len(package.split('.')) - node.level + 1]
                target = '.'.join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ''
            if target.split('.')[0] == 'ride_comfort_ros':
                # 'from .. import interrupts' names modules: take each name as one
                inside.update(f'{target}.{a.name}' for a in node.names)
            else:
                outside.add(target.split('.')[0])
        elif isinstance(node, ast.Import):
            for alias in node.names:
                top = alias.name.split('.')[0]
                (inside if top == 'ride_comfort_ros' else outside).add(
                    alias.name if top == 'ride_comfort_ros' else top)
    return inside, outside


MODULES = list(modules())


def test_every_room_is_in_the_order():
    rooms = {room_of(name) for name, _, _ in MODULES}
    assert rooms - {'base'} == set(ROOMS), rooms ^ set(ROOMS)
    assert {name.split('.')[1] for name, _, _ in MODULES if room_of(name) == 'base'
            and name != 'ride_comfort_ros'} == set(BASE)


@pytest.mark.parametrize('module,path,is_package', MODULES, ids=[m[0] for m in MODULES])
def test_a_module_imports_only_its_room_and_the_rooms_below(module, path, is_package):
    if module == 'ride_comfort_ros':
        return
    room = room_of(module)
    inside, outside = imports(module, path, is_package)
    wrong = {target for target in inside if room_of(target) not in allowed(room)}
    assert not wrong, f'{module} ({room}) imports {sorted(wrong)} from above it'
    if room != 'nodes':
        # launch_support reads the launch API lazily, for the launch files only
        ros = outside & ROS - ({'launch', 'launch_ros'} if module.endswith('launch_support')
                               else set())
        assert not ros, f'{module} imports ROS: {sorted(ros)}'


def test_the_layering_check_sees_an_import_from_above(tmp_path):
    # the check itself must catch a science module reaching up: a copy of the estimator that
    # imports the bag reader is refused
    fake = tmp_path / 'estimator.py'
    fake.write_text('from ..bags.reader import open_bag\nfrom .. import interrupts\n')
    inside, _ = imports('ride_comfort_ros.comfort.estimator', fake, False)
    assert inside == {'ride_comfort_ros.bags.reader.open_bag', 'ride_comfort_ros.interrupts'}
    assert {room_of(t) for t in inside} - allowed('comfort') == {BAGS}
