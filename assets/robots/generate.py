#!/usr/bin/env python3
"""Writes pivot's robot URDFs from the figures in docs/ROBOTS.md.

The URDFs in this folder are generated: edit the tables here and run
`python3 assets/robots/generate.py` from the repository root.

Collision and visual geometry are cylinders from each link's origin to the next joint's
origin (the link's bone), so they cover the link; inertias are those of solid cylinders of
the published link masses (the twin needs plausible, not exact, inertias).
"""
import math
import os

PI = math.pi
HERE = os.path.dirname(os.path.abspath(__file__))

LARGE = dict(velocity=1.3963, effort=39.0, radius=0.045)
SMALL = dict(velocity=1.2218, effort=9.0, radius=0.036)

# (joint, parent, child, xyz, rpy, limit or None for continuous, actuator, child mass)
GEN3_7 = [
    ("joint_1", "base_link", "shoulder_link", (0, 0, 0.15643), (PI, 0, 0), None, LARGE, 1.3773),
    ("joint_2", "shoulder_link", "half_arm_1_link", (0, 0.005375, -0.12838), (PI / 2, 0, 0), 2.24, LARGE, 1.1636),
    ("joint_3", "half_arm_1_link", "half_arm_2_link", (0, -0.21038, -0.006375), (-PI / 2, 0, 0), None, LARGE, 1.1636),
    ("joint_4", "half_arm_2_link", "forearm_link", (0, 0.006375, -0.21038), (PI / 2, 0, 0), 2.57, LARGE, 0.9302),
    ("joint_5", "forearm_link", "spherical_wrist_1_link", (0, -0.20843, -0.006375), (-PI / 2, 0, 0), None, SMALL, 0.6781),
    ("joint_6", "spherical_wrist_1_link", "spherical_wrist_2_link", (0, 0.00017505, -0.10593), (PI / 2, 0, 0), 2.09, SMALL, 0.6781),
    ("joint_7", "spherical_wrist_2_link", "bracelet_link", (0, -0.10593, -0.00017505), (-PI / 2, 0, 0), None, SMALL, 0.364),
]
GEN3_7_FLANGE = ((0, 0, -0.061525), (PI, 0, 0))

GEN3_6 = [
    ("joint_1", "base_link", "shoulder_link", (0, 0, 0.15643), (PI, 0, 0), None, LARGE, 1.377),
    ("joint_2", "shoulder_link", "bicep_link", (0, 0.005375, -0.12838), (PI / 2, 0, 0), 2.24, LARGE, 1.262),
    ("joint_3", "bicep_link", "forearm_link", (0, -0.41, 0), (PI, 0, 0), 2.57, LARGE, 0.93),
    ("joint_4", "forearm_link", "spherical_wrist_1_link", (0, 0.20843, -0.006375), (PI / 2, 0, 0), None, SMALL, 0.678),
    ("joint_5", "spherical_wrist_1_link", "spherical_wrist_2_link", (0, -0.00017505, -0.10593), (-PI / 2, 0, 0), 2.09, SMALL, 0.678),
    ("joint_6", "spherical_wrist_2_link", "bracelet_link", (0, 0.10593, -0.00017505), (PI / 2, 0, 0), None, SMALL, 0.364),
]
GEN3_6_FLANGE = ((0, 0, -0.061525), (PI, 0, PI))

BASE_MASS = 1.697
BASE_HEIGHT = 0.15643

# The instrument (our design values, docs/ROBOTS.md): adapter, 8 mm shaft, 2-DoF wrist, jaws.
ADAPTER_LENGTH = 0.05
ADAPTER_RADIUS = 0.02
ADAPTER_MASS = 0.15
SHAFT_LENGTH = 0.40
SHAFT_RADIUS = 0.004
SHAFT_MASS = 0.08
WRIST_LINK_LENGTH = 0.009
JAW_LENGTH = 0.010
WRIST_LIMIT = 1.396
WRIST_VELOCITY = 3.0
WRIST_EFFORT = 0.5
WRIST_MASS = 0.01
ROD_LENGTH = 0.30
ROD_RADIUS = 0.004
ROD_MASS = 0.06


