# Copyright 2026 insalign_ros contributors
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
``insalign mismatch``: the mismatch Monte Carlo (no grade given) and its table in docs/noise.md.

See :mod:`insalign_ros.core.studies.mismatch_study`.
"""


def add_parser(subparsers, name, help_text):
    """Register ``insalign mismatch``."""
    parser = subparsers.add_parser(name, help=help_text, description=help_text)
    parser.add_argument('--runs', type=int, default=50)
    parser.add_argument('--duration-s', type=float, default=600.0)
    parser.add_argument('--rate-hz', type=float, default=100.0)
    parser.add_argument('--seed', type=int, default=1)
    parser.add_argument('--zero-rate', default='off', choices=('off', 'auto', 'on'),
                        help='the zero-rate aid (default: off, pinned)')
    parser.add_argument('--given-paper', action='store_true',
                        help='align with the old default (Table 1 as given) instead of auto')
    parser.set_defaults(func=run)
    return parser


def run(args) -> int:
    """Run every case and print the study's table."""
    from insalign_ros.core.nav import units
    from insalign_ros.core.studies import mismatch_study as study

    config = study.given_paper_config() if args.given_paper else None
    results = []
    for name in study.ALL_CASES:
        results.append(study.run_case(name, args.runs, args.duration_s, args.rate_hz,
                                      args.seed, config, args.zero_rate))
        print(f'{name}: done', flush=True)
    print(study.table(results))
    print(f'latitude {study.LATITUDE_DEG} deg, {args.duration_s:g} s at {args.rate_hz:g} Hz, '
          f'seed {args.seed}, zero_rate {args.zero_rate}; gyro ARW unit '
          f'{units.DEG_PER_SQRT_HOUR:.3g} rad/sqrt(s)')
    return 0
