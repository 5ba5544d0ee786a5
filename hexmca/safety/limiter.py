"""The safety stage: commands that never leave Table I's limits.

Two parts, in this order, after the MCA and before the actuators:

1. :func:`guard_pose` scales the MCA's pose toward neutral (a grid search on
   the scale s in [0, 1]) until every passive joint angle and every leg
   length is within ``margin`` of its limit (the largest normalised
   displacement is at most ``1 - margin``).
2. :class:`PoseLimiter` picks the next pose so that every leg's length,
   speed and acceleration, the stopping distance to each end stop, and the
   passive joints are within limits; the command is that pose's inverse
   kinematics. At 1.5 m/s and 2 m/s^2 a leg needs 0.56 m to stop, more than
   half its stroke, so limiting position and speed alone would drive into
   the end stops.

The per-leg bounds (:func:`leg_speed_bounds`, the design of ros2_control's
joint_limits saturation): from a leg's last command ``p`` and speed ``v`` (the
backward difference of the commands) the next speed must lie in::

    [max(v - a dt, -v_max, -S(p - l_min)),  min(v + a dt, v_max, S(l_max - p))]

where S(d) is the largest speed from which braking at ``a`` per step stops
within d (:func:`hexmca.blocks.tilt.discrete_stopping_speed`). Because the
braking sequence itself satisfies the bound one step later, the interval is
never empty. :class:`LegLimiter` applies it to each leg on its own; it is
exact per leg but, once several legs saturate, its six lengths belong to no
rigid pose, which is why the stage works in pose space and keeps
:func:`limit_step` only as its last-resort fallback.

A non-finite target never becomes a command: the platform brakes and the
sample is flagged. ``np.clip`` is not used on targets (it passes NaN); every
target is checked with ``np.isfinite`` first.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hexmca.blocks.tilt import discrete_stopping_speed
from hexmca.platform import (
    ForwardKinematicsError,
    PlatformGeometry,
    default_geometry,
    forward_kinematics,
    inverse_kinematics,
)

# intervention flags (bit mask), also reported per sample
FLAG_POSE_SCALED = 1       # pose scaled toward neutral (passive joints or legs near a limit)
FLAG_SPEED = 2             # leg speed limited
FLAG_ACCEL = 4             # leg acceleration limited
FLAG_STOPPING = 8          # braking for an end stop (stopping distance)
FLAG_NONFINITE = 16        # non-finite target replaced by braking
FLAG_NAMES = {FLAG_POSE_SCALED: "pose_scaled", FLAG_SPEED: "speed", FLAG_ACCEL: "acceleration",
              FLAG_STOPPING: "stopping_distance", FLAG_NONFINITE: "non_finite"}


def _guard(geometry: PlatformGeometry, pose, margin: float):
    """:func:`guard_pose`, returning the scaled pose's full IK result (1 x ...)."""
    pose = np.asarray(pose, float)
    if not np.all(np.isfinite(pose)):
        return np.zeros(6), 0.0, inverse_kinematics(geometry, np.zeros(6))
    limit = 1.0 - margin
    ik = inverse_kinematics(geometry, pose)
    if ik.displacement[0] <= limit:
        return pose, 1.0, ik
    lo, hi = 0.0, 1.0
    for _ in range(2):
        s = np.linspace(lo, hi, 33)
        ok = inverse_kinematics(geometry, s[:, None] * pose).displacement <= limit
        k = int(np.argmin(ok)) - 1 if not ok.all() else len(s) - 1   # last ok before the first failure
        lo, hi = s[max(k, 0)], s[min(k + 1, len(s) - 1)]
    return pose * lo, float(lo), inverse_kinematics(geometry, pose * lo)


def guard_pose(geometry: PlatformGeometry, pose, margin: float = 0.02):
    """``(pose * s, s, lengths)`` with (to 1/1024) the largest s in [0, 1]
    whose normalised displacement is <= 1 - margin, and that pose's legs.

    Two vectorised IK calls: 33 scales on [0, 1], then 33 within the bracket.
    A non-finite pose gives (neutral, 0.0). The displacement along the ray
    s * pose is taken as monotone (true near neutral, where the platform lives).
    """
    guarded, s, ik = _guard(geometry, pose, margin)
    return guarded, s, ik.lengths[0]


