"""Stewart platform geometry and limits (Table I), with the default 6-6 preset."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from hexmca._validation import check_array, check_positive, check_range

AXES = ("x", "y", "z", "roll", "pitch", "yaw")


@dataclass(frozen=True)
class PlatformLimits:
    """Joint-space and Cartesian limits, SI units (Table I of the paper).

    Leg length is the distance between a base joint centre and its platform
    joint centre (Eq. 5). Passive joint angles are measured from the joint's
    neutral axis (the leg direction at the neutral pose), see
    :mod:`hexmca.platform.kinematics`.
    """

    leg_length_min: float = 0.5          # m, Table I
    leg_length_max: float = 1.4          # m, Table I
    leg_speed: float = 1.5               # m/s, Table I
    leg_acceleration: float = 2.0        # m/s^2, Table I
    upper_joint_angle: float = math.radians(17.0)   # rad, Table I (spherical)
    lower_joint_angle: float = math.radians(17.0)   # rad, Table I applied to the universal joints too
    # Cartesian limits {axis: half-range}; x and pitch from Table I, the others
    # derived in docs/assumptions.md (same fraction of the joint-limited reach
    # as Table I's x / pitch), see tests/test_platform.py::test_cartesian_limits_derivation.
    cartesian: dict = field(default_factory=lambda: {
        "x": 0.45, "y": 0.20, "z": 0.24,
        "roll": math.radians(10.0), "pitch": math.radians(10.0), "yaw": math.radians(13.0),
    })

    def __post_init__(self):
        check_positive("leg_length_min", self.leg_length_min, "m")
        check_range("leg_length_max", self.leg_length_max, self.leg_length_min, math.inf, "m")
        if not self.leg_length_max > self.leg_length_min:
            raise ValueError("leg_length_max must be > leg_length_min")
        check_positive("leg_speed", self.leg_speed, "m/s")
        check_positive("leg_acceleration", self.leg_acceleration, "m/s^2")
        check_range("upper_joint_angle", self.upper_joint_angle, 0, math.pi / 2, "rad", closed=False)
        check_range("lower_joint_angle", self.lower_joint_angle, 0, math.pi / 2, "rad", closed=False)
        if set(self.cartesian) != set(AXES):
            raise ValueError(f"cartesian limits need exactly the axes {AXES}, got {sorted(self.cartesian)}")
        for k, v in self.cartesian.items():
            check_positive(f"cartesian[{k!r}]", v)

    @property
    def leg_mid(self) -> float:
        return 0.5 * (self.leg_length_min + self.leg_length_max)

    @property
    def half_stroke(self) -> float:
        return 0.5 * (self.leg_length_max - self.leg_length_min)


@dataclass(frozen=True)
class PlatformGeometry:
    """A 6-6 Stewart platform.

    ``base_joints`` (6x3, m) are the lower (universal) joint centres in the base
    frame {B}; ``platform_joints`` (6x3, m) the upper (spherical) joint centres
    in the platform frame {P}. Leg i joins ``base_joints[i]`` to
    ``platform_joints[i]``. At the neutral pose {P} is parallel to {B} and its
    origin is ``neutral_height`` above the origin of {B}.
    """

    base_joints: np.ndarray
    platform_joints: np.ndarray
    neutral_height: float
    limits: PlatformLimits = field(default_factory=PlatformLimits)
    name: str = "custom"

    def __post_init__(self):
        b = check_array("base_joints", self.base_joints, (6, 3))
        p = check_array("platform_joints", self.platform_joints, (6, 3))
        check_positive("neutral_height", self.neutral_height, "m")
        b.flags.writeable = False
        p.flags.writeable = False
        object.__setattr__(self, "base_joints", b)
        object.__setattr__(self, "platform_joints", p)
        legs = self.neutral_leg_vectors
        lengths = np.linalg.norm(legs, axis=1)
        lim = self.limits
        if np.any(lengths < lim.leg_length_min) or np.any(lengths > lim.leg_length_max):
            raise ValueError(
                f"neutral leg lengths {np.round(lengths, 4).tolist()} m lie outside "
                f"[{lim.leg_length_min}, {lim.leg_length_max}] m")

    @property
    def neutral_position(self) -> np.ndarray:
        return np.array([0.0, 0.0, self.neutral_height])

    @property
    def neutral_leg_vectors(self) -> np.ndarray:
        """Leg vectors (6x3) at the neutral pose, base frame (Eq. 5 with R = I)."""
        return self.neutral_position + self.platform_joints - self.base_joints

    @property
    def neutral_leg_lengths(self) -> np.ndarray:
        return np.linalg.norm(self.neutral_leg_vectors, axis=1)

    @property
    def joint_axes(self) -> np.ndarray:
        """Unit leg directions at neutral (6x3): the passive joints' axes.

        The universal joint's axis is fixed in {B}, the spherical joint's in
        {P}; at the neutral pose both equal the neutral leg direction.
        """
        v = self.neutral_leg_vectors
        return v / np.linalg.norm(v, axis=1, keepdims=True)

    def to_dict(self) -> dict:
        """JSON-ready description (SI units), the schema of ``hexmca platform --json``."""
        lim = self.limits
        return {
            "name": self.name,
            "base_joints": self.base_joints.tolist(),
            "platform_joints": self.platform_joints.tolist(),
            "neutral_height": self.neutral_height,
            "neutral_leg_length": float(self.neutral_leg_lengths.mean()),
            "rotation": "ZYX",
            "frames": "ISO 8855: x forward, y left, z up; base joints in {B}, platform joints in {P}",
            "limits": {
                "leg_length": [lim.leg_length_min, lim.leg_length_max],
                "leg_speed": lim.leg_speed,
                "leg_acceleration": lim.leg_acceleration,
                "passive_joint_angle": lim.upper_joint_angle,
                "upper_joint_angle": lim.upper_joint_angle,
                "lower_joint_angle": lim.lower_joint_angle,
                "cartesian": {k: [-v, v] for k, v in lim.cartesian.items()},
            },
        }


def symmetric_hexapod(base_radius: float, platform_radius: float,
                      base_pair_angle: float, platform_pair_angle: float,
                      neutral_leg_length: float | None = None,
                      limits: PlatformLimits | None = None,
                      name: str = "symmetric") -> PlatformGeometry:
    """The usual 6-6 layout with 120-degree symmetry, mirror-symmetric about x-z.

    Base joints in pairs centred at 60, 180 and 300 deg (from +x, about +z),
    ``base_pair_angle`` (rad) apart; platform joints in pairs centred at 0, 120
    and 240 deg, ``platform_pair_angle`` apart. Leg 2k+1 and leg 2k+2 of base
    pair k go to the two neighbouring platform pairs (the zig-zag). The neutral
    height is chosen so that every leg has ``neutral_leg_length`` (default:
    mid-stroke).
    """
    limits = limits or PlatformLimits()
    check_positive("base_radius", base_radius, "m")
    check_positive("platform_radius", platform_radius, "m")
    check_range("base_pair_angle", base_pair_angle, 0, 2 * math.pi / 3, "rad", closed=False)
    check_range("platform_pair_angle", platform_pair_angle, 0, 2 * math.pi / 3, "rad", closed=False)
    l0 = limits.leg_mid if neutral_leg_length is None else check_positive(
        "neutral_leg_length", neutral_leg_length, "m")
    base, plat = [], []
    for k in range(3):
        c = math.radians(60.0 + 120.0 * k)
        for side in (-1, 1):
            ab = c + side * base_pair_angle / 2
            ap = c + side * (math.radians(60.0) - platform_pair_angle / 2)
            base.append([base_radius * math.cos(ab), base_radius * math.sin(ab), 0.0])
            plat.append([platform_radius * math.cos(ap), platform_radius * math.sin(ap), 0.0])
    base = np.array(base)
    plat = np.array(plat)
    horiz = np.linalg.norm((plat - base)[0, :2])
    if horiz >= l0:
        raise ValueError(f"neutral_leg_length {l0} m is shorter than the horizontal joint offset {horiz:.4f} m")
    h = math.sqrt(l0**2 - horiz**2)
    return PlatformGeometry(base, plat, h, limits, name)


def default_geometry() -> PlatformGeometry:
    """hexmca's default platform (documented in docs/assumptions.md).

    The paper gives no joint coordinates; this 6-6 geometry puts the neutral
    pose at mid-stroke (0.95 m) and, within Table I's joint limits, reaches
    beyond Table I's Cartesian limits along x and pitch (so the Cartesian box
    is the conservative one, as the paper argues).
    """
    return symmetric_hexapod(
        base_radius=0.90, platform_radius=0.60,
        base_pair_angle=math.radians(20.0), platform_pair_angle=math.radians(20.0),
        name="hexmca-default-6-6")
