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
``insalign montecarlo``: reproduce the paper's Monte Carlo study (Figs. 1-8).

Runs case 1 (ZUPT) and/or case 2 (ZUPT + heading) over ``--runs`` runs, vectorized, prints a
Markdown table of RMS error over runs against the filter's mean sigma at t = 10, 30, 60, 120,
300 and 600 s with the chi-square consistency check, and optionally writes the table and the
eight figures.
"""

import math
import os
import sys
import time

import insalign_ros
from insalign_ros.core.nav import units  # math only: no numpy at --help

TABLE_NAME = 'results.md'
_UNITS = {'roll': ('roll [deg]', 1.0 / units.DEG, '.4g'),
          'pitch': ('pitch [deg]', 1.0 / units.DEG, '.4g'),
          'heading': ('heading [deg]', 1.0 / units.DEG, '.4g'),
          'B_D': ('B_D [\u00b5g]', 1.0 / units.MICRO_G, '.1f')}


def add_parser(subparsers, name, help_text):
    """Register ``insalign montecarlo``."""
    parser = subparsers.add_parser(name, help=help_text, description=__doc__.split('\n\n')[0])
    parser.add_argument('--runs', type=int, default=25, help='Monte Carlo runs (default 25)')
    parser.add_argument('--duration', type=float, default=600.0, metavar='S',
                        help='alignment time per run [s] (default 600)')
    parser.add_argument('--case', type=int, nargs='+', choices=(1, 2), default=[1, 2],
                        help='1 = ZUPT, 2 = ZUPT + heading (default: both)')
    parser.add_argument('--plots', metavar='DIR', help='write fig1_velocity.png ... '
                        'fig8_gyro_drift.png (and results.md) into DIR')
    parser.add_argument('--table', metavar='FILE',
                        help=f'write the Markdown table here (default: DIR/{TABLE_NAME} '
                             'with --plots, else not written)')
    parser.add_argument('--seed', type=int, default=None,
                        help='random seed (default: that of the committed study, '
                             'docs/montecarlo)')
    parser.add_argument('--latitude-deg', type=float, default=35.7, metavar='L',
                        help='latitude [deg] (default 35.7)')
    parser.add_argument('--heading-sigma-deg', type=float, default=0.1, metavar='S',
                        help='heading reference sigma of case 2 [deg] (default 0.1)')
    parser.add_argument('--heading-model', choices=('white', 'constant'), default='white',
                        help='heading reference error model of case 2 (default white, '
                             'the paper)')
    parser.add_argument('--zero-rate', choices=('off', 'on', 'auto'), default='off',
                        help="the zero-angular-rate aid (default off: the paper's filter)")
    parser.add_argument('--disturbances', choices=('sway', 'vibration_sine',
                                                   'vibration_random'),
                        help='sway or vibration of the body (core.montecarlo presets; default '
                             'none)')
    parser.add_argument('--quiet', action='store_true', help='no progress on stderr')
    parser.set_defaults(func=run)
    return parser


def _check_args(args) -> str:
    if args.runs < 2:
        return f'--runs must be at least 2, got {args.runs}'
    if not (math.isfinite(args.duration) and args.duration >= 1.0):
        return f'--duration must be at least 1 s, got {args.duration:g}'
    if not math.isfinite(args.latitude_deg) or abs(args.latitude_deg) >= 89.9:
        return f'--latitude-deg must be finite and within (-89.9, 89.9), got {args.latitude_deg:g}'
    if not (math.isfinite(args.heading_sigma_deg) and args.heading_sigma_deg > 0.0):
        return f'--heading-sigma-deg must be positive, got {args.heading_sigma_deg:g}'
    return ''


class _Progress:
    """One updating line on stderr (a line per chunk when stderr is not a terminal)."""

    def __init__(self, label, quiet):
        self.label, self.quiet = label, quiet
        self.tty = sys.stderr.isatty()
        self.started = time.perf_counter()

    def __call__(self, done_s, total_s):
        if self.quiet:
            return
        text = (f'insalign montecarlo: {self.label}: {done_s:.0f}/{total_s:.0f} s '
                f'({100.0 * done_s / total_s:.0f} %, {time.perf_counter() - self.started:.1f} s)')
        print(('\r' + text) if self.tty else text, end='' if self.tty else '\n',
              file=sys.stderr, flush=True)

    def done(self):
        if not self.quiet and self.tty:
            print(file=sys.stderr, flush=True)


def command_line(args) -> str:
    """Return the command that reproduces ``args`` (written into the table)."""
    parts = ['insalign montecarlo', f'--runs {args.runs}', f'--duration {args.duration:g}',
             '--case ' + ' '.join(str(c) for c in args.case), f'--seed {args.seed}',
             f'--latitude-deg {args.latitude_deg:g}']
    if 2 in args.case:
        parts += [f'--heading-sigma-deg {args.heading_sigma_deg:g}',
                  f'--heading-model {args.heading_model}']
    if getattr(args, 'zero_rate', 'off') != 'off':
        parts.append(f'--zero-rate {args.zero_rate}')
    if getattr(args, 'disturbances', None):
        parts.append(f'--disturbances {args.disturbances}')
    if args.plots:
        parts.append(f'--plots {args.plots}')
    return ' '.join(parts)


def _row_cells(row):
    label, scale, fmt = _UNITS[row.quantity]
    ok = 'yes' if row.consistent else '**no**'
    return [format(row.rms * scale, fmt), format(row.sigma * scale, fmt), f'{row.ratio:.2f}', ok]


def markdown(results, args, figures=()) -> str:
    """Return the Markdown report: set-up, the consistency tables (cases side by side), figures."""
    from insalign_ros.core.studies import montecarlo
    first = results[0]
    low, high = montecarlo.ratio_band(first.runs)
    nees_low, nees_high = montecarlo.nees_band(first.runs, 3)
    lines = [
        '# Monte Carlo study of static fine alignment (Fathi et al., Figs. 1-8)', '',
        f'Produced by `{command_line(args)}`.', '',
        f'Set-up: latitude {args.latitude_deg:g} deg, true attitude 0, IMU at 100 Hz with the '
        'Table 1 sensor (turn-on biases drawn per run), 1 s filter period, initial attitude '
        "errors N(0, 1 deg) per axis per run (eq. 35), the body's true velocity at each "
        f'update N(0, {first.rest_motion_sd_mps * 1e3:g} mm/s) per axis (the ZUPT noise of '
        'eq. 34).'
        + (f' Case 2: heading reference = truth + N(0, {args.heading_sigma_deg:g} deg), '
           + ('a fresh reading at every update (eq. 36).' if args.heading_model == 'white'
              else 'one fixed error per run.') if 2 in args.case else ''), '',
        f"RMS error over the {first.runs} runs against the filter's mean 1-sigma; ratio = RMS "
        f'/ sigma. A consistent filter gives a ratio inside the chi-square 95 % band for '
        f'{first.runs} runs, [{low:.3f}, {high:.3f}] (consistent = yes).', '']
    header = ['quantity', 't [s]']
    align = ['---', '---:']
    for res in results:
        header += [f'case {res.case} RMS', f'case {res.case} \u03c3', 'ratio', 'consistent']
        align += ['---:', '---:', '---:', ':---:']
    lines += ['| ' + ' | '.join(header) + ' |', '| ' + ' | '.join(align) + ' |']
    per_case = [res.statistics() for res in results]
    for rows in zip(*per_case):
        cells = [_UNITS[rows[0].quantity][0], f'{rows[0].t_s:g}']
        for row in rows:
            cells += _row_cells(row)
        lines.append('| ' + ' | '.join(cells) + ' |')
    lines += ['', f'Mean attitude NEES (3 dof) over the runs; 95 % band for {first.runs} runs: '
              f'[{nees_low:.2f}, {nees_high:.2f}].', '']
    header = ['t [s]'] + [c for res in results for c in (f'case {res.case} NEES', 'consistent')]
    lines += ['| ' + ' | '.join(header) + ' |',
              '| ' + ' | '.join(['---:'] + ['---:', ':---:'] * len(results)) + ' |']
    for stats in zip(*[res.nees_statistics() for res in results]):
        cells = [f'{stats[0].t_s:g}']
        for stat in stats:
            cells += [f'{stat.mean:.2f}', 'yes' if stat.consistent else '**no**']
        lines.append('| ' + ' | '.join(cells) + ' |')
    checks = sum(len(rows) for rows in per_case) + sum(len(r.nees_statistics()) for r in results)
    failed = (sum(not row.consistent for rows in per_case for row in rows)
              + sum(not s.consistent for r in results for s in r.nees_statistics()))
    lines += ['', f'{checks - failed} of {checks} checks inside their band. Each is a 95 % test '
              'and they are correlated (the tilt floor, for one, is set by the same drawn '
              'horizontal accelerometer biases at every time), so even a consistent filter '
              'fails some of them for many seeds.']
    if figures:
        lines += ['', '## Figures', '']
        lines += [f'![{os.path.basename(path)}]({path})' for path in figures]
    return '\n'.join(lines) + '\n'


def run(args) -> int:
    """Run the study, print the table, write the figures and table; exit code."""
    problem = _check_args(args)
    if problem:
        print(f'insalign montecarlo: error: {problem}', file=sys.stderr)
        return 2
    insalign_ros.limit_blas_threads()  # before the study imports numpy
    from insalign_ros.core.studies import montecarlo
    if args.seed is None:
        args.seed = montecarlo.DEFAULT_SEED
    cases = sorted(set(args.case))
    args.case = cases
    results = []
    started = time.perf_counter()
    for case in cases:
        progress = _Progress(f'case {case} ({montecarlo.CASES[case]}), {args.runs} runs',
                             args.quiet)
        try:
            results.append(montecarlo.run_study(
                case, runs=args.runs, duration_s=args.duration, seed=args.seed,
                latitude_deg=args.latitude_deg, heading_sigma_deg=args.heading_sigma_deg,
                heading_model=args.heading_model, zero_rate=args.zero_rate,
                disturbances=args.disturbances, progress=progress))
        except ValueError as err:
            progress.done()
            print(f'insalign montecarlo: error: {err}', file=sys.stderr)
            return 2
        progress.done()
    elapsed = time.perf_counter() - started
    table_path = args.table or (os.path.join(args.plots, TABLE_NAME) if args.plots else None)
    figures = []
    if args.plots:
        from insalign_ros.reporting import plots
        paths = plots.write_figures(results, args.plots)
        base = os.path.dirname(os.path.abspath(table_path)) if table_path else os.getcwd()
        figures = [os.path.relpath(os.path.abspath(p), base) for p in paths]
    report = markdown(results, args, figures)
    print(report, end='')
    if table_path:
        os.makedirs(os.path.dirname(os.path.abspath(table_path)), exist_ok=True)
        with open(table_path, 'w', encoding='utf-8') as stream:
            stream.write(report)
    if not args.quiet:
        print(f'insalign montecarlo: {len(cases)} case(s) x {args.runs} runs x '
              f'{args.duration:g} s in {elapsed:.1f} s'
              + (f'; figures in {args.plots}' if args.plots else '')
              + (f'; table in {table_path}' if table_path else ''), file=sys.stderr)
    return 0