@dataclass
class LegLimiter:
    """Per-leg length, speed and acceleration limiter with explicit state."""

    geometry: PlatformGeometry = field(default_factory=default_geometry)
    dt: float = 0.01
    # keep a hair inside the limits so round-off in a finite-difference check
    # of the commands can never read as a violation
    shrink: float = 1e-6

    def __post_init__(self):
        lim = self.geometry.limits
        s = 1.0 - self.shrink
        self.l_min = lim.leg_length_min + lim.half_stroke * self.shrink
        self.l_max = lim.leg_length_max - lim.half_stroke * self.shrink
        self.v_max = lim.leg_speed * s
        self.a_max = lim.leg_acceleration * s
        self.reset()

    def reset(self, lengths=None):
        """Start at rest at ``lengths`` (default: the neutral legs)."""
        self.p = (self.geometry.neutral_leg_lengths.copy() if lengths is None
                  else np.array(lengths, float))
        self.v = np.zeros(6)

    @property
    def state(self) -> np.ndarray:
        return np.concatenate([self.p, self.v])

    def step(self, target) -> tuple[np.ndarray, int]:
        """Next command (6,) toward ``target`` (6,) and the intervention flags."""
        p_next, v_next, flags = limit_step(self.p, self.v, np.asarray(target, float), self.dt,
                                           self.l_min, self.l_max, self.v_max, self.a_max)
        self.p, self.v = p_next, v_next
        return p_next.copy(), flags


def leg_speed_bounds(p, v, dt, l_min, l_max, v_max, a_max):
    """The interval [lo, hi] of next leg speeds allowed by the speed and
    acceleration limits and the stopping distance to each end stop, and its
    parts ``(lo_a, hi_a, s_up, s_dn)`` (acceleration bounds, stopping speeds)."""
    s_up = discrete_stopping_speed(np.maximum(l_max - p, 0.0), a_max, dt)
    s_dn = discrete_stopping_speed(np.maximum(p - l_min, 0.0), a_max, dt)
    lo_a, hi_a = v - a_max * dt, v + a_max * dt
    lo = np.maximum(np.maximum(lo_a, -v_max), -s_dn)
    hi = np.minimum(np.minimum(hi_a, v_max), s_up)
    return lo, hi, (lo_a, hi_a, s_up, s_dn)


def limit_step(p, v, target, dt, l_min, l_max, v_max, a_max):
    """One limiter step for all legs: returns (p_next, v_next, flags)."""
    flags = 0
    finite = np.isfinite(target)
    if not finite.all():
        flags |= FLAG_NONFINITE
    want = np.where(finite, (np.where(finite, target, 0.0) - p) / dt, 0.0)
    lo, hi, (lo_a, hi_a, s_up, s_dn) = leg_speed_bounds(p, v, dt, l_min, l_max, v_max, a_max)
    # infeasible only through round-off: keep the braking side of the interval
    hi = np.maximum(hi, np.minimum(lo, np.maximum(lo_a, -v_max)))
    lo = np.minimum(lo, hi)
    v_next = np.minimum(np.maximum(want, lo), hi)
    changed = v_next != want
    if np.any(changed & ((np.abs(want) > v_max) & (np.abs(v_next) >= v_max * (1 - 1e-12)))):
        flags |= FLAG_SPEED
    if np.any(changed & ((v_next == hi_a) | (v_next == lo_a))):
        flags |= FLAG_ACCEL
    if np.any(changed & ((v_next == s_up) | (v_next == -s_dn))):
        flags |= FLAG_STOPPING
    return p + v_next * dt, v_next, flags


FLAG_FALLBACK = 32         # no feasible pose: legs braked one by one (see PoseLimiter)
FLAG_NAMES[FLAG_FALLBACK] = "leg_fallback"

# preference order of the candidate pose velocities: toward the target by a
# fraction mu of the change, then braking the present pose velocity
_MU = np.concatenate([2.0 ** -np.arange(25), [0.0]])
_BRAKE = 2.0 ** -np.arange(15)   # strongest braking first: 1, 1/2, ..., 2^-14


