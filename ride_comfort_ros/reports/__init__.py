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
Figures and the HTML report page.

What lives here: the paper's figures and the run figures (``figures``), the one-page report
of a run (``page``), and the comfort map (``comfort_map``: located seconds by place, track
and vehicle faults; ``map_outputs``: its GeoJSON, PNG and tables).

It may import everything below it (base, science, bags, interface, config, pipeline).
"""
