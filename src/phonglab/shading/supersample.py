"""The supersample reduction in compiled code: a pixel's samples averaged straight from shade()'s hit list.

`sample_mean` gives what ``samples.mean(axis=2)`` gives for an (R, W, S, 3) float32 array of the samples
(0 where a sample hit nothing, the hits' radiance in C order elsewhere), the same float32 sums in the same
order, without that array or the scatter into it. The loop is serial and releases the GIL; its rows run on
`phonglab.shading._threads`' pool.
"""

from __future__ import annotations

import numba
import numpy as np

from ._threads import map_ranges

__all__ = ["sample_mean"]


@numba.njit(nogil=True, cache=True)
def _sample_mean(mask: np.ndarray, radiance: np.ndarray, start: int, out: np.ndarray, first: int,
                 last: int) -> None:  # pragma: no cover (numba)
    """Write ``out[r, x]``, the mean of row ``r``'s samples at column ``x``, for rows [first, last).

    Row ``first``'s hits start at ``radiance[start]`` (the later rows' follow in order).
    """
    _, width, count = mask.shape
    j = start
    for r in range(first, last):
        for x in range(width):
            red = green = blue = np.float32(0.0)
            for s in range(count):
                if mask[r, x, s]:
                    red += radiance[j, 0]
                    green += radiance[j, 1]
                    blue += radiance[j, 2]
                    j += 1
            out[r, x, 0] = red / np.float32(count)
            out[r, x, 1] = green / np.float32(count)
            out[r, x, 2] = blue / np.float32(count)


def sample_mean(mask: np.ndarray, radiance: np.ndarray | None, out: np.ndarray) -> None:
    """Average each pixel's samples into ``out``, samples that hit nothing counting as 0.

    Parameters
    ----------
    mask
        (R, W, S) bool: which of a pixel's S samples hit an object.
    radiance
        (k, 3) float32 radiance of the k hit samples, in ``mask``'s C order (None: nothing is hit).
    out
        (R, W, 3) float32, written: the premultiplied mean.
    """
    if radiance is None:
        out[...] = 0.0
        return
    hits = np.ascontiguousarray(radiance, dtype=np.float32)
    if numba.get_num_threads() == 1:  # one range of rows (as map_ranges would run it), its hits from 0
        _sample_mean(mask, hits, 0, out, 0, len(mask))
        return
    per_row = np.count_nonzero(mask.reshape(len(mask), -1), axis=1)
    starts = np.concatenate(([0], np.cumsum(per_row)[:-1]))  # where each row's hits start
    map_ranges(lambda first, last: _sample_mean(mask, hits, int(starts[first]), out, first, last), len(mask))