class PoseLimiter:
    """Safety stage in pose space: the command is always the IK of a pose.

    Limiting each leg on its own (as :class:`LegLimiter` does) is exact for
    each leg but, once several legs saturate, gives six lengths that no
    rigid platform has: the actuators would fight, and the passive joints
    leave their limits (found by tests/test_safety.py). So each sample this
    stage picks the next *pose*: candidates ``q + dt qd_c``, with ``qd_c``
    moving the pose velocity toward the (guarded) target by a fraction mu, or
    braking it, are evaluated in one vectorised IK call, and the first that
    satisfies every leg's length, speed, acceleration and stopping bounds
    (those of :func:`limit_step`) and keeps the passive joints within
    ``1 - margin / 2`` now and after braking, wins. Without saturation mu = 1
    wins and the command is exactly the IK of the guarded target.

    If no candidate is feasible the legs are braked one by one
    (:func:`limit_step` toward the present legs: still within every leg
    limit) and the sample is flagged ``leg_fallback``; the test suite counts
    these.
    """

    def __init__(self, geometry: PlatformGeometry | None = None, dt: float = 0.01,
                 margin: float = 0.02, shrink: float = 1e-6):
        self.geometry = geometry or default_geometry()
        self.dt = dt
        self.margin = margin
        legs = LegLimiter(self.geometry, dt, shrink)
        self.bounds = (legs.l_min, legs.l_max, legs.v_max, legs.a_max)
        self.p0 = self.geometry.neutral_leg_lengths
        self.reset()

    def reset(self):
        self.q = np.zeros(6)
        self.qd = np.zeros(6)
        self.p = self.p0.copy()
        self.v = np.zeros(6)

    @property
    def state(self) -> np.ndarray:
        """(q, qd, p - p0, v): zero at rest at neutral."""
        return np.concatenate([self.q, self.qd, self.p - self.p0, self.v])

    @state.setter
    def state(self, x):
        x = np.asarray(x, float)
        self.q, self.qd, self.p, self.v = x[:6].copy(), x[6:12].copy(), x[12:18] + self.p0, x[18:24].copy()

    def _feasible(self, cand, q_c=None, ik=None):
        """Which candidate pose velocities (M, 6) satisfy every bound.

        ``q_c`` and ``ik`` (the candidate poses and their IK) may be passed
        when already known; by default ``q_c = q + dt * cand``."""
        l_min, l_max, _, a_max = self.bounds
        dt = self.dt
        if q_c is None:
            q_c = self.q + dt * cand
            ik = inverse_kinematics(self.geometry, q_c)
        v_c = (ik.lengths - self.p) / dt
        lo, hi, _ = leg_speed_bounds(self.p, self.v, dt, *self.bounds)
        ok = ((ik.lengths >= l_min) & (ik.lengths <= l_max) & (v_c >= lo) & (v_c <= hi)).all(axis=1)
        # passive joints now, and where braking the legs at a_max would end
        t_stop = np.abs(v_c).max(axis=1) / a_max
        # uniform braking stops within t_stop * qd / 2; twice that, for the
        # change of the leg levers along the way (measured: half was not enough)
        ahead = inverse_kinematics(self.geometry, q_c + t_stop[:, None] * cand).displacement
        now_ok = ik.displacement <= 1.0 - 0.5 * self.margin
        ahead_ok = ahead <= 1.0 - self.margin
        return ok & now_ok & ahead_ok, ik, v_c, ok & now_ok, np.where(ok, ik.displacement, np.inf), ahead

    def step(self, target) -> tuple[np.ndarray, int, float]:
        """Next leg command (6,) toward pose ``target`` (6,), flags, pose scale."""
        geometry, dt = self.geometry, self.dt
        l_min, l_max, v_max, a_max = self.bounds
        flags = 0
        target = np.asarray(target, float)
        if not np.all(np.isfinite(target)):
            flags |= FLAG_NONFINITE
        guarded, scale, guarded_ik = _guard(geometry, target, self.margin)
        if scale < 1.0:
            flags |= FLAG_POSE_SCALED
        want = (guarded - self.q) / dt
        # fast path: the (guarded) target itself, mu = 1, is feasible on almost
        # every sample; its IK is the guard's
        cand, q_c = want[None, :], guarded[None, :]
        ok, ik, v_c, now_ok, disp_now, ahead = self._feasible(cand, q_c, guarded_ik)
        if not ok[0]:
            # candidates: mu on a geometric grid (1, 1/2, ..., 2^-24, 0), then braking
            cand = np.concatenate([self.qd + _MU[:, None] * (want - self.qd),
                                   self.qd * (1.0 - _BRAKE[:, None])])
            q_c = None
            ok, ik, v_c, now_ok, disp_now, ahead = self._feasible(cand)
        if ok[0]:
            k = 0
        else:
            flags |= FLAG_SPEED | FLAG_ACCEL
            if ok.any():
                k = int(np.argmax(ok))
            elif now_ok.any():
                # none clears the passive joints after braking: of those within
                # every limit now, the one predicted to overshoot least
                k = int(np.argmin(np.where(now_ok, ahead, np.inf)))
                flags |= FLAG_STOPPING
            elif np.isfinite(disp_now).any():
                k = int(np.argmin(disp_now))      # the legs allow it; least joint displacement
                flags |= FLAG_STOPPING
            else:
                k = -1
            fine = None
            if 0 < k < len(_MU) and ok[k]:
                # refine mu between the first feasible value and the one before it
                mus = np.linspace(_MU[k], _MU[k - 1], 18)[1:-1][::-1]
                fine = self.qd + mus[:, None] * (want - self.qd)
            elif len(_MU) < k < len(cand) and flags & FLAG_STOPPING == 0:
                # braking: refine toward the next stronger fraction, so the
                # platform brakes with (nearly) all the deceleration the legs allow
                b = k - len(_MU)
                betas = np.linspace(_BRAKE[b], _BRAKE[b - 1], 18)[1:-1][::-1]
                fine = self.qd * (1.0 - betas[:, None])
            if fine is not None:
                ok2, ik2, v2, _, _, _ = self._feasible(fine)
                if ok2.any():
                    j = int(np.argmax(ok2))
                    cand, ik, v_c, k, q_c = fine, ik2, v2, j, None
        if q_c is None:
            q_c = self.q + dt * cand
        if k >= 0:
            self.q, self.qd = q_c[k], cand[k]
            self.v = v_c[k]
            self.p = ik.lengths[k].copy()
        else:
            flags |= FLAG_FALLBACK
            self.p, self.v, f = limit_step(self.p, self.v, self.p.copy(), dt, l_min, l_max, v_max, a_max)
            flags |= f
            try:   # keep the pose state consistent with the legs
                q_new = forward_kinematics(geometry, self.p, guess=self.q, tol=1e-10, max_iter=10)
                self.qd, self.q = (q_new - self.q) / dt, q_new
            except ForwardKinematicsError:
                self.qd = np.zeros(6)
        return self.p.copy(), flags, scale


