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
The ``ride-comfort`` entry point: signal handling first, then the heavy imports.

Importing the command line (numpy, scipy, rosbags) takes most of a second, and an
interrupt inside an extension module's import surfaces as ``ImportError: initialization
failed`` with a traceback. So this module imports nothing but ``interrupts``, installs the
handlers, and imports the rest with signals held: a Ctrl-C or SIGTERM then is one line and
the usual exit status, raised as soon as the imports are done.
"""

import sys

from .. import interrupts


def main() -> int:
    interrupts.install()
    try:
        with interrupts.uninterrupted():
            from .main import main as cli_main
            from ..pipeline import replay  # noqa: F401  (numpy, scipy, rosbags: the slow imports)
    except KeyboardInterrupt as exc:
        print(f'ride-comfort: interrupted by {interrupts.name(interrupts.signum(exc))} while '
              'starting; nothing was written', file=sys.stderr)
        return interrupts.exit_status(exc)
    status = cli_main()
    interrupts.ignore()     # the outputs are complete: a late signal must not change that
    return status
