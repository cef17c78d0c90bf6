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
The ``ride-comfort`` command: one module per command, and the dispatch.

What lives here: the entry point that installs signal handling before the slow imports
(``command``; ``python -m ride_comfort_ros.cli`` runs it too), the top parser and the dispatch
(``main``), and one module per command or family, each with its parser and its ``run``:
``predict``, ``simulate``, ``live`` (run, record, play), ``replay``, ``report``, ``identify``,
``fleet`` (fleet, fleet-report), ``figures``. What they share: the options declared once
(``options``), the ride and the estimator a command line gives (``ride_inputs``,
``estimator_inputs``), exit statuses, summaries and staged outputs (``common``). A command
imports its heavy modules when it runs, so ``--help`` stays quick.

It sits on top: it may import everything, the nodes included (``run``, ``record``, ``play``).
"""
