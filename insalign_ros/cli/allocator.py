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
The C allocator's thresholds for a bulk run: numpy's large temporaries stay in the heap.

glibc returns every freed block above its mmap threshold (dynamic, from 128 kB) to the kernel,
and trims the heap top above 128 kB: each of the aligner's per-batch temporaries (a few MB for
a 60-s batch) is then mapped, page-faulted and zeroed anew. Measured on the 1 M-sample bench
bag: 0.34 s of system time, 0.09 s with the thresholds raised (peak RSS +5 MB). Outputs are
untouched: only where freed memory goes changes.
"""

import ctypes
import sys

M_TRIM_THRESHOLD = -1  # glibc <malloc.h>
M_MMAP_THRESHOLD = -3
MMAP_THRESHOLD_BYTES = 32 * 1024 * 1024
"""Blocks above this are still mapped apart (glibc's own largest dynamic threshold)."""
TRIM_THRESHOLD_BYTES = 512 * 1024 * 1024
"""Free heap top kept up to this before it is given back."""


def keep_large_blocks() -> bool:
    """Raise glibc's mmap and trim thresholds; False where there is no glibc ``mallopt``."""
    if not sys.platform.startswith('linux'):
        return False
    try:
        mallopt = ctypes.CDLL(None).mallopt  # the C library this process already runs on
    except (OSError, AttributeError):  # musl has no mallopt
        return False
    mallopt.argtypes = (ctypes.c_int, ctypes.c_int)
    return bool(mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES)
                and mallopt(M_TRIM_THRESHOLD, TRIM_THRESHOLD_BYTES))
