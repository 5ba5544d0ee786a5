"""A compiled engine for hexmca's diagrams: the same blocks, one pass per step.

``control.input_output_response`` evaluates an ``InterconnectedSystem`` by
sweeping every block until the signals stop changing, several times per step.
:class:`CompiledDiagram` reads the diagram's own blocks and connection
matrices, orders the blocks so that each is evaluated after the blocks that
feed its direct feed-through, and then evaluates every block exactly once per
step. The difference equations are the diagram's: it is not a second model.
tests/test_engine.py checks both paths agree to round-off.

Blocks with a direct feed-through: LTI blocks with D != 0 and every
nonlinear block (conservatively). A cycle among them is an algebraic loop
and raises ``ValueError``.
"""
from __future__ import annotations

import graphlib

import control as ct
import numpy as np


class CompiledDiagram:
    """Compile a discrete-time ``InterconnectedSystem`` for fast simulation."""

    def __init__(self, diagram: ct.InterconnectedSystem):
        if not ct.isdtime(diagram, strict=True):
            raise ValueError("CompiledDiagram needs a discrete-time diagram")
        self.diagram = diagram
        self.dt = diagram.dt
        self.blocks = list(diagram.syslist)
        cm, im = diagram.connect_map, diagram.input_map
        self._out_map = diagram.output_map
        n_out = cm.shape[1]
        self._n_out = n_out
        in_off = np.cumsum([0] + [b.ninputs for b in self.blocks])
        out_off = np.cumsum([0] + [b.noutputs for b in self.blocks])
        st_off = np.cumsum([0] + [b.nstates for b in self.blocks])
        self._in_sl = [slice(in_off[i], in_off[i + 1]) for i in range(len(self.blocks))]
        self._out_sl = [slice(out_off[i], out_off[i + 1]) for i in range(len(self.blocks))]
        self._st_sl = [slice(st_off[i], st_off[i + 1]) for i in range(len(self.blocks))]
        owner = np.repeat(np.arange(len(self.blocks)), [b.noutputs for b in self.blocks])
        self._gather = []
        ft = [self._feedthrough(b) for b in self.blocks]
        graph = {}
        for i, _b in enumerate(self.blocks):
            rows = cm[self._in_sl[i]]
            cols = np.flatnonzero(np.any(rows != 0, axis=0))
            self._gather.append((cols, rows[:, cols], im[self._in_sl[i]]))
            if ft[i]:
                graph[i] = {int(owner[c]) for c in cols if ft[owner[c]]}
        try:
            ft_order = list(graphlib.TopologicalSorter(graph).static_order())
        except graphlib.CycleError as exc:
            names = [self.blocks[k].name for k in exc.args[1]]
            raise ValueError(f"algebraic loop through blocks {names}") from None
        # state-only blocks first (their outputs need no inputs), then the
        # feed-through blocks in dependency order
        self._state_only = [i for i in range(len(self.blocks)) if not ft[i]]
        self._ft_order = ft_order
        self.order = self._state_only + ft_order
        self.nstates = diagram.nstates
        self.output_labels = list(diagram.output_labels)

    @staticmethod
    def _feedthrough(block) -> bool:
        if isinstance(block, ct.StateSpace):
            return bool(np.any(block.D != 0))
        return True

    def state_slice(self, block_name: str) -> slice:
        """Where block ``block_name``'s states sit in the diagram's state vector."""
        for b, sl in zip(self.blocks, self._st_sl, strict=True):
            if b.name == block_name:
                return sl
        raise KeyError(f"no block {block_name!r} in {self.diagram.name}")

    def initial_state(self) -> np.ndarray:
        """The diagram's zero state (every hexmca block is at rest at 0)."""
        return np.zeros(self.nstates)

    def _prepare(self):
        blocks = self.blocks
        self._lti = [isinstance(b, ct.StateSpace) for b in blocks]
        self._mats = [(b.A, b.B, b.C, b.D) if self._lti[i] else None for i, b in enumerate(blocks)]
        self._y_all = np.zeros(self._n_out)
        self._u_all = np.zeros(sum(b.ninputs for b in blocks))

    def step(self, t: float, x: np.ndarray, uk: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One sample: outputs y[k] and the next state x[k+1] for state x[k], input u[k]."""
        if not hasattr(self, "_y_all"):
            self._prepare()
        blocks, gather = self.blocks, self._gather
        in_sl, out_sl, st_sl = self._in_sl, self._out_sl, self._st_sl
        lti, mats, y_all, u_all = self._lti, self._mats, self._y_all, self._u_all
        for i in self._state_only:
            y_all[out_sl[i]] = mats[i][2] @ x[st_sl[i]]
        for i in self._ft_order:
            cols, gain, ext = gather[i]
            ui = gain @ y_all[cols] + ext @ uk
            u_all[in_sl[i]] = ui
            xi = x[st_sl[i]]
            if lti[i]:
                _, _, c, d = mats[i]
                y_all[out_sl[i]] = c @ xi + d @ ui
            else:
                y_all[out_sl[i]] = blocks[i]._out(t, xi, ui)
        for i in self._state_only:
            cols, gain, ext = gather[i]
            u_all[in_sl[i]] = gain @ y_all[cols] + ext @ uk
        x_next = np.empty_like(x)
        for i in self.order:
            if blocks[i].nstates:
                xi = x[st_sl[i]]
                ui = u_all[in_sl[i]]
                if lti[i]:
                    a, b, _, _ = mats[i]
                    x_next[st_sl[i]] = a @ xi + b @ ui
                else:
                    x_next[st_sl[i]] = blocks[i]._rhs(t, xi, ui)
        return self._out_map @ np.concatenate([y_all, u_all]), x_next

    def simulate(self, u: np.ndarray, x0: np.ndarray | None = None) -> np.ndarray:
        """Outputs (n_outputs, N) for inputs ``u`` (n_inputs, N), from ``x0`` (default 0)."""
        u = np.atleast_2d(np.asarray(u, float))
        n = u.shape[1]
        x = self.initial_state() if x0 is None else np.array(x0, float)
        out = np.empty((len(self.output_labels), n))
        for k in range(n):
            out[:, k], x = self.step(k * self.dt, x, u[:, k])
        return out
