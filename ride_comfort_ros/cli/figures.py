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


"""``ride-comfort figures``: the paper's Figures 2-7 (PNG) and Tables 3-6 (Markdown, CSV)."""

from __future__ import annotations

import argparse

from . import options
from .common import write_recomputable
from ..config.parameters import load_config
from ..outputs import StagedOutput


def add_parser(subparsers) -> None:
    p = subparsers.add_parser('figures', help="regenerate the paper's Figures 2-7 and "
                              'Tables 3-6')
    options.out_directory(p, required=True)
    options.force(p)
    options.config_and_weighting(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Write the paper's Figures 2-7 (PNG) and Tables 3-6 (Markdown and CSV)."""
    from ..reports.figures import write_all
    config = load_config(args.config)
    weighting = args.weighting or config['weighting']
    stage = StagedOutput(args.out, args.force, '--out')
    for path in write_recomputable(stage, lambda d: write_all(config, d, weighting=weighting)):
        print(path)
    return 0
