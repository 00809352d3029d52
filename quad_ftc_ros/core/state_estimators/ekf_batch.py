"""The inertial EKF (``ekf``) of a batch of vehicles (``InertialEkf`` with an initial state of
shape (12, B) builds one): each vehicle's numbers are those of its own InertialEkf to rounding
(tested to 1e-9), at a fraction of the cost per vehicle.

The filter is the one derived in docs/STATE_ESTIMATION.md, its arithmetic the scalar filter's
(core/state_estimators/kernels.py, looped over the vehicles); its bookkeeping differs:
- the history is a ring of arrays (C, B, ...) per field, each vehicle's in time order from
  its ``start``;
- a fusion's correction is carried at once to every state after the pose (kernels.carry),
  from each state to the next by the transition stored in the next. The scalar filter
  carries it to the newest at once, by the product of the transitions, and to the others
  when a later pose lands on them; no correction is computed from a state that has not had
  the ones before it, so the numbers are equal to rounding.
The common step (one interval of samples, a pose landing on a state) runs over the vehicles
at once; what is rare (a pose between two states, the first pose, a carried covariance that
fails its check) runs on the few vehicles concerned, through the same functions.
"""

from __future__ import annotations

import math

import numpy as np

from quad_ftc_ros.core.frames import euler_rates_to_body_rates, rotation_matrix
from quad_ftc_ros.core.sensor_suite import ImuSample, MocapSample, SampleBatch
from quad_ftc_ros.core.state_estimators import kernels
from quad_ftc_ros.core.state_estimators.base import StateEstimate
from quad_ftc_ros.core.timebase import NS_PER_S, seconds_to_ns

I15 = np.eye(15)
NO_STAMP = np.iinfo(np.int64).max
# pose warnings by code (0: none)
POSE_WARNINGS = (None, 'mocap_frozen', 'mocap_late', 'mocap_rejected')
FROZEN, LATE, REJECTED = 1, 2, 3


class Nodes:
    """States of the filter for S vehicles (one each): stamp (S,) [ns], p v bg ba (S, 3),
    r (S, 3, 3), cov (S, 15, 15), the transition from the state before (phi (S, 9, 15): its
    nine moving rows; the bias rows are the identity's), and the samples that led there:
    their stamps (S, N) [ns], gyro and accel (S, N, 6), how many (S,)."""

    FIELDS = ('stamp', 'p', 'v', 'r', 'bg', 'ba', 'cov', 'phi', 'sst', 'sdat', 'scnt')
    __slots__ = FIELDS
    STATE = ('stamp', 'p', 'v', 'r', 'bg', 'ba', 'cov')    # what a propagation starts from
    MOVED = ('p', 'v', 'r', 'bg', 'ba', 'cov')             # what a correction moves

    def __init__(self, **fields) -> None:
        for name in self.FIELDS:
            setattr(self, name, fields.get(name))      # (None: a field not read)

    def replaced(self, **fields) -> 'Nodes':
        return Nodes(**{name: fields.get(name, getattr(self, name)) for name in self.FIELDS})

    def take(self, rows) -> 'Nodes':
        """The states of ``rows`` (indices into S, ascending): these states when it is all
        of them."""
        if len(rows) == len(self.stamp if self.stamp is not None else self.cov):
            return self
        return Nodes(**{name: None if value is None else value[rows]
                        for name in self.FIELDS for value in (getattr(self, name),)})


def _quaternion_matrices(quat: np.ndarray) -> np.ndarray:
    """Rotation matrices (S, 3, 3) of quaternions (S, 4) xyzw, through the Euler angles as
    ``ekf._quaternion_matrix``."""
    x, y, z, w = quat.T
    roll = np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2.0 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    rows = rotation_matrix(roll, pitch, yaw, np)
    return np.stack([np.stack(row, axis=-1) for row in rows], axis=-2)