def fmt(v):
    return " ".join(repr(float(x)) for x in v)


def bone_pose(end):
    """Origin (midpoint) and rpy that turn a cylinder's z axis from 0 onto `end`."""
    x, y, z = end
    length = math.sqrt(x * x + y * y + z * z)
    ux, uy, uz = x / length, y / length, z / length
    # URDF rpy is R = Rz(yaw) Ry(pitch) Rx(roll); with yaw = 0, R z = u for these two.
    roll = math.atan2(-uy, math.hypot(ux, uz))
    pitch = math.atan2(ux, uz)
    return (x / 2, y / 2, z / 2), (roll, pitch, 0.0), length


def cylinder_link(name, mass, end, radius):
    """A link whose body is a cylinder from its origin to `end` (its child joint)."""
    xyz, rpy, length = bone_pose(end)
    ixx = mass * (3 * radius * radius + length * length) / 12.0
    izz = mass * radius * radius / 2.0
    geom = f'<geometry><cylinder radius="{radius}" length="{round(length, 9)}"/></geometry>'
    origin = f'<origin xyz="{fmt(xyz)}" rpy="{fmt(rpy)}"/>'
    return f"""  <link name="{name}">
    <inertial>
      {origin}
      <mass value="{mass}"/>
      <inertia ixx="{ixx:.9g}" ixy="0" ixz="0" iyy="{ixx:.9g}" iyz="0" izz="{izz:.9g}"/>
    </inertial>
    <visual>
      {origin}
      {geom}
      <material name="{'instrument' if radius < 0.01 else 'arm'}"/>
    </visual>
    <collision>
      {origin}
      {geom}
    </collision>
  </link>
"""


def frame_link(name):
    return f'  <link name="{name}"/>\n'


def joint(name, kind, parent, child, xyz, rpy, axis=(0, 0, 1), limit=None):
    lim = ""
    if limit is not None:
        lim = "\n    " + limit
    ax = f'\n    <axis xyz="{fmt(axis)}"/>' if kind != "fixed" else ""
    return f"""  <joint name="{name}" type="{kind}">
    <parent link="{parent}"/>
    <child link="{child}"/>
    <origin xyz="{fmt(xyz)}" rpy="{fmt(rpy)}"/>{ax}{lim}
  </joint>
"""


def arm(table, flange, tool_link_end=None):
    """Links and joints of a Gen3 arm up to end_effector_link.

    `tool_link_end` is the far end of the body carried by end_effector_link (the
    instrument adapter), or None for a bare flange frame.
    """
    out = [cylinder_link("base_link", BASE_MASS, (0, 0, BASE_HEIGHT), 0.05)]
    for k, (jn, parent, child, xyz, rpy, lim, act, mass) in enumerate(table):
        nxt = table[k + 1][3] if k + 1 < len(table) else flange[0]
        out.append(cylinder_link(child, mass, nxt, act["radius"]))
        if lim is None:
            limit = f'<limit effort="{act["effort"]}" velocity="{act["velocity"]}"/>'
            kind = "continuous"
        else:
            limit = f'<limit lower="{-lim}" upper="{lim}" effort="{act["effort"]}" velocity="{act["velocity"]}"/>'
            kind = "revolute"
        out.append(joint(jn, kind, parent, child, xyz, rpy, limit=limit))
    if tool_link_end is None:
        out.append(frame_link("end_effector_link"))
    else:
        out.append(cylinder_link("end_effector_link", ADAPTER_MASS, tool_link_end, ADAPTER_RADIUS))
    out.append(joint("end_effector", "fixed", table[-1][2], "end_effector_link", *flange))
    return out


