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
The sensor's white-noise floor from a robust Welch PSD: not its vibration, not motion edges.

Second differences weigh every sample alike, so a vibration line at any frequency (an engine's
15-100 Hz) and the few abrupt samples where a motion starts inflate them. Here the samples are
cut into segments of ~5 s (Blackman-Harris window: sidelobes 92 dB down, so a strong line
spoils only its +-4 bins), and for every axis

1. a segment whose band median is far above the others' median is left out (a motion edge, a
   knock: a step raises every bin of its segment, a line only a few);
2. the kept segments' periodograms are averaged (Welch), the band 2 Hz .. 0.8 Nyquist is
   taken (below: sway, rocking, bias drift; above: anti-alias roll-off);
3. bins above ``1 + 6/sqrt(K)`` times the band median (K segments: a 6-sigma excursion of a
   clean bin) are lines; they and their main lobes are left out, the mean of the rest is the
   floor: a one-sided PSD ``2 q`` for a white noise of density ``q`` [unit^2 s].

Batches are what :meth:`SpectralFloor.commit` takes in (the aligner's refinements), so a bag in
one call and the live node's feed give the same segments and the same floor. Cost: one FFT per
5 s segment, once per refinement; no per-sample Python.
"""

import functools

import numpy as np

SEGMENT_S = 5.0
"""Target segment length [s] (a power of two in samples, <= this)."""
BAND_LOW_HZ = 2.0
"""Lowest frequency of the floor band [Hz] (sway, rocking and bias drift lie below)."""
BAND_HIGH = 0.8
"""Highest frequency of the floor band as a fraction of the Nyquist frequency."""
EDGE_RATIO = 1.6
"""A segment whose band median exceeds this times the median of all is motion, not noise
(a clean segment's band median scatters by ~1/sqrt(bins): ~8 % with 200 bins)."""
_MAIN_LOBE_BINS = 4  # Blackman-Harris main lobe half-width [bins]
_BLACKMAN_HARRIS = (0.35875, 0.48829, 0.14128, 0.01168)  # 4-term, 92 dB sidelobes


@functools.lru_cache(maxsize=8)
def _window(length):
    """
    Return the periodic 4-term Blackman-Harris window (scipy.signal's, DFT-even).

    Also its energy ``sum(w^2)``. Cached (read-only): one length serves a whole record.
    """
    x = 2.0 * np.pi * np.arange(length) / length
    a0, a1, a2, a3 = _BLACKMAN_HARRIS
    window = a0 - a1 * np.cos(x) + a2 * np.cos(2 * x) - a3 * np.cos(3 * x)
    window.flags.writeable = False
    return window, float(np.sum(window ** 2))


@functools.lru_cache(maxsize=8)
def _line(length):
    """Return the centred sample index ``t`` of a segment and ``t . t`` (cached, read-only)."""
    t = np.arange(length) - 0.5 * (length - 1)
    t.flags.writeable = False
    return t, np.dot(t, t)


def _dilate(mask, half_width):
    """
    Return ``mask`` (bins, 3) widened by ``half_width`` bins each side along axis 0.

    ``scipy.ndimage.binary_dilation`` with a (2 half_width + 1, 1) block of ones (outside the
    array counts as False), without importing scipy (about 0.3 s of ``insalign align``'s
    start-up with its array-API layer).
    """
    bins = mask.shape[0]
    padded = np.zeros((bins + 2 * half_width,) + mask.shape[1:], dtype=bool)  # np.pad: 50 us
    padded[half_width:half_width + bins] = mask
    out = padded[:bins].copy()
    for shift in range(1, 2 * half_width + 1):  # a few ORs: the window view's any() was slow
        out |= padded[shift:shift + bins]
    return out


def _detrended_by_sample(segments):
    """
    Return ``segments`` (k, L, axes) less each one's least-squares line, as (L, k * axes).

    Sample-major, so that numpy's inner loops run over the k * axes lines rather than over
    3 axes (every operation was per-element overhead). The same operations in the same order
    as on (k, L, axes): bit for bit the values of a segment-major detrend.
    """
    k, length, axes = segments.shape
    t, tt = _line(length)
    x = np.ascontiguousarray(segments.transpose(1, 0, 2)).reshape(length, k * axes)
    x = x - np.add.reduce(x, axis=0) / length  # the mean: a sequential sum over t, / L
    slope = np.einsum('t,tk->k', t, x) / tt
    x -= t[:, None] * slope
    return x


def segment_length(dt_s, samples=None) -> int:
    """Return the segment length [samples]: a power of two of <= SEGMENT_S (and <= samples/1.5)."""
    n = max(SEGMENT_S / max(float(dt_s), 1e-9), 16.0)
    if samples is not None:
        n = min(n, samples / 1.5)
    return int(2 ** max(4, int(np.floor(np.log2(max(n, 16.0))))))


def _median(x, axis):
    """``np.median`` of finite data, bit for bit (np.median imports numpy.ma: 11 ms)."""
    n = x.shape[axis]
    lo, hi = (n - 1) // 2, n // 2
    # One partition: the lower middle value is the largest of those before the upper one
    # (a second kth cost three times as much).
    part = np.partition(x, hi, axis=axis)
    high = np.take(part, hi, axis=axis)
    if lo == hi:
        return high
    return 0.5 * (np.take(part, range(hi), axis=axis).max(axis=axis) + high)


def floor_psd(segments, dt_s):
    """
    Return the floor PSD per axis and the segments it rests on.

    ``segments`` (k, L, 3) samples [unit] at ``dt_s`` [s]; returns ``(psd (3,) [unit^2 s],
    kept (3,))`` (one-sided PSD: ``2 q``; NaN where no segment is kept).
    """
    k, length, axes = segments.shape
    window, energy = _window(length)
    x = _detrended_by_sample(segments)
    x *= window[:, None]
    freq = np.fft.rfftfreq(length, dt_s)
    band = (freq >= BAND_LOW_HZ) & (freq <= BAND_HIGH * 0.5 / dt_s)
    if np.count_nonzero(band) < 8:  # a low rate: all but DC, the first bins and Nyquist
        band = np.zeros(freq.size, dtype=bool)
        band[3:-1] = True
    spectrum = np.fft.rfft(x, axis=0)[band]
    pxx = 2.0 * dt_s * (spectrum.real ** 2 + spectrum.imag ** 2) / energy  # (bins, k * axes)
    level = _median(pxx, axis=0).reshape(k, axes)  # robust to lines
    keep = np.ones_like(level, dtype=bool)
    if k >= 3:
        keep = level <= EDGE_RATIO * _median(level, axis=0)
    kept = keep.sum(axis=0)
    pxx = pxx.reshape(-1, k, axes).transpose(1, 0, 2)  # (k, bins, axes), a view
    mean = np.einsum('kfa,ka->fa', pxx, keep) / np.maximum(kept, 1)  # (bins, axes)
    threshold = (1.0 + 6.0 / np.sqrt(np.maximum(kept, 1))) * _median(mean, axis=0)
    lines = _dilate(mean > threshold, _MAIN_LOBE_BINS)
    clean = ~lines
    psd = np.where(kept > 0, np.sum(mean * clean, axis=0) / np.maximum(clean.sum(axis=0), 1),
                   np.nan)
    return psd, kept


class SpectralFloor:
    """
    Running white-noise floor per axis (runs pooled), with the interface of ``online._Scale``.

    :meth:`add` queues samples per filter interval; :meth:`commit` takes intervals in, the kept
    ones joined into contiguous pieces that are cut into half-overlapping segments (a dropped
    interval or :meth:`restart` ends a piece; a piece continues into the next commit).
    """

    def __init__(self):
        self._length = None  # segment length [samples], fixed by the first queued data
        self._dt = None
        self._queue = []  # [y (runs, n, 3), starts (m,), ends (m,), next interval]
        self._piece = None  # samples of the current contiguous piece not yet cut (runs, p, 3)
        self._pending = []  # segments cut in this commit, (k, L, 3) each
        self._sum = np.zeros(3)  # sum over batches of floor * segments
        self._segments = np.zeros(3)
        self.count = 0  # samples per run taken in

    def add(self, y, step_s, interval=None):
        """Add samples ``y`` (runs, n, 3) at intervals ``step_s`` [s] (scalar or (n,))."""
        n = y.shape[1]
        if n == 0:
            return
        dt = float(np.mean(step_s))
        if interval is None:  # one contiguous block, taken in now (the coarse window)
            self._dt = self._dt or dt
            length = segment_length(dt, n) if self._length is None else min(
                self._length, segment_length(dt, n))
            self._take(self._cut(y, length, whole=True), length)
            self.count += n
            return
        if self._length is None:
            self._dt, self._length = dt, segment_length(dt)
        interval = np.asarray(interval)
        starts = np.flatnonzero(np.diff(interval, prepend=interval[0] - 1))
        self._queue.append([y, starts, np.append(starts[1:], n), 0])

    def commit(self, n=1, keep=None):
        """Take in the ``n`` oldest queued intervals (``keep``: False drops one)."""
        pieces, done = [], 0
        while n > 0 and self._queue:
            chunk = self._queue[0]
            y, starts, ends, j = chunk
            k = min(n, starts.size - j)
            flags = np.ones(k, dtype=bool) if keep is None else np.asarray(keep[done:done + k])
            if k and flags.all():  # the usual case: the k intervals follow one another
                lo, hi = starts[j], ends[j + k - 1]
                self.count += hi - lo
                pieces.append(y[:, lo:hi])
            else:
                for i in range(k):  # one step per filter interval, not per sample
                    lo, hi = starts[j + i], ends[j + i]
                    self.count += hi - lo
                    if flags[i]:
                        pieces.append(y[:, lo:hi])
                    else:
                        self._close(pieces)
                        pieces = []
            chunk[3] = j + k
            n -= k
            done += k
            if chunk[3] == starts.size:
                self._queue.pop(0)
        if pieces:
            joined = np.concatenate(([self._piece] if self._piece is not None else [])
                                    + pieces, axis=1)
            self._piece = None
            self._pending.append(self._cut(joined, self._length))
        self._flush()

    def _close(self, pieces):
        """End the current piece (a dropped interval): its uncut tail is lost."""
        if pieces or self._piece is not None:
            joined = np.concatenate(([self._piece] if self._piece is not None else [])
                                    + pieces, axis=1)
            self._pending.append(self._cut(joined, self._length, whole=True))
        self._piece = None

    def _flush(self):
        segments = [s for s in self._pending if s.shape[0]]
        self._pending = []
        if segments:
            self._take(np.concatenate(segments, axis=0), self._length)

    def _cut(self, y, length, whole=False):
        """
        Return the half-overlapping segments of ``y`` (runs, p, 3) as (k, length, 3).

        The uncut tail is kept as the current piece unless ``whole`` (the piece ends here).
        """
        hop = length // 2
        p = y.shape[1]
        count = 0 if p < length else (p - length) // hop + 1
        if not whole:
            self._piece = y[:, count * hop:] if count else y
        if count == 0:
            return np.zeros((0, length, 3))
        view = np.lib.stride_tricks.sliding_window_view(y, length, axis=1)[:, ::hop][:, :count]
        return np.moveaxis(view, -1, 2).reshape(-1, length, y.shape[2])

    def _take(self, segments, length):
        if segments.shape[0] == 0:
            return
        psd, kept = floor_psd(segments, self._dt)
        ok = kept > 0
        self._sum[ok] += psd[ok] * kept[ok]
        self._segments = self._segments + kept

    def restart(self):
        """End the piece at a gap: the next sample does not follow the last one."""
        self._close([])
        self._flush()

    def density(self):
        """Per-axis white-noise density [unit^2 s] (None before the first segment)."""
        if np.any(self._segments == 0):
            return None
        return self._sum / self._segments / 2.0
