"""Scores of an MCA run: sensation fidelity (Table III) and workspace use.

Fidelity compares the platform driver's sensed signals with those of the
vehicle driver *for the scaled vehicle motion* (scale factors 1/5 and 1/2, the
same for every MCA): ``sf_x_vehicle`` is the otolith's response to the scaled
vehicle specific force, ``av_y_vehicle`` the canal's response to the scaled
vehicle pitch rate. RMSE is in m/s^2 and rad/s; the correlation is Pearson's.
"""
from __future__ import annotations

import numpy as np

from hexmca.mca.simulate import MCAResult
from hexmca.platform import PlatformGeometry, default_geometry

WINDOW = (40.0, 65.0)


def rmse(a, b) -> float:
    return float(np.sqrt(np.mean((np.asarray(a) - np.asarray(b)) ** 2)))


def correlation(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    if np.std(a) == 0 or np.std(b) == 0:
        return float("nan")
    return float(np.corrcoef(a, b)[0, 1])


def fidelity(result: MCAResult, mask=slice(None)) -> dict:
    sv, sp = result["sf_x_vehicle"][mask], result["sf_x_platform"][mask]
    av, ap = result["av_y_vehicle"][mask], result["av_y_platform"][mask]
    return {"sf_x_rmse": rmse(sv, sp), "sf_x_corr": correlation(sv, sp),
            "av_y_rmse": rmse(av, ap), "av_y_corr": correlation(av, ap)}


def workspace(result: MCAResult, geometry: PlatformGeometry | None = None) -> dict:
    """Peak use of each Table I limit, from the commanded leg lengths and joint angles.

    Leg speed and acceleration are finite differences of the leg lengths
    (backward and central), i.e. of the commands themselves.
    ``violations`` counts samples at which any leg length, speed,
    acceleration or passive-joint angle lies beyond its limit.
    """
    geometry = geometry or default_geometry()
    lim = geometry.limits
    dt = float(result.t[1] - result.t[0])
    legs = np.array([result[f"l{i}"] for i in range(1, 7)])
    up = np.array([result[f"beta_u{i}"] for i in range(1, 7)])
    lo = np.array([result[f"beta_l{i}"] for i in range(1, 7)])
    speed = np.diff(legs, axis=1, prepend=legs[:, :1]) / dt
    accel = np.zeros_like(legs)
    accel[:, 1:-1] = (legs[:, 2:] - 2 * legs[:, 1:-1] + legs[:, :-2]) / dt**2
    bad = ((legs < lim.leg_length_min) | (legs > lim.leg_length_max)
           | (np.abs(speed) > lim.leg_speed) | (np.abs(accel) > lim.leg_acceleration)
           | (np.abs(up) > lim.upper_joint_angle) | (np.abs(lo) > lim.lower_joint_angle)).any(axis=0)
    return {
        "leg_stroke_peak": float((np.abs(legs - lim.leg_mid) / lim.half_stroke).max()),
        "joint_angle_peak": float(max(np.abs(up).max() / lim.upper_joint_angle,
                                      np.abs(lo).max() / lim.lower_joint_angle)),
        "leg_speed_peak": float(np.abs(speed).max()),
        "leg_accel_peak": float(np.abs(accel).max()),
        "displacement_peak": float(result["d_joint"].max()),
        "x_peak": float(np.abs(result["x"]).max()),
        "pitch_peak": float(np.abs(result["pitch"]).max()),
        "violations": int(bad.sum()),
    }


def score(result: MCAResult, window=WINDOW, geometry=None) -> dict:
    """``{"full": ..., "window": ..., "workspace": ...}`` for one run."""
    mask = (result.t >= window[0]) & (result.t <= window[1])
    return {"full": fidelity(result), "window": fidelity(result, mask),
            "workspace": workspace(result, geometry)}


# Table III of the paper (whole run of its Rigs of Rods drive, as published).
PAPER_TABLE_III = {
    "classical": {"sf_x_rmse": 0.6602, "av_y_rmse": 0.0303, "sf_x_corr": 0.3497, "av_y_corr": 0.8937},
    "adaptive_cartesian": {"sf_x_rmse": 0.4929, "av_y_rmse": 0.0299, "sf_x_corr": 0.7703,
                           "av_y_corr": 0.9003},
    "adaptive_joint": {"sf_x_rmse": 0.3649, "av_y_rmse": 0.0296, "sf_x_corr": 0.8725,
                       "av_y_corr": 0.9013},
}
