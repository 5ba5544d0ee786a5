"""Stewart inverse kinematics as a static python-control block."""
from __future__ import annotations

import control as ct
import numpy as np

from hexmca.platform import AXES, PlatformGeometry, default_geometry, inverse_kinematics

LEG_SIGNALS = [f"l{i}" for i in range(1, 7)]
UPPER_SIGNALS = [f"beta_u{i}" for i in range(1, 7)]
LOWER_SIGNALS = [f"beta_l{i}" for i in range(1, 7)]


def ik_block(geometry: PlatformGeometry | None = None, dofs=AXES, dt: float | bool = True,
             name: str = "ik", prefix: str = "") -> ct.NonlinearIOSystem:
    """Static IK: pose components ``dofs`` (the others held at 0) ->
    leg lengths ``l1..l6`` (m), upper and lower passive-joint angles
    ``beta_u1..6``, ``beta_l1..6`` (rad) and ``d_joint``, the largest
    normalised displacement over legs and joints (0 neutral, 1 at a limit)."""
    geometry = geometry or default_geometry()
    dofs = list(dofs)
    unknown = set(dofs) - set(AXES)
    if unknown:
        raise ValueError(f"dofs must be among {AXES}, got {sorted(unknown)}")
    index = [AXES.index(d) for d in dofs]

    def output(t, x, u, params):
        pose = np.zeros(6)
        pose[index] = u
        r = inverse_kinematics(geometry, pose)
        return np.concatenate([r.lengths[0], r.upper_joint_angles[0],
                               r.lower_joint_angles[0], r.displacement])

    outs = LEG_SIGNALS + UPPER_SIGNALS + LOWER_SIGNALS + ["d_joint"]
    return ct.nlsys(None, output, inputs=[prefix + d for d in dofs],
                    outputs=outs, dt=dt, name=name)
