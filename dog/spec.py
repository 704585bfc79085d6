"""The report's dog, in numbers (docs/report.md §2), and the axis convention adopted.

The report's frame is y-up (x forward, y up, z lateral); ours is z-up (x forward, y left, z up).
A report axis maps to ours as: report x -> (1, 0, 0) (roll), report y -> (0, 0, 1) (yaw),
report z -> (0, -1, 0) (pitch; right-handed: x cross up points right). So a positive "z" angle
swings a hanging leg forward, as in the report's table.
"""

from __future__ import annotations

from dataclasses import dataclass

DENSITY = 970.0  # kg/m^3, uniform
TOTAL_LENGTH = 0.560  # m, nose to rump
TOTAL_HEIGHT = 0.365  # m, ground to the top of the head, standing
TOTAL_MASS = 4.9  # kg

AXES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 0.0, 1.0), "z": (0.0, -1.0, 0.0)}

# joint table (degrees): part -> {report axis: (lower, upper)}; absent axes are locked
JOINT_TABLE = {
    "neck": {"x": (-5, 5), "y": (-50, 50), "z": (-30, 30)},
    "torso": {"x": (-45, 45), "y": (-45, 45), "z": (-45, 45)},
    "leg_root": {"x": (-30, 30), "z": (-60, 60)},
    "front_upper": {"z": (-30, 120)},
    "front_lower": {"z": (-120, 30)},
    "hind_upper": {"z": (-100, 10)},
    "hind_lower": {"z": (-10, 100)},
}

LEGS = ("lf", "rf", "lh", "rh")  # left fore, right fore, left hind, right hind (the CPG's order)


@dataclass(frozen=True)
class DogShape:
    """Dimensions of the dog's parts (m). The torso girth is scaled at build time so that the
    whole dog has the report's mass at the report's density."""

    leg_root_height: float = 0.20  # shoulder and hip joints above the ground, standing
    upper_len: float = 0.080
    lower_len: float = 0.075
    paw_len: float = 0.030
    upper_r: float = 0.020
    lower_r: float = 0.016
    paw_r: float = 0.015
    shoulder_x: float = 0.105  # front leg roots, from the torso joint
    hip_x: float = -0.125  # hind leg roots
    leg_y: float = 0.045
    front_torso_len: float = 0.15  # capsule segment lengths (without the caps)
    rear_torso_len: float = 0.132
    front_torso_r: float = 0.070
    rear_torso_r: float = 0.062
    neck_r: float = 0.028
    head: tuple = (0.060, 0.045, 0.045)  # ellipsoid semi-axes
    snout_r: float = 0.022
    tail_len: float = 0.10
    tail_r: float = 0.012

    # servo gains: (kp N m/rad, kv N m s/rad, torque limit N m)
    servo_leg: tuple = (12.0, 0.25, 6.0)
    servo_torso: tuple = (20.0, 0.4, 10.0)
    servo_neck: tuple = (6.0, 0.1, 3.0)