class RepeatWatches:
    """``ekf.RepeatWatch`` of each vehicle, as arrays."""

    def __init__(self, vehicles: int, channels: int, threshold: float, weight: float) -> None:
        self.threshold, self.weight = threshold, weight
        self.previous = np.zeros((vehicles, channels))
        self.seen = np.zeros(vehicles, dtype=bool)
        self.change = np.zeros(vehicles)

    def frozen(self, rows, values: np.ndarray) -> np.ndarray:
        """Take a sample of each vehicle of ``rows`` (ascending); True where it is frozen."""
        if len(rows) == len(self.seen):
            rows = slice(None)
        previous, seen, change = self.previous[rows], self.seen[rows], self.change[rows]
        step = np.max(np.abs(values - previous), axis=1)
        repeat = step == 0.0
        frozen = seen & repeat & (change > self.threshold)
        self.change[rows] = np.where(seen & ~repeat, change + self.weight * (step - change),
                                     change)
        self.previous[rows], self.seen[rows] = values, True
        return frozen


class InertialEkfBatch:
    """The ``ekf`` of B vehicles (the module): ``update(stamp, imu, mocap)``, with the step's
    samples as SampleBatches (or a list of samples per vehicle each), returns the states and
    std as (12, B) and the warnings as one tuple per vehicle."""

    def __init__(self, vehicle, params, *, control_rate: float, initial_state,
                 repeat_weight: float) -> None:
        self.params = params
        self.gravity = -vehicle.gravity            # [m/s^2] along world z
        self.repeat_weight = repeat_weight
        self.initial_state = np.asarray(initial_state, dtype=float)
        self.vehicles = self.initial_state.shape[1]
        prm = self.params
        self.mocap_noise, self.noise_by_sq, self.noise_by_span = kernels.noises(prm)
        self.history_ns = seconds_to_ns(prm.history)
        self.mocap_timeout_ns = seconds_to_ns(prm.mocap_timeout)
        self.imu_timeout_ns = seconds_to_ns(prm.imu_timeout)
        # one state a step over the history, the one before it and a few poses between
        # (more are made room for when needed)
        self.capacity = int(math.ceil(prm.history * control_rate)) + 4
        self.per_node = 1
        kernels.warm(batch=True)
        self.reset()

    def reset(self) -> None:
        prm, n = self.params, self.vehicles
        x, vx, y, vy, z, vz, roll, droll, pitch, dpitch, yaw, dyaw = self.initial_state
        self._allocate(self.capacity, self.per_node)
        self.start = np.zeros(n, dtype=np.int64)
        self.count = np.ones(n, dtype=np.int64)
        cov = np.diag([prm.initial_position_std ** 2] * 3 + [prm.initial_velocity_std ** 2] * 3
                      + [prm.initial_attitude_std ** 2] * 3
                      + [prm.initial_gyro_bias_std ** 2] * 3
                      + [prm.initial_accel_bias_std ** 2] * 3)
        rows = rotation_matrix(roll, pitch, yaw, np)
        self._put(np.arange(n), np.zeros(n, dtype=np.int64), Nodes(
            stamp=np.zeros(n, dtype=np.int64), p=np.stack([x, y, z], axis=-1),
            v=np.stack([vx, vy, vz], axis=-1),
            r=np.stack([np.stack(row, axis=-1) for row in rows], axis=-2),
            bg=np.zeros((n, 3)), ba=np.zeros((n, 3)), cov=np.repeat(cov[None], n, 0),
            phi=np.repeat(I15[None, :9], n, 0), sst=np.zeros((n, self.per_node), dtype=np.int64),
            sdat=np.zeros((n, self.per_node, 6)), scnt=np.zeros(n, dtype=np.int64)))
        self.rates = np.stack(euler_rates_to_body_rates(roll, pitch, (droll, dpitch, dyaw), np),
                              axis=-1)
        weight = self.repeat_weight
        self.imu_repeats = RepeatWatches(n, 6, prm.frozen_change, weight)
        self.pose_repeats = RepeatWatches(n, 7, prm.frozen_change, weight)
        self.fused = np.zeros(n, dtype=bool)
        self.fused_at = np.zeros(n, dtype=np.int64)
        self.started_at: int | None = None
        self.imu_frozen = np.zeros(n, dtype=bool)     # held until a sample is used
        self.pose_warning = np.zeros(n, dtype=np.int8)  # held until a pose is fused

    # -- the ring ------------------------------------------------------------------------------
    def _allocate(self, capacity: int, per_node: int) -> None:
        # slot first: the states of one slot, which the vehicles mostly share, are contiguous
        n = self.vehicles
        self.capacity, self.per_node = capacity, per_node
        self.ring = {'stamp': np.zeros((capacity, n), dtype=np.int64),
                     'p': np.zeros((capacity, n, 3)), 'v': np.zeros((capacity, n, 3)),
                     'r': np.zeros((capacity, n, 3, 3)), 'bg': np.zeros((capacity, n, 3)),
                     'ba': np.zeros((capacity, n, 3)), 'cov': np.zeros((capacity, n, 15, 15)),
                     'phi': np.zeros((capacity, n, 9, 15)),
                     'sst': np.zeros((capacity, n, per_node), dtype=np.int64),
                     'sdat': np.zeros((capacity, n, per_node, 6)),
                     'scnt': np.zeros((capacity, n), dtype=np.int64)}

    def _grow(self, capacity: int, per_node: int) -> None:
        """Room for ``capacity`` states of ``per_node`` samples each, in time order from 0."""
        capacity, per_node = max(capacity, self.capacity), max(per_node, self.per_node)
        everyone = np.arange(self.vehicles)
        most = int(self.count.max())
        old = [self._get(everyone, np.minimum(i, self.count - 1)) for i in range(most)]
        counts = self.count.copy()
        self._allocate(capacity, per_node)
        self.start = np.zeros(self.vehicles, dtype=np.int64)
        for i, nodes in enumerate(old):
            rows = np.flatnonzero(i < counts)
            self._put(rows, np.full(len(rows), i), nodes.take(rows))
        self.count = counts

    def _where(self, rows, i):
        """The ring's index of the i-th states (logical, per row) of the vehicles ``rows``:
        one slot when all the vehicles are there (the common step: a plain slice)."""
        slots = self._slot(rows, i)
        if (len(rows) == self.vehicles and slots.min() == slots.max()
                and (len(rows) < 2 or (rows[1:] > rows[:-1]).all())):     # (in order)
            return int(slots[0])
        return slots, rows

    def _slot(self, rows, i) -> np.ndarray:
        return (self.start[rows] + i) % self.capacity

    def _get(self, rows, i, fields=Nodes.FIELDS, *, read=False) -> Nodes:
        """The i-th states (logical, per row) of the vehicles ``rows``: their ``fields``;
        ``read``: only read before those states are written again (the ring's own arrays
        then, where the states are one slot: no copy)."""
        where = self._where(rows, i)
        return Nodes(**{name: self.ring[name][where].copy()
                        if isinstance(where, int) and not read else self.ring[name][where]
                        for name in fields})

    def _put(self, rows, i, nodes: Nodes) -> None:
        """Write the fields ``nodes`` has over the i-th states of the vehicles ``rows``."""
        width = 0 if nodes.sst is None else nodes.sst.shape[1]
        if width > self.per_node:
            self._grow(self.capacity, width)
        where = self._where(rows, i)
        for name in Nodes.FIELDS:
            value = getattr(nodes, name)
            if value is None:
                continue
            if name in ('sst', 'sdat'):
                target = self.ring[name][where]
                if isinstance(where, int):
                    target[:, :width] = value
                else:
                    self.ring[name][where + (slice(0, width),)] = value
            else:
                self.ring[name][where] = value

    def _next(self, rows):
        """The ring's index of the states the vehicles ``rows`` append next (``_where``), room
        made for them first."""
        if len(rows) and int(self.count[rows].max()) >= self.capacity:
            self._grow(2 * self.capacity, self.per_node)
        return self._where(rows, self.count[rows])

    def _append(self, rows, nodes: Nodes) -> None:
        self._next(rows)
        self._put(rows, self.count[rows], nodes)
        self.count[rows] += 1

    def _insert(self, b: int, i: int, node: Nodes) -> None:
        """Vehicle b's state ``node`` (one row) at logical position i, the later ones moved
        one on (a pose fused between two states: rare)."""
        if int(self.count[b]) >= self.capacity:
            self._grow(2 * self.capacity, self.per_node)
        rows = np.array([b])
        for j in range(int(self.count[b]) - 1, i - 1, -1):
            self._put(rows, np.array([j + 1]), self._get(rows, np.array([j])))
        self._put(rows, np.array([i]), node)
        self.count[b] += 1

    # -- propagation ---------------------------------------------------------------------------
    def _interval(self, start: Nodes, sst, sdat, scnt, end, into: int | None = None) -> Nodes:
        """``ekf.InertialEkf._interval`` for each row (kernels.interval): ``start``
        propagated through its samples (stamps sst (S, N), data sdat (S, N, 6), the first
        scnt (S,) of them) to ``end`` (S,). ``into``: the ring's slot whose covariance and
        transition it is (every vehicle's), written there in place."""
        rows = len(scnt)
        if into is None:
            phi, cov = np.empty((rows, 9, 15)), np.empty((rows, 15, 15))
        else:       # (a fresh array per step is memory no cache holds: cold pages each time)
            phi, cov = self.ring['phi'][into], self.ring['cov'][into]
        p, v, r = np.empty((rows, 3)), np.empty((rows, 3)), np.empty((rows, 3, 3))
        end = np.asarray(end, dtype=np.int64)
        kernels.intervals(sst, sdat, scnt, start.stamp, end, start.p, start.v, start.r,
                          start.bg, start.ba, start.cov, self.gravity, self.noise_by_sq,
                          self.noise_by_span, p, v, r, phi, cov)
        return Nodes(stamp=end, p=p, v=v, r=r, bg=start.bg, ba=start.ba, cov=cov, phi=phi,
                     sst=sst, sdat=sdat, scnt=scnt)

    def _add_imu(self, sst, sdat, scnt) -> None:
        """``InertialEkf._add_imu`` for every vehicle: the step's samples (stamps sst (B, N),
        data sdat (B, N, 6), the first scnt of each row) taken unless already used or frozen."""
        everyone = np.arange(self.vehicles)
        newest = self.ring['stamp'][self._slot(everyone, self.count - 1), everyone]
        used = np.zeros(sst.shape, dtype=bool)
        watch = self.imu_repeats
        kernels.imu_taken(sst, sdat, scnt, newest, watch.previous, watch.seen, watch.change,
                          watch.threshold, watch.weight, used, self.imu_frozen)
        rows = np.flatnonzero(used.any(axis=1))
        if not len(rows):
            return
        count = used[rows].sum(axis=1)
        if (used[rows].all(axis=1)).all():
            sst_used, sdat_used = sst[rows], sdat[rows]
        else:         # the samples used, first in each row, in order
            order = np.argsort(~used[rows], axis=1, kind='stable')
            sst_used = np.take_along_axis(sst[rows], order, 1)
            sdat_used = np.take_along_axis(sdat[rows], order[..., None], 1)
        end = sst_used[np.arange(len(rows)), count - 1]
        start = self._get(rows, self.count[rows] - 1, Nodes.STATE, read=True)
        into = self._next(rows)
        self._append(rows, self._interval(start, sst_used, sdat_used, count, end,
                                          into if isinstance(into, int) else None))

    def _propagated(self, rows, start: Nodes, first: np.ndarray) -> None:
        """The states of ``rows`` from logical position ``first`` on propagated again from
        ``start`` through their samples (``InertialEkf._propagated``)."""
        node = start
        position = first.copy()
        rows = np.asarray(rows)
        while len(rows):
            going = position < self.count[rows]
            rows, position, node = rows[going], position[going], node.take(np.flatnonzero(going))
            if not len(rows):
                return
            later = self._get(rows, position, ('stamp', 'sst', 'sdat', 'scnt'))
            node = self._interval(node, later.sst, later.sdat, later.scnt, later.stamp)
            self._put(rows, position, node)
            position = position + 1

    # -- mocap ---------------------------------------------------------------------------------
    def _fuse(self, node: Nodes, position, quat, gate) -> tuple[Nodes, np.ndarray]:
        """``InertialEkf._fuse`` for each row (kernels.fuse): the states with the poses
        fused, and where the gate accepted them."""
        n = len(position)
        fused = Nodes(p=np.empty((n, 3)), v=np.empty((n, 3)), r=np.empty((n, 3, 3)),
                      bg=np.empty((n, 3)), ba=np.empty((n, 3)), cov=np.empty((n, 15, 15)))
        nis = np.empty(n)
        kernels.fuse_each(np.ascontiguousarray(position), _quaternion_matrices(quat),
                          self.mocap_noise, node.p, node.v, node.r, node.bg, node.ba, node.cov,
                          fused.p, fused.v, fused.r, fused.bg, fused.ba, fused.cov, nis)
        accepted = ~(gate & (self.params.gate > 0.0) & (nis > self.params.gate))
        return node.replaced(**{name: getattr(fused, name) for name in Nodes.MOVED}), accepted

    @staticmethod
    def _holds(cov: np.ndarray) -> np.ndarray:
        """Where a carried covariance (S, 15, 15) is still one (finite, positive definite)."""
        held = np.empty(len(cov), dtype=bool)
        kernels.holds_each(cov, held)
        return held

    def _add_poses(self, rows, stamp, position, quat) -> None:
        """One pose for each vehicle of ``rows`` (``InertialEkf._add_pose``); sets their
        pose warnings."""
        frozen = self.pose_repeats.frozen(rows, np.concatenate([position, quat], axis=1))
        self.pose_warning[rows[frozen]] = FROZEN
        late = ~frozen & (stamp < self.ring['stamp'][self.start[rows], rows])
        self.pose_warning[rows[late]] = LATE
        go = np.flatnonzero(~(frozen | late))
        rows, stamp, position, quat = rows[go], stamp[go], position[go], quat[go]
        if not len(rows):
            return
        i = self.count[rows] - 1        # the newest state at or before (poses are recent)
        while True:
            after = self.ring['stamp'][self._slot(rows, i), rows] > stamp
            if not after.any():
                break
            i = i - after
        base = self._get(rows, i, Nodes.STATE)
        first_pose = ~self.fused[rows]
        if first_pose.any():          # the first pose places the prior (a rig's start)
            base.p = np.where(first_pose[:, None], position, base.p)
            base.r = np.where(first_pose[:, None, None], _quaternion_matrices(quat), base.r)
            aligned = np.flatnonzero(first_pose)
            self._put(rows[aligned], i[aligned], base.take(aligned))
        between = (i + 1 < self.count[rows]) & (stamp > base.stamp)
        first = np.zeros((len(rows), 9, 15))
        if between.any():   # to the pose's time through the samples up to it (the last spans)
            rest = self._get(rows, i, ('phi', 'sst', 'sdat', 'scnt'))  # (the fusion joins)
            base.phi, base.sst, base.sdat, base.scnt = rest.phi, rest.sst, rest.sdat, rest.scnt
            inside = np.flatnonzero(between)
            nxt = self._get(rows[inside], i[inside] + 1)
            cut = np.argmax(nxt.sst >= stamp[inside, None], axis=1)
            kept = np.arange(nxt.sst.shape[1]) <= cut[:, None]
            part = self._interval(base.take(inside), nxt.sst, nxt.sdat,
                                  np.minimum(nxt.scnt, cut + 1), stamp[inside])
            # (the state at the pose keeps the samples up to it, as the scalar filter's)
            part.sst, part.sdat = np.where(kept, nxt.sst, 0), np.where(kept[..., None],
                                                                        nxt.sdat, 0.0)
            part.scnt = np.minimum(nxt.scnt, cut + 1)
            first[inside] = self._interval(part, nxt.sst, nxt.sdat, nxt.scnt, nxt.stamp).phi
            for name in Nodes.FIELDS:
                value = getattr(base, name).copy()
                value[inside] = getattr(part, name)
                setattr(base, name, value)
        last_fix = np.where(self.fused[rows], self.fused_at[rows], self.started_at)
        lost = stamp - last_fix > self.mocap_timeout_ns
        fused, accepted = self._fuse(base, position, quat, ~lost)
        self.pose_warning[rows] = np.where(accepted, 0, REJECTED)
        keep = np.flatnonzero(accepted)
        if not len(keep):
            return
        rows, i, stamp, base, fused = rows[keep], i[keep], stamp[keep], base.take(keep), \
            fused.take(keep)
        between, first_pose, first = between[keep], first_pose[keep], first[keep]
        self.fused[rows], self.fused_at[rows] = True, stamp
        # the fusion joins the history at the pose's time between two states (the next one
        # then reached from it by ``first``), or takes the place of the state it landed on
        on = np.flatnonzero(~between)
        self._put(rows[on], i[on], fused.take(on))
        for s in np.flatnonzero(between):
            b = int(rows[s])
            self._insert(b, int(i[s]) + 1, fused.take([s]))
            self._put(np.array([b]), np.array([i[s] + 2]), Nodes(phi=first[[s]]))
        after = np.where(between, i + 2, i + 1)      # the states after the fusion
        anew = np.flatnonzero(first_pose)
        if len(anew):     # (a jump of the prior is not small: propagated again)
            self._propagated(rows[anew], fused.take(anew), after[anew])
        carry = np.flatnonzero(~first_pose & (after < self.count[rows]))
        if len(carry):
            self._corrected(rows[carry], base.take(carry), fused.take(carry), after[carry])

    def _corrected(self, rows, base: Nodes, fused: Nodes, after) -> None:
        """``InertialEkf._corrected`` for each row, the correction carried to every state
        from logical position ``after`` on (kernels.carry, in the ring), the newest checked."""
        dx = np.empty((len(rows), 15))
        kernels.errors(base.p, base.v, base.r, base.bg, base.ba, fused.p, fused.v, fused.r,
                       fused.bg, fused.ba, dx)
        change = fused.cov - base.cov
        newest = np.empty((len(rows), 15, 15))
        ring = self.ring
        kernels.carry(ring['p'], ring['v'], ring['r'], ring['bg'], ring['ba'], ring['cov'],
                      ring['phi'], self.start, rows, after, self.count[rows] - 1, dx, change,
                      newest)
        bad = np.flatnonzero(~self._holds(newest))
        if len(bad):
            # The carry is first order in each sample's dt: across a long gap between
            # samples it can take away more than the covariance holds. The states after are
            # then propagated again from the fusion, as for the first pose (every field of
            # theirs written anew).
            self._propagated(rows[bad], fused.take(bad), after[bad])

    # -- the step ------------------------------------------------------------------------------
    def update(self, stamp_ns: int, imu: list, mocap: list) -> StateEstimate:
        if self.started_at is None:       # the prior describes the first step's stamp
            self.started_at = stamp_ns
            self.ring['stamp'][self.start, np.arange(self.vehicles)] = stamp_ns
        if not isinstance(imu, SampleBatch):             # lists of samples per vehicle
            imu, mocap = SampleBatch.of(imu, ImuSample), SampleBatch.of(mocap, MocapSample)
        self._add_imu(imu.stamps, imu.data, imu.counts)
        for m in range(int(mocap.counts.max(initial=0))):
            rows = np.flatnonzero(mocap.counts > m)
            self._add_poses(rows, mocap.stamps[rows, m], mocap.data[rows, m, :3],
                            mocap.data[rows, m, 3:])
        everyone = np.arange(self.vehicles)
        oldest = stamp_ns - self.history_ns
        stamps = self.ring['stamp']
        while True:    # drop the oldest state while the next is at or before the history's start
            drop = (self.count > 1) & (stamps[(self.start + 1) % self.capacity, everyone]
                                       <= oldest)
            if not drop.any():
                break
            self.start = (self.start + drop) % self.capacity
            self.count = self.count - drop
        last_fix = np.where(self.fused, self.fused_at, self.started_at)
        slot = self._slot(everyone, self.count - 1)
        newest = stamps[slot, everyone]
        codes = (self.imu_frozen.astype(np.int64)
                 + 2 * (stamp_ns - newest > self.imu_timeout_ns)
                 + 4 * self.pose_warning.astype(np.int64)
                 + 16 * (stamp_ns - last_fix > self.mocap_timeout_ns))
        state, std = np.empty((12, self.vehicles)), np.empty((12, self.vehicles))
        ring, prm = self.ring, self.params
        kernels.estimates(ring['p'], ring['v'], ring['r'], ring['bg'], ring['cov'], ring['sdat'],
                          ring['scnt'], slot, (stamp_ns - newest) / NS_PER_S, self.rates,
                          prm.gyro_noise, prm.lost_accel, prm.lost_angular_accel, state, std)
        return StateEstimate(state, std, [WARNINGS[code] for code in codes.tolist()])


def _warnings(code: int) -> tuple[str, ...]:
    names = {'imu_frozen' if code & 1 else None, 'imu_lost' if code & 2 else None,
             POSE_WARNINGS[(code >> 2) & 3], 'mocap_lost' if code & 16 else None}
    return tuple(sorted(name for name in names if name))


WARNINGS = [_warnings(code) for code in range(32)]
