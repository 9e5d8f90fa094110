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
Static fine alignment of a strapdown INS for ROS 2.

This top-level package must never import rclpy: ``insalign_ros.core`` is ROS-free and
importing it must not pull in ROS.

:func:`limit_blas_threads` is the one bootstrap of the entry points: the ``insalign_ros.node``
package calls it before any node module imports rclpy or numpy, ``insalign`` (cli.main) before
it imports a sub-command.
"""

import os
import sys

__version__ = '0.1.0'


def limit_blas_threads() -> None:
    """
    Run OpenBLAS with one thread unless the environment says otherwise.

    Its worker threads spin on the filter's 3x3..12x12 matrices and waste a core (and double
    the CPU time of a Monte Carlo study). A no-op once numpy is imported: OpenBLAS reads the
    variable only when it loads.
    """
    if 'numpy' not in sys.modules:
        os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')
