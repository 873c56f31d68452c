"""Per-row random streams, drawn in blocks: what makes a batch of experiments batch-invariant.

Row ``i`` of a batch owns a :class:`numpy.random.Generator` of its own and takes its standard
normal draws from it in order, one vector of ``size`` numbers per call of :meth:`RowStreams.draw`.
The numbers a row receives therefore depend on its own seed and on how many draws *it* has made,
never on the other rows, the batch size or the trial boundaries of other rows
(docs/design.md, "Randomness and batches").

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
        # each row's generator state before its current block was drawn (checkpoints keep this,
        # not the block: set_state draws the block again)
        self.starts = [None] * len(self.gens)
        self._rows = np.arange(len(self.gens))

    @property
    def batch(self) -> int:
        return len(self.gens)

    def draw(self, rows=None) -> np.ndarray:
        """The next vector of every row, shape (B, size); with ``rows`` only those rows draw.

        ``rows`` is a boolean mask of shape (B,) or an index array; rows not drawing get zeros and
        their streams do not advance.
        """
        if rows is None:  # the hot path: every row draws
            if (self.pos >= self.block).any():
                for i in np.flatnonzero(self.pos >= self.block):
                    self._refill(i)
            out = self.buf[self._rows, self.pos]
            self.pos += 1
            return out
        r = np.asarray(rows)
        idx = np.flatnonzero(r) if r.dtype == bool else r.astype(int)
        for i in idx[self.pos[idx] >= self.block]:
            self._refill(i)
        out = np.zeros((self.batch, self.size))
        out[idx] = self.buf[idx, self.pos[idx]]
        self.pos[idx] += 1
        return out

    def _refill(self, i) -> None:
        """Row ``i``'s next block of draws (its generator state before it is kept)."""
        self.starts[i] = self.gens[i].bit_generator.state
        self.buf[i] = self.gens[i].standard_normal((self.block, self.size))
        self.pos[i] = 0

    def get_state(self) -> dict:
        """Generator states, block starts and positions: small (the blocks are drawn again)."""
        return {"gens": [g.bit_generator.state for g in self.gens], "starts": list(self.starts),
                "pos": self.pos.copy(), "block": np.full(self.batch, self.block)}

    def set_state(self, state: dict) -> None:
        if len(state["gens"]) != self.batch:
            raise ValueError(f"state holds {len(state['gens'])} streams, this batch has {self.batch}")
        if "buf" in state:  # the first format of 2026-12-16 (results/fig2): the blocks stored
            buf = np.asarray(state["buf"], dtype=float)
            self.buf, self.block = buf.copy(), buf.shape[1]
            self.pos = np.array(state["pos"], dtype=int)
            self.starts = [None] * self.batch
            for g, now in zip(self.gens, state["gens"]):
                g.bit_generator.state = now
            return
        block = int(np.asarray(state["block"]).reshape(-1)[0])
        self.block = check_int("state['block']", block, 1)
        self.buf = np.empty((self.batch, self.block, self.size))
        self.pos = np.array(state["pos"], dtype=int).reshape(self.batch)
        self.starts = list(state["starts"])
        for i, (g, now) in enumerate(zip(self.gens, state["gens"])):
            if self.pos[i] < self.block:
                # the current block, drawn again from the state it was drawn from
                g.bit_generator.state = self.starts[i]
                self.buf[i] = g.standard_normal((self.block, self.size))
                if g.bit_generator.state != now:
                    raise ValueError(f"state of stream {i} is inconsistent: its block does not "
                                     "lead to its generator state")
            g.bit_generator.state = now
