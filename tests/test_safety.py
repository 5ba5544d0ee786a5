"""The safety stage: table-driven boundary cases, the NaN traps, passive joints.

Anchor: ros2_control joint_limits saturation (position, velocity,
acceleration, with the stopping-distance check every cycle).
"""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hexmca.metrics import leg_limit_check
from hexmca.platform import default_geometry, inverse_kinematics
from hexmca.safety import LegLimiter, guard_pose, limit_poses, poses_of_legs
from hexmca.safety.limiter import FLAG_FALLBACK, FLAG_NONFINITE, FLAG_STOPPING

GEOM = default_geometry()
LIM = GEOM.limits
DT = 0.01
VMAX = LegLimiter(GEOM, DT).v_max    # the limiter's own top speed, a hair under 1.5 m/s


def drive(p0, v0, targets):
    lim = LegLimiter(GEOM, DT)
    lim.p = np.full(6, p0, float)
    lim.v = np.full(6, v0, float)
    out, flags = [np.full(6, p0 - v0 * DT)], 0       # the sample before: speed v0
    out.append(lim.p.copy())
    for tgt in targets:
        c, f = lim.step(np.full(6, tgt))
        out.append(c)
        flags |= f
    return np.array(out).T, flags


@pytest.mark.parametrize("case, p0, v0, target", [
    ("at the upper end, asked beyond", 1.4 - 1e-6, 0.0, 2.0),
    ("at the lower end, asked beyond", 0.5 + 1e-6, 0.0, 0.0),
    # a leg needs v^2 / 2a + v dt / 2 = 0.57 m to stop from 1.5 m/s in 10 ms steps:
    # states closer than that are ones the limiter never lets a leg reach
    ("full speed toward the upper end, 0.58 m away", 1.4 - 0.58, VMAX, 5.0),
    ("full speed toward the lower end, 0.58 m away", 0.5 + 0.58, -VMAX, -5.0),
    ("reversing at full speed", 1.4 - 0.58, VMAX, 0.5),
    ("step of the whole stroke", 0.5 + 1e-6, 0.0, 1.4),
    ("NaN target while moving", 0.95, 1.0, float("nan")),
])
def test_boundary_cases(case, p0, v0, target):
    legs, _flags = drive(p0, v0, [target] * 400)
    chk = leg_limit_check(legs, DT, GEOM)
    assert not chk["bad"][1:].any(), case
    assert np.all(np.isfinite(legs))
    assert legs.min() >= LIM.leg_length_min and legs.max() <= LIM.leg_length_max


def test_stopping_distance_is_what_stops_it():
    """At 1.5 m/s, 0.6 m from the end, asked far beyond it: the limiter keeps
    full speed while it can, brakes at the full 2 m/s^2 at the last moment
    and comes to rest just inside the end stop."""
    legs, flags = drive(0.8, VMAX, [5.0] * 200)
    v = np.diff(legs[0]) / DT
    assert flags & FLAG_STOPPING
    assert v[-1] == pytest.approx(0, abs=1e-9)
    assert LIM.leg_length_max - 0.02 < legs[0].max() <= LIM.leg_length_max
    assert np.abs(np.diff(v) / DT).max() <= LIM.leg_acceleration


def test_nan_traps():
    """np.clip passes NaN through; min(hi, max(lo, nan)) returns lo. Neither may
    turn a NaN into a command: the limiter brakes instead, and flags it."""
    assert np.isnan(np.clip(np.nan, 0, 1))
    assert min(1.0, max(0.0, float("nan"))) == 0.0
    lim = LegLimiter(GEOM, DT)
    lim.v = np.full(6, 0.5)
    c, f = lim.step(np.full(6, np.nan))
    assert f & FLAG_NONFINITE and np.all(np.isfinite(c))
    assert np.allclose(lim.v, 0.5 - LIM.leg_acceleration * DT, atol=1e-6)   # braking, not a jump to lo
    _pose, s, legs = guard_pose(GEOM, [np.nan, 0, 0, 0, 0, 0])
    assert s == 0.0 and np.allclose(legs, GEOM.neutral_leg_lengths)


def test_guard_scales_toward_neutral():
    pose, s, _legs = guard_pose(GEOM, [0.5, 0, 0, 0, 0.3, 0])
    assert 0 < s < 1
    d = inverse_kinematics(GEOM, pose).displacement[0]
    assert 0.97 <= d <= 0.98 + 1e-9     # margin 0.02, resolution 1/1024 of the scale
    pose, s, _ = guard_pose(GEOM, [0.05, 0, 0, 0, 0.02, 0])
    assert s == 1.0


def _check_passive_joints(cmd):
    """Largest normalised displacement of the poses the commands produce (FK every 5th sample)."""
    return float(inverse_kinematics(GEOM, poses_of_legs(GEOM, cmd, every=5)).displacement.max())


@settings(max_examples=15, deadline=None)
@given(st.lists(st.tuples(st.floats(-0.6, 0.6), st.floats(-0.6, 0.6), st.floats(0.1, 3.0)),
                min_size=1, max_size=3))
def test_commanded_legs_keep_passive_joints_in_limits(waves):
    """Smooth random surge/pitch targets (sums of sines up to 0.6 m / 0.6 rad,
    0.1-3 Hz: an MCA's output is continuous), far outside the workspace: the
    commanded legs stay within length, speed and acceleration limits, and the
    pose they produce (by forward kinematics) keeps every leg and passive
    joint within its limit."""
    t = np.arange(0, 4, DT)
    poses = np.zeros((len(t), 6))
    for ax, ap, f in waves:
        poses[:, 0] += ax * np.sin(2 * np.pi * f * t)
        poses[:, 4] += ap * np.sin(2 * np.pi * f * t + 1.0)
    cmd, _ = limit_poses(GEOM, poses, DT)
    legs = np.column_stack([GEOM.neutral_leg_lengths, cmd.T])
    assert not leg_limit_check(legs, DT, GEOM)["bad"].any()
    assert _check_passive_joints(cmd) <= 1.0


def test_step_targets_keep_the_legs_consistent():
    """Pose targets that jump far outside the workspace. A per-leg limiter
    (LegLimiter) makes the legs lag at different rates: its six lengths then
    belong to no rigid pose within the joint limits (measured 1.1 % past a
    passive-joint limit here). The pose-space limiter's commands are always
    the IK of one pose, inside every limit."""
    poses = np.zeros((80, 6))
    poses[11:40, 0] = 0.5
    poses[40:70, 4] = 0.5
    cmd, report = limit_poses(GEOM, poses, DT)
    assert _check_passive_joints(cmd) <= 1.0
    assert not leg_limit_check(np.column_stack([GEOM.neutral_leg_lengths, cmd.T]), DT, GEOM)["bad"].any()
    assert not np.any(report.flags & FLAG_FALLBACK)
    per_leg = LegLimiter(GEOM, DT)
    legs = []
    for q in poses:
        _, _, target = guard_pose(GEOM, q)
        legs.append(per_leg.step(target)[0])
    assert _check_passive_joints(np.array(legs)) > 1.0    # the trap the pose limiter avoids
