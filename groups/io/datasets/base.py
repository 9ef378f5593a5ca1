"""What every dataset source group shares: the ``range``/``every`` selection, the
step cursor, ``length()`` and ``EndOfData``.

A source is parsed once in :meth:`setup` into arrays indexed by the *selected*
items; :meth:`step` only copies row ``cursor`` of those arrays into the outputs
(and, for images not held in memory, decodes one file).

Output conventions shared by the loaders (where the dataset has them):

- ``image``: float32 in [0, 1], (H, W) grey or (H, W, 3) RGB;
- ``odometry``: float32 ``[v, ω]`` — forward speed (m/s) and turn rate (rad/s,
  counter-clockwise positive), the mean over the interval since the previous
  step (zeros at the first step);
- ``delta``: float32 ``[Δs, Δθ]`` — distance (m) and heading change (rad)
  travelled since the previous step: ``odometry = delta / Δt``;
- ``pose``: float32 ``[x, y, θ]`` ground truth in metres and radians, θ
  counter-clockwise from the x axis (for geographic data x = east, y = north);
- ``timestamp``: float64 ``[t]`` in seconds;
- ``index``: int64 ``[k]``, the item's index in the full sequence.
"""
from __future__ import annotations

import numpy as np

from neurosim import BuildError, EndOfData, Group, Param

#: The selection params every sequence source declares.
SELECTION_PARAMS = {
    "range": Param(None, list, item=int, length=2, nullable=True, unit="items",
                   doc="[start, stop) of the items to play, 0-based indices into the "
                       "sequence, stop exclusive (null: all)"),
    "every": Param(1, int, low=1, unit="items", doc="play every N-th item of the range"),
}


def select_indices(n: int, rng: list | None, every: int, where: str) -> np.ndarray:
    """Indices of the selected items of a sequence of ``n``; a range outside the
    sequence (or one that selects nothing) is a BuildError naming ``where``."""
    start, stop = (0, n) if rng is None else (int(rng[0]), int(rng[1]))
    if not (0 <= start < stop <= n):
        raise BuildError(f"{where}: range [{start}, {stop}) does not fit the {n} items available "
                         f"(expected 0 <= start < stop <= {n})")
    return np.arange(start, stop, every, dtype=np.int64)


def interval_sums(cum: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """Per selected item, the increase of a cumulative quantity since the previous
    selected item (``cum`` indexed by full-sequence item; zero for the first),
    so that ``every: N`` accumulates the skipped items instead of dropping them."""
    out = np.zeros((len(idx),) + cum.shape[1:], np.float64)
    if len(idx) > 1:
        out[1:] = cum[idx[1:]] - cum[idx[:-1]]
    return out


class SequenceSource(Group):
    """Base of the dataset sources: a cursor over selected, pre-parsed items.

    Subclasses fill ``self._columns`` (output name → array with one row per
    selected item) in :meth:`setup`, and override :meth:`emit` only when a step
    needs more than copying rows (decoding an image)."""

    params = dict(SELECTION_PARAMS)
    state = ("cursor",)
    parallel_safe = True

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.cursor = 0
        self._columns: dict[str, np.ndarray] = {}
        self._n = 0

    def where(self) -> str:
        return f"group '{self.name}' ({self.type_name})"

    def _select(self, n: int) -> np.ndarray:
        idx = select_indices(n, self.p.range, self.p.every, self.where())
        self._n = len(idx)
        return idx

    def length(self) -> int | None:
        return self._n

    def step(self) -> None:
        if self.cursor >= self._n:
            raise EndOfData(f"{self.name}: all {self._n} items played")
        k = self.cursor
        for name, col in self._columns.items():
            self.out[name][...] = col[k]
        self.emit(k)
        self.cursor = k + 1

    def emit(self, k: int) -> None:
        """Extra per-step work for selected item ``k`` (default: none)."""

    def play(self, limit: int | None = None) -> dict[str, np.ndarray]:
        """Step the (built, output-bound) source from its cursor to its end, or
        ``limit`` steps, outside any network, and return every output stacked
        over the steps — for scripts, evaluation and tests."""
        rows: dict[str, list[np.ndarray]] = {k: [] for k in self.out}
        n = 0
        while limit is None or n < limit:
            try:
                self.step()
            except EndOfData:
                break
            for k, v in self.out.items():
                rows[k].append(v.copy())
            n += 1
        return {k: np.stack(v) if v else np.zeros((0,) + self.out[k].shape, self.out[k].dtype)
                for k, v in rows.items()}
