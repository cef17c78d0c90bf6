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
Many bags at once: rows per bag and period, engines, the results store, the report.

What lives here: a bag's rows and the fleet settings (``rows``), the local and Dask engines
(``engines``), the Parquet results store (``results``), the located seconds beside it
(``located``) and the fleet report (``report``).

It may import everything below it, reports included; never the nodes or the CLI.
"""