def poses_of_legs(geometry: PlatformGeometry, legs, every: int = 1) -> np.ndarray:
    """The poses (M, 6) that commanded legs (N, 6) produce, every ``every``-th
    sample, by forward kinematics warm-started from the previous pose: how a
    check sees what the platform would do, independently of the limiter."""
    legs = np.asarray(legs, float)
    guess = np.zeros(6)
    poses = []
    for k in range(0, len(legs), every):
        guess = forward_kinematics(geometry, legs[k], guess=guess)
        poses.append(guess)
    return np.array(poses)


@dataclass
class SafetyReport:
    """Per-sample flags and counts of every kind of intervention."""

    flags: np.ndarray          # (N,) int bit mask
    pose_scale: np.ndarray     # (N,) scale applied by guard_pose (1 = untouched)

    def counts(self) -> dict:
        out = intervention_counts(self.flags)
        out["min_pose_scale"] = float(self.pose_scale.min()) if self.pose_scale.size else 1.0
        return out


def intervention_counts(flags) -> dict:
    """Samples per kind of intervention (:data:`FLAG_NAMES`), and ``samples``
    with any, from a per-sample bit mask."""
    flags = np.asarray(flags).astype(int)
    out = {name: int(np.count_nonzero(flags & bit)) for bit, name in FLAG_NAMES.items()}
    out["samples"] = int(np.count_nonzero(flags))
    return out


def limit_poses(geometry: PlatformGeometry, poses, dt: float, margin: float = 0.02):
    """Batch safety stage: poses (N, 6) -> commanded legs (N, 6) and a report."""
    poses = np.asarray(poses, float)
    lim = PoseLimiter(geometry, dt, margin)
    n = poses.shape[0]
    cmd = np.empty((n, 6))
    flags = np.zeros(n, dtype=int)
    scale = np.ones(n)
    for k in range(n):
        cmd[k], flags[k], scale[k] = lim.step(poses[k])
    return cmd, SafetyReport(flags, scale)


def safety_block(geometry: PlatformGeometry | None = None, dt: float = 0.01, dofs=("x", "pitch"),
                 margin: float = 0.02, name: str = "safety"):
    """The safety stage (:class:`PoseLimiter`) as a discrete-time ``NonlinearIOSystem``.

    Inputs: the MCA's pose components ``dofs`` (others 0). States: the
    limiter's pose, pose velocity, legs relative to neutral and leg speeds,
    so the zero state python-control starts from is the platform at rest at
    neutral. Outputs: ``cmd_l1..cmd_l6`` (m, the commands for the actuators,
    without a sample of delay), ``safety_flags`` (bit mask,
    :data:`FLAG_NAMES`) and ``pose_scale`` (1 = pose untouched).
    """
    import control as ct

    from hexmca.platform import AXES

    geometry = geometry or default_geometry()
    lim = PoseLimiter(geometry, dt, margin)
    index = [AXES.index(d) for d in dofs]
    cache = {}

    def _next(x, u):
        # output and update are evaluated with the same (x, u) each step:
        # compute once (exact-equality key, so never a stale result)
        key = (x.tobytes(), u.tobytes())
        if key not in cache:
            pose = np.zeros(6)
            pose[index] = u
            lim.state = x
            cmd, flags, s = lim.step(pose)
            cache.clear()
            cache[key] = (cmd, flags, s, lim.state)
        return cache[key]

    def update(t, x, u, params):
        return _next(x, u)[3]

    def output(t, x, u, params):
        cmd, flags, s, _ = _next(x, u)
        return np.concatenate([cmd, [float(flags), s]])

    states = [f"{name}_{kind}{i}" for kind in ("q", "qd", "dl", "v") for i in range(1, 7)]
    return ct.nlsys(update, output, inputs=list(dofs),
                    outputs=[f"cmd_l{i}" for i in range(1, 7)] + ["safety_flags", "pose_scale"],
                    states=states, dt=dt, name=name)