def instrument():
    """The 2-DoF wristed instrument on the flange: adapter, shaft, pitch, yaw, jaws."""
    wrist_limit = f'<limit lower="{-WRIST_LIMIT}" upper="{WRIST_LIMIT}" effort="{WRIST_EFFORT}" velocity="{WRIST_VELOCITY}"/>'
    return [
        cylinder_link("shaft_start_link", SHAFT_MASS, (0, 0, SHAFT_LENGTH), SHAFT_RADIUS),
        joint("instrument_mount", "fixed", "end_effector_link", "shaft_start_link", (0, 0, ADAPTER_LENGTH), (0, 0, 0)),
        frame_link("shaft_end_link"),
        joint("shaft", "fixed", "shaft_start_link", "shaft_end_link", (0, 0, SHAFT_LENGTH), (0, 0, 0)),
        cylinder_link("wrist_pitch_link", WRIST_MASS, (0, 0, WRIST_LINK_LENGTH), SHAFT_RADIUS),
        joint("wrist_pitch_joint", "revolute", "shaft_end_link", "wrist_pitch_link", (0, 0, 0), (0, 0, 0), (1, 0, 0), wrist_limit),
        cylinder_link("wrist_yaw_link", WRIST_MASS, (0, 0, JAW_LENGTH), SHAFT_RADIUS),
        joint("wrist_yaw_joint", "revolute", "wrist_pitch_link", "wrist_yaw_link", (0, 0, WRIST_LINK_LENGTH), (0, 0, 0), (0, 1, 0), wrist_limit),
        frame_link("tool_tip_link"),
        joint("tool_tip", "fixed", "wrist_yaw_link", "tool_tip_link", (0, 0, JAW_LENGTH), (0, 0, 0)),
    ]


def rod():
    """The paper's hardware tool: a straight rigid rod in a printed housing."""
    return [
        cylinder_link("shaft_start_link", ROD_MASS, (0, 0, ROD_LENGTH), ROD_RADIUS),
        joint("instrument_mount", "fixed", "end_effector_link", "shaft_start_link", (0, 0, ADAPTER_LENGTH), (0, 0, 0)),
        frame_link("shaft_end_link"),
        joint("shaft", "fixed", "shaft_start_link", "shaft_end_link", (0, 0, ROD_LENGTH), (0, 0, 0)),
        frame_link("tool_tip_link"),
        joint("tool_tip", "fixed", "shaft_end_link", "tool_tip_link", (0, 0, 0), (0, 0, 0)),
    ]


def write(filename, robot_name, parts, comment):
    body = "".join(parts)
    text = f"""<?xml version="1.0"?>
<!-- {comment}
     Generated by assets/robots/generate.py from the figures in docs/ROBOTS.md; do not edit by hand. -->
<robot name="{robot_name}">
  <material name="arm"><color rgba="0.75 0.76 0.78 1"/></material>
  <material name="instrument"><color rgba="0.15 0.35 0.85 1"/></material>
{body}</robot>
"""
    with open(os.path.join(HERE, filename), "w") as f:
        f.write(text)


def main():
    write("gen3_7dof.urdf", "gen3_7dof", arm(GEN3_7, GEN3_7_FLANGE), "Kinova Gen3 7-DoF arm.")
    write("gen3_6dof.urdf", "gen3_6dof", arm(GEN3_6, GEN3_6_FLANGE), "Kinova Gen3 6-DoF arm.")
    write(
        "gen3_7dof_instrument.urdf",
        "gen3_7dof_instrument",
        arm(GEN3_7, GEN3_7_FLANGE, (0, 0, ADAPTER_LENGTH)) + instrument(),
        "Kinova Gen3 7-DoF with a 2-DoF wristed 8 mm instrument (9 joints).",
    )
    write(
        "gen3_6dof_rod.urdf",
        "gen3_6dof_rod",
        arm(GEN3_6, GEN3_6_FLANGE, (0, 0, ADAPTER_LENGTH)) + rod(),
        "Kinova Gen3 6-DoF with a straight rigid rod (the paper's hardware set-up).",
    )


if __name__ == "__main__":
    main()
