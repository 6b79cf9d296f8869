"""All MPI data movement of pisph: slabs along x, migration, halos, reductions, gathers.

Each rank owns the particles whose x lies in its slab [cut_r, cut_{r+1}); the
local arrays hold the owned particles first and the halo (copies of the
neighbouring ranks' particles within `halo_width` of the slab edges) after
them, each with its global id. Slabs are cut for equal particle counts and
re-cut when the imbalance grows past `rebalance_threshold` (2 %: the water a solitary wave
carries across a cut is a few per cent of the particles, which a 10 % threshold never re-cut; a re-cut
costs one migration and one AMG set-up, the imbalance a share of every step). On one rank every
call returns at once, so the Python API runs without mpirun.
"""
from __future__ import annotations

import numpy as np
from mpi4py import MPI

from .particles import Particles

LEFT, RIGHT = 0, 1


class Decomposition:
    """The ranks' slabs of the particles along x, and the collective operations on them."""

    def __init__(self, comm: MPI.Comm | None = None, rebalance_threshold: float = 0.02,
                 period: float | None = None) -> None:
        self.comm = comm if comm is not None else MPI.COMM_WORLD
        self.rank = self.comm.Get_rank()
        self.size = self.comm.Get_size()
        self.rebalance_threshold = rebalance_threshold
        self.period = period  # x-period of a periodic domain [0, period), or None
        self.cuts = np.array([-np.inf, np.inf])
        if period:
            self.neighbours = ((self.rank - 1) % self.size, (self.rank + 1) % self.size)
        else:
            self.neighbours = (self.rank - 1 if self.rank > 0 else MPI.PROC_NULL,
                               self.rank + 1 if self.rank < self.size - 1 else MPI.PROC_NULL)
        # x offsets of halo copies that come across the periodic boundary: from the left neighbour
        # (the last rank, seen from rank 0) and from the right one (rank 0, seen from the last rank).
        self._x_offset = ((-period if period and self.rank == 0 else 0.0),
                          (period if period and self.rank == self.size - 1 else 0.0))
        self._send = (np.zeros(0, np.int64), np.zeros(0, np.int64))
        self._recv_counts = (0, 0)
        self.n_owned = 0
        self.moved = False  # whether the last migrate() moved any particle
        self.band = 0.0  # how far past its cut an owned particle may go before it migrates [m]
        self.rebalances = 0  # how often the slabs were re-cut

    @property
    def serial(self) -> bool:
        return self.size == 1

    @property
    def trivial(self) -> bool:
        """One rank and no periodic images: halos and migration are empty."""
        return self.size == 1 and not self.period

    # -- reductions -------------------------------------------------------------------
    def max(self, value: float) -> float:
        return value if self.serial else self.comm.allreduce(value, op=MPI.MAX)

    def min(self, value: float) -> float:
        return value if self.serial else self.comm.allreduce(value, op=MPI.MIN)

    def sum(self, value):
        return value if self.serial else self.comm.allreduce(value, op=MPI.SUM)

    def sum_each(self, values) -> np.ndarray:
        """Element-wise sums of several scalars over the ranks, in one reduction."""
        return self._reduce_each(values, MPI.SUM)

    def max_each(self, values) -> np.ndarray:
        """Element-wise maxima of several scalars over the ranks, in one reduction."""
        return self._reduce_each(values, MPI.MAX)

    def _reduce_each(self, values, op) -> np.ndarray:
        buffer = np.array(values, dtype=np.float64)
        if not self.serial:
            self.comm.Allreduce(MPI.IN_PLACE, buffer, op=op)
        return buffer

    def allgather(self, value) -> list:
        """Every rank's `value`, in rank order."""
        return [value] if self.serial else self.comm.allgather(value)

    def row_offset(self, n_owned: int) -> int:
        """First global row of this rank: exclusive scan of the owned counts."""
        if self.serial:
            return 0
        offset = self.comm.exscan(n_owned)
        return 0 if offset is None else offset

    def gather(self, arrays: dict[str, np.ndarray]) -> dict[str, np.ndarray] | None:
        """Owned arrays of every rank concatenated on rank 0 (None elsewhere)."""
        if self.serial:
            return arrays
        parts = self.comm.gather(arrays, root=0)
        if self.rank != 0:
            return None
        return {name: np.concatenate([part[name] for part in parts]) for name in arrays}

    def agree_on_failure(self, message: str | None) -> str | None:
        """Collective: the first failure message of any rank, or None when all ranks are fine."""
        if self.serial:
            return message
        messages = self.comm.allgather(message)
        return next((m for m in messages if m is not None), None)

    def abort(self, message: str) -> None:
        """End every rank now, after saying why on this one (for failures the others cannot see)."""
        import sys
        print(message, file=sys.stderr, flush=True)
        self.comm.Abort(1)

    # -- slabs --------------------------------------------------------------------------
    def distribute(self, everything: Particles) -> Particles:
        """Cut slabs for equal particle counts and keep this rank's (every rank holds `everything`)."""
        if self.serial:
            self.n_owned = len(everything)
            return everything
        self.cuts = self._cuts_for(np.sort(everything.x))
        mine = (everything.x >= self.cuts[self.rank]) & (everything.x < self.cuts[self.rank + 1])
        owned = everything.take(mine)
        self.n_owned = len(owned)
        return owned

    def _cuts_for(self, sorted_x: np.ndarray) -> np.ndarray:
        n = sorted_x.size
        inner = [sorted_x[min(n - 1, (n * k) // self.size)] for k in range(1, self.size)]
        return np.array([-np.inf, *inner, np.inf])

    def imbalance(self, n_owned: int) -> float:
        """Largest owned count over the mean, minus one."""
        counts = self.comm.allgather(n_owned)
        return max(counts) / (sum(counts) / len(counts)) - 1.0

    def rebalance(self, owned: Particles) -> Particles:
        """Re-cut the slabs for equal counts when the imbalance exceeds the threshold, then migrate."""
        if self.serial or self.imbalance(len(owned)) <= self.rebalance_threshold:
            return owned
        # The cuts from the global sorted x, by gathering a regular sample of each rank's x.
        sample = np.sort(owned.x)[:: max(1, len(owned) // 2000)]
        weights = len(owned) / max(sample.size, 1)
        pieces = self.comm.allgather((sample, weights))
        xs = np.concatenate([np.repeat(s, int(round(w))) for s, w in pieces if s.size])
        self.cuts = self._cuts_for(np.sort(xs))
        self.rebalances += 1
        moved_before = self.moved  # a migration just before this one still counts
        owned = self.migrate(owned, max_hops=self.size)
        self.moved = self.moved or moved_before
        return owned

    def migrate(self, owned: Particles, max_hops: int = 1) -> Particles:
        """Once any particle has left its slab by more than `self.band`, every particle outside its slab goes
        to its owner (owned particles only in, out); in a periodic domain, x is first wrapped into [0, period).

        Every migration renumbers the unknowns and costs a new AMG set-up: the band keeps a particle jittering
        about a cut on one rank, and migrating everyone past a cut at once, not only the one past the band,
        lets a flow across a cut (a wave passing) migrate once per band's travel instead of every step. Halos
        are `band` wider to match."""
        self.moved = False
        if self.period:
            np.mod(owned.x, self.period, out=owned.x)
        if self.serial:
            self.n_owned = len(owned)
            return owned
        for _ in range(max_hops):
            lo, hi = self.cuts[self.rank], self.cuts[self.rank + 1]
            beyond = (owned.x < lo - self.band) | (owned.x >= hi + self.band)
            if self.comm.allreduce(int(beyond.any()), op=MPI.MAX) == 0:
                break
            owner = np.searchsorted(self.cuts, owned.x, side="right") - 1
            if self.period:  # the short way round the ring
                ahead = (owner - self.rank) % self.size
                go_left, go_right = ahead > self.size // 2, (ahead > 0) & (ahead <= self.size // 2)
            else:
                go_left, go_right = owner < self.rank, owner > self.rank
            self.moved = True
            stay = owned.take(~(go_left | go_right))
            from_right = self._shift(owned.take(go_left), LEFT)
            from_left = self._shift(owned.take(go_right), RIGHT)
            owned = Particles.concatenate([stay, from_left, from_right])
        self.n_owned = len(owned)
        return owned

    def _shift(self, outgoing: Particles, direction: int) -> Particles:
        """Send `outgoing` to the neighbour in `direction`, return what the other neighbour sent."""
        dest = self.neighbours[direction]
        source = self.neighbours[1 - direction]
        if dest == self.rank and source == self.rank:
            return outgoing.take(slice(None))
        received = self.comm.sendrecv(outgoing.arrays(), dest=dest, source=source)
        return Particles(**received) if received is not None else Particles.empty(0)

    def _swap(self, outgoing: np.ndarray, direction: int, incoming: np.ndarray) -> None:
        dest = self.neighbours[direction]
        source = self.neighbours[1 - direction]
        if dest == self.rank and source == self.rank:
            incoming[:] = outgoing
            return
        self.comm.Sendrecv(outgoing, dest=dest, recvbuf=incoming, source=source)

    # -- halos ----------------------------------------------------------------------------
    def build_halo(self, owned: Particles, width: float) -> Particles:
        """Owned particles followed by copies of the neighbours' particles within `width` of the slab edges."""
        self.n_owned = len(owned)
        if self.trivial:
            return owned
        lo, hi = self.cuts[self.rank], self.cuts[self.rank + 1]
        if self.period:
            lo, hi = max(lo, 0.0), min(hi, self.period)
        if hi - lo < width and np.isfinite(hi - lo):
            from .errors import SimulationError
            if self.period and self.period < width:  # a particle would meet another one and its image at once
                raise SimulationError(f"the periodic tank ({self.period:.4g} m) is shorter than the halo width "
                                      f"{width:.4g} m (twice the neighbour radius); lengthen it or use a finer dx")
            raise SimulationError(f"rank {self.rank}: slab [{lo:.4g}, {hi:.4g}) is narrower than the halo "
                                  f"width {width:.4g} m; use fewer ranks or a finer dx")
        width += self.band
        send_left = np.flatnonzero(owned.x < lo + width)
        send_right = np.flatnonzero(owned.x >= hi - width)
        self._send = (send_left, send_right)
        from_right = self._shift(owned.take(send_left), LEFT)
        from_left = self._shift(owned.take(send_right), RIGHT)
        self._recv_counts = (len(from_left), len(from_right))
        from_left.x += self._x_offset[LEFT]
        from_right.x += self._x_offset[RIGHT]
        return Particles.concatenate([owned, from_left, from_right])

    def update_halo(self, *arrays: np.ndarray) -> None:
        """Refresh the halo entries of per-particle arrays (owned values sent to the neighbours), in place.

        All the arrays go in one message each way, as the rows of one float64 block (bool, int8 and
        the int64 rows and ids below 2^53 survive it exactly): each exchange is a point where a rank
        waits for the other, so a step has as few as its data allow."""
        if self.trivial or not arrays:
            return
        n = self.n_owned
        n_left, n_right = self._recv_counts
        from_left = np.empty((len(arrays), n_left))
        from_right = np.empty((len(arrays), n_right))
        for direction, incoming in ((LEFT, from_right), (RIGHT, from_left)):
            send = self._send[direction]
            block = np.empty((len(arrays), send.size))
            for row, array in zip(block, arrays):
                row[:] = array[send]
            self._swap(block, direction, incoming)
        for array, left, right in zip(arrays, from_left, from_right):
            array[n:n + n_left] = left
            array[n + n_left:n + n_left + n_right] = right

    def update_halo_positions(self, x: np.ndarray, *arrays: np.ndarray) -> None:
        """`update_halo` of x positions and other arrays: periodic images keep their offset of one period."""
        self.update_halo(x, *arrays)
        if self.period and not self.trivial:
            n, (n_left, n_right) = self.n_owned, self._recv_counts
            x[n:n + n_left] += self._x_offset[LEFT]
            x[n + n_left:n + n_left + n_right] += self._x_offset[RIGHT]
