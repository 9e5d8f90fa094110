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
``insalign align BAG... --json-lines``: many bags at once, one JSON line each.

BAG may be files, directories (their ``*.mcap``, and those of rosbag2 folders inside, i.e.
sub-folders holding a ``metadata.yaml``) and globs. Every bag goes through the very same
``insalign align BAG --json`` (:func:`insalign_ros.cli.align.run`, its output captured), so a
line equals the single-bag answer. Bags run in parallel in a process pool (one per core,
``--jobs``), the lines come out in the order of the bags, a progress bar is drawn on a
terminal only (tqdm, on stderr). A bag that fails gives ``{"bag": ..., "error": ...,
"exit_code": ...}`` and the rest go on; the exit status is the largest exit code (0: all
aligned).
"""

import argparse
import contextlib
import glob
import io
import json
import os
import sys

_PREFIX = 'insalign align: error: '


def is_batch(args) -> bool:
    """Return True when BAG... is not exactly one bag file, or --json-lines is asked for."""
    paths = args.bag
    return (bool(getattr(args, 'json_lines', False)) or len(paths) != 1
            or os.path.isdir(paths[0]) or glob.has_magic(paths[0]))


def expand(paths) -> list:
    """Return the bag files named by files, directories and globs, in order, each once."""
    found = []
    for path in paths:
        if os.path.isdir(path):
            files = glob.glob(os.path.join(glob.escape(path), '*.mcap'))
            for sub in glob.glob(os.path.join(glob.escape(path), '*', 'metadata.yaml')):
                files += glob.glob(os.path.join(glob.escape(os.path.dirname(sub)), '*.mcap'))
            found += sorted(files)
        elif glob.has_magic(path) and not os.path.exists(path):
            found += sorted(glob.glob(path))
        else:
            found.append(path)  # missing: its error line says so
    return list(dict.fromkeys(os.path.normpath(p) for p in found))


def align_one(args, bag) -> dict:
    """Run ``insalign align BAG --json`` in this process; its JSON, or an error line."""
    from insalign_ros.cli import align
    one = argparse.Namespace(**dict(vars(args), bag=bag, json=True, json_lines=False))
    out, err = io.StringIO(), io.StringIO()
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = align.run(one)
    except Exception as exc:  # noqa: B902 - one bad bag must not stop the others
        return {'bag': bag, 'error': f'{type(exc).__name__}: {exc}', 'exit_code': 1}
    if code == 0:
        return json.loads(out.getvalue().strip().splitlines()[-1])
    lines = [line for line in err.getvalue().splitlines() if line.startswith(_PREFIX)]
    text = lines[-1][len(_PREFIX):] if lines else err.getvalue().strip() or 'failed'
    return {'bag': bag, 'error': text, 'exit_code': code}


def _pool(jobs):
    # A fresh forkserver, not fork: the caller (pytest, a node) may hold rclpy/DDS threads.
    # One BLAS thread per worker: the pool already uses every core.
    os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')
    import concurrent.futures  # lazily, with multiprocessing: a single bag never needs them
    import multiprocessing
    context = multiprocessing.get_context('forkserver')
    context.set_forkserver_preload(['insalign_ros.cli.align'])
    return concurrent.futures.ProcessPoolExecutor(max_workers=jobs, mp_context=context)


def _progress(total):
    from tqdm import tqdm
    return tqdm(total=total, unit='bag', desc='align', file=sys.stderr, leave=False,
                disable=not sys.stderr.isatty())


def run(args) -> int:
    """Align every bag; print one JSON line each; return the largest exit code."""
    for flag, value in (('--output', args.output), ('--plot', getattr(args, 'plot', None))):
        if value:
            print(f'{_PREFIX}{flag} writes one file: give one bag', file=sys.stderr)
            return 2
    bags = expand(args.bag)
    if not bags:
        print(f'{_PREFIX}no bag (.mcap) found in {" ".join(args.bag)}', file=sys.stderr)
        return 1
    jobs = max(1, min(args.jobs or os.cpu_count() or 1, len(bags)))
    results, shown, worst = {}, 0, 0
    with _progress(len(bags)) as bar:
        if jobs == 1:
            futures = None
            done = ((i, align_one(args, bag)) for i, bag in enumerate(bags))
        else:
            import concurrent.futures
            pool = _pool(jobs)
            futures = {pool.submit(align_one, args, bag): i for i, bag in enumerate(bags)}
            done = ((futures[f], _result(f, bags[futures[f]]))
                    for f in concurrent.futures.as_completed(futures))
        try:
            for index, result in done:
                results[index] = result
                bar.update(1)
                while shown in results:  # the lines in the order of the bags
                    line = results.pop(shown)
                    worst = max(worst, line.get('exit_code', 0) if 'error' in line else 0)
                    print(json.dumps(line, sort_keys=True), flush=True)
                    shown += 1
        finally:
            if futures is not None:
                pool.shutdown(cancel_futures=True)
    return worst


def _result(future, bag) -> dict:
    try:
        return future.result()
    except Exception as exc:  # noqa: B902 - a worker that died (killed, out of memory)
        return {'bag': bag, 'error': f'worker failed: {type(exc).__name__}: {exc}',
                'exit_code': 1}
