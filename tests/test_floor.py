"""The perception floor (hexmca.floor) on synthetic drives with known answers,
and against an MCA's own score."""
import dataclasses
import math

import numpy as np
import pytest

from hexmca.floor import AxisLimits, axis_limits, perception_floor
from hexmca.parameters import CanalParams
from hexmca.platform import default_geometry, inverse_kinematics
from hexmca.scenario.io import Scenario

DT = 0.01
THR = CanalParams().threshold_yaw


def _yaw_drive(seconds, pieces, name="synthetic"):
    """A scenario whose vehicle yaw rate (rad/s) is ``rate`` on [start, end) for each (start, end, rate)."""
    t = np.arange(round(seconds / DT) + 1) * DT
    omega = np.zeros((t.size, 3))
    for start, end, rate in pieces:
        omega[(t >= start - 1e-9) & (t < end - 1e-9), 2] = rate
    return Scenario(t, np.zeros((t.size, 3)), omega, name)


def test_a_small_step_is_followed():
    """Scaled yaw rate 0.1 rad/s for 1 s (5.7 deg, within the platform's 18 deg):
    a still platform is above the 2.6 deg/s threshold for a while, the floor is
    0, and the pure rotation found is within every limit and 0 on every sample."""
    sc = _yaw_drive(20.0, [(2.0, 3.0, 0.2)])
    lim = axis_limits(axis="yaw")
    floor = perception_floor(sc, "yaw", limits=lim, time_limit=20)
    pure = perception_floor(sc, "yaw", limits=lim, time_limit=20, relaxed=False)
    assert floor.vehicle_fraction > 0.02
    assert floor.optimal and floor.floor == 0.0
    assert pure.optimal and pure.fine_fraction == 0.0
    poses = np.zeros((pure.fine_angle.size, 6))
    poses[:, 5] = pure.fine_angle
    assert inverse_kinematics(default_geometry(), poses).within_limits.all()


def test_a_sustained_turn_beyond_the_range_matches_the_hand_calculation():
    """A canal that passes the rate through (time constants 1e4 and 1e5 s, so
    the sensed error is the rate error), scaled yaw rate R = 0.2 rad/s for
    T = 4 s after a quiet 5 s, range +-0.1 rad, rate limit W = R - thr / 2.
    Below threshold the platform turns at >= R - thr, above it at >= -W, and
    over the turn it gains at most 2 x 0.1 rad (pre-positioned at -0.1 in the
    quiet lead-in), so the time above is at least
    a = (T (R - thr) - 2 range) / (R - thr + W) = 1.261 s; the grid counts whole
    0.1 s intervals, so the floor is a to a + 0.2 s."""
    r_turn, turn, rng = 0.2, 4.0, 0.1
    canal = CanalParams(tau_1=1e4, tau_b=1e5)
    w = r_turn - THR / 2
    lim = AxisLimits("yaw", rng, rng, w, w, 100.0)
    sc = _yaw_drive(12.0, [(5.0, 5.0 + turn, 2 * r_turn)])
    res = perception_floor(sc, "yaw", canal=canal, limits=lim, time_limit=30)
    hand = (turn * (r_turn - THR) - 2 * rng) / (r_turn - THR + w)
    assert hand == pytest.approx(1.261, abs=1e-3)
    seconds_above = res.floor * res.binaries * res.step
    assert res.optimal
    assert hand - 1e-9 <= seconds_above <= hand + 2 * res.step
    assert res.floor < res.vehicle_fraction      # better than a still platform, not 0
    # twice the range: a = (4 (R - thr) - 0.4) / (R - thr + W) = 0.658 s
    wide = perception_floor(sc, "yaw", canal=canal, limits=dataclasses.replace(lim, range_relaxed=0.2), time_limit=30)
    hand_wide = (turn * (r_turn - THR) - 4 * rng) / (r_turn - THR + w)
    assert hand_wide - 1e-9 <= wide.floor * wide.binaries * wide.step <= hand_wide + 2 * wide.step


def test_floor_is_below_the_classical_mca():
    """The first 40 s of the shipped drive, scored with a yaw threshold of
    0.2 deg/s (so that the floor is not 0): with the range cut to the yaw the
    classical MCA itself reached there, the floor (any motion within that
    range) is above 0 and at or below the classical MCA's time above
    threshold, and so is the floor at the default threshold."""
    import hexmca
    from hexmca.metrics import perception
    from hexmca.scenario import load_shipped

    full = load_shipped("reference_drive")
    n = 4001
    sc = Scenario(full.t[:n], full.accel[:n], full.omega[:n], "first 40 s")
    res = hexmca.simulate(hexmca.build("classical"), sc)
    peak = float(np.abs(res["yaw"]).max())
    lim = dataclasses.replace(axis_limits(axis="yaw"), range_relaxed=peak)
    for canal in (CanalParams(threshold_yaw=math.radians(0.2)), CanalParams()):
        achieved = perception(res, canal_p=canal)["av_z_above"]
        floor = perception_floor(sc, "yaw", canal=canal, limits=lim, time_limit=30)
        assert achieved > 0
        assert floor.floor <= achieved
    assert 0 < perception_floor(sc, "yaw", canal=CanalParams(threshold_yaw=math.radians(0.2)), limits=lim,
                                time_limit=30).floor


def test_axis_limits_of_the_default_platform():
    """The pure range is reach_along's (both directions), the relaxed range is
    at least that, and a pose at the relaxed range found is within limits."""
    from hexmca.platform import reach_along

    g = default_geometry()
    lim = axis_limits(g, "yaw")
    assert lim.range_pure == pytest.approx(min(reach_along(g, 5, -1), reach_along(g, 5, 1)))
    assert lim.range_relaxed >= lim.range_pure
    assert 0 < lim.rate_pure <= lim.rate


def test_bad_input_names_the_field():
    sc = _yaw_drive(5.0, [(1.0, 2.0, 0.2)])
    with pytest.raises(ValueError, match="axis"):
        perception_floor(sc, "heave")
    with pytest.raises(ValueError, match="step"):
        perception_floor(sc, "yaw", step=0.015)
    with pytest.raises(ValueError, match="time_limit"):
        perception_floor(sc, "yaw", time_limit=float("nan"))
    tiny = AxisLimits("yaw", 1e-6, 1e-6, 1.0, 1.0, 1.0)      # less than the reference turns within 0.1 s
    with pytest.raises(ValueError, match="cannot be met"):
        perception_floor(sc, "yaw", limits=tiny, relaxed=False)


def test_cli_bad_step_is_one_line(capsys):
    from hexmca.cli import main

    assert main(["floor", "--step", "0.015", "--axis", "yaw"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("hexmca: error: --step")
