"""Per-row random streams, drawn in blocks: what makes a batch of experiments batch-invariant.

Row ``i`` of a batch owns a :class:`numpy.random.Generator` of its own and takes its standard
normal draws from it in order, one vector of ``size`` numbers per call of :meth:`RowStreams.draw`.
The numbers a row receives therefore depend on its own seed and on how many draws *it* has made,
never on the other rows, the batch size or the trial boundaries of other rows
(shared/DESIGN.md, "Randomness and batches").

To keep the cost small the draws are made ``block`` vectors at a time, one generator call per row
per block (about one per trial at the default, which is a 20 s trial at 50 Hz). numpy's generators
fill consecutive requests from one stream, so ``standard_normal((a, k))`` followed by
``standard_normal((b, k))`` gives the numbers of one ``standard_normal((a + b, k))`` call: the block
size changes the cost, not the numbers (a test pins this).
"""

from __future__ import annotations

import numpy as np

from hkrl_edu._validate import check_int

__all__ = ["RowStreams", "row_seed"]


def row_seed(seed: int, index: int, controller_id: int) -> np.random.SeedSequence:
    """The seed of the learner streams of experiment/run ``index`` of a controller.

    ``SeedSequence(seed, spawn_key=(2**20 + index, controller_id))``: disjoint from the reset seeds
    ``SeedSequence(seed, spawn_key=(index,))`` and ``(run, trial)`` of the experiments.
    """
    return np.random.SeedSequence(int(seed), spawn_key=(2**20 + int(index), int(controller_id)))


class RowStreams:
    """``B`` independent standard-normal streams, each yielding vectors of ``size`` numbers.

    Parameters
    ----------
    seeds : sequence of B seeds (int or SeedSequence)
        Row ``i``'s generator is ``numpy.random.default_rng(seeds[i])``.
    size : int >= 0
        Numbers per draw and row (0 gives a draw of shape (B, 0) and never calls a generator).
    block : int >= 1, default 1000
        Draws per generator call (a performance knob only; the numbers do not depend on it).
    """

    def __init__(self, seeds, size: int, block: int = 1000):
        self.gens = [np.random.default_rng(s) for s in seeds]
        if not self.gens:
            raise ValueError("seeds must hold one seed per row (at least one), got none")
        self.size = check_int("size", size, 0)
        self.block = check_int("block", block, 1)
        self.buf = np.empty((len(self.gens), self.block, self.size))
        self.pos = np.full(len(self.gens), self.block)  # all empty: the first draw fills them
        self._rows = np.arange(len(self.gens))

    @property
    def batch(self) -> int:
        return len(self.gens)

    def draw(self, rows=None) -> np.ndarray:
        """The next vector of every row, shape (B, size); with ``rows`` only those rows draw.

        ``rows`` is a boolean mask of shape (B,) or an index array; rows not drawing get zeros and
        their streams do not advance.
        """
        if rows is None:
            idx = self._rows
        else:
            r = np.asarray(rows)
            idx = np.flatnonzero(r) if r.dtype == bool else r.astype(int)
        for i in idx[self.pos[idx] >= self.block]:
            self.buf[i] = self.gens[i].standard_normal((self.block, self.size))
            self.pos[i] = 0
        if rows is None:
            out = self.buf[idx, self.pos]
        else:
            out = np.zeros((self.batch, self.size))
            out[idx] = self.buf[idx, self.pos[idx]]
        self.pos[idx] += 1
        return out

    def get_state(self) -> dict:
        return {"gens": [g.bit_generator.state for g in self.gens], "buf": self.buf.copy(),
                "pos": self.pos.copy()}

    def set_state(self, state: dict) -> None:
        if len(state["gens"]) != self.batch:
            raise ValueError(f"state holds {len(state['gens'])} streams, this batch has {self.batch}")
        for g, s in zip(self.gens, state["gens"]):
            g.bit_generator.state = s
        buf = np.asarray(state["buf"], dtype=float)
        if buf.shape[0] != self.batch or buf.shape[2:] != (self.size,):
            raise ValueError(f"state['buf'] must have shape ({self.batch}, block, {self.size}), "
                             f"got {buf.shape}")
        self.buf = buf.copy()
        self.block = buf.shape[1]
        self.pos = np.array(state["pos"], dtype=int)
