#!/usr/bin/env python3
"""Writes pivot's robot URDFs from Kinova's description of the Gen3 and our instrument.

The URDFs in this folder are generated: run `python3 assets/robots/generate.py` from the
repository root (Python 3 alone, no packages).

- The arm is read from Kinova's xacro macros in `kinova-gen3/` (BSD 3-clause, LICENSE
  there): per link the mass, centre of mass and inertia tensor exactly as written, per
  joint the origin, axis and limits. Kinova's file rounds right angles (3.1416, 1.5708,
  1e-17 noise); they are written as the exact multiples of pi/2 of the Gen3's published
  kinematics, the only change (at most 7.3e-6 rad).
- Visuals are Kinova's meshes, referenced relative to this folder.
- Collisions are one capsule per arm link, fitted to its mesh: every vertex inside, the
  radius that of the smallest circle around the mesh seen along the axis, the end caps
  as short as the vertices allow, and the axis the one of least volume.
- The instrument (adapter, shaft, wrist, jaws) and the rod are our design values
  (docs/ROBOTS.md), solid cylinders.
"""
import functools
import math
import os
import random
import struct
import xml.etree.ElementTree as ET

PI = math.pi
HERE = os.path.dirname(os.path.abspath(__file__))
KINOVA = "kinova-gen3"
XACRO = "{http://ros.org/wiki/xacro}"
# The macro's parameters as pivot uses the arm: no prefix, the bracelet without the
# vision module, the internal cable (continuous joints).
PARAMETERS = {"prefix": "", "vision": False, "use_external_cable": False}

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
INSTRUMENT_RGBA = "0.15 0.35 0.85 1"

# Added to each fitted capsule's radius (m): the vertex that sets the radius stays inside.
CAPSULE_MARGIN = 1e-6


# ---------------------------------------------------------------------------------------
# Kinova's xacro, as the macro expands with PARAMETERS


def substitute(text, dof):
    """Replaces the macro's ${...} parameters; the expressions used here are names only."""
    values = dict(PARAMETERS, dof=str(dof))
    out = text
    for name, value in values.items():
        out = out.replace("${" + name + "}", str(value) if not isinstance(value, bool) else str(value).lower())
    if "${" in out:
        raise ValueError(f"unexpanded xacro expression in {text!r}")
    return out


def condition(element):
    """The truth of an xacro:if / xacro:unless element's value."""
    name = element.get("value").strip()[2:-1]
    value = PARAMETERS[name]
    return value if element.tag == XACRO + "if" else not value


def expanded(element):
    """The macro's URDF elements with its conditions decided."""
    for child in element:
        if child.tag in (XACRO + "if", XACRO + "unless"):
            if condition(child):
                yield from expanded(child)
        elif child.tag.startswith(XACRO):
            continue
        else:
            yield child


def floats(text):
    return tuple(float(v) for v in text.split())


def read_arm(dof):
    """Links (name → inertial, mesh file, colour) and joints (in order) of the arm."""
    root = ET.parse(os.path.join(HERE, KINOVA, f"{dof}dof", "gen3_macro.xacro")).getroot()
    macro = next(m for m in root.iter(XACRO + "macro") if m.get("name") == "load_arm")
    links, joints = {}, []
    for e in expanded(macro):
        name = substitute(e.get("name"), dof)
        if e.tag == "link":
            links[name] = read_link(e, dof)
        elif e.tag == "joint" and e.find("origin") is not None:
            joints.append(read_joint(e, name, dof))
    return links, joints


def read_link(e, dof):
    link = {"inertial": None, "mesh": None, "rgba": None}
    inertial = e.find("inertial")
    if inertial is not None:
        o, i = inertial.find("origin"), inertial.find("inertia")
        link["inertial"] = {
            "xyz": o.get("xyz"),
            "rpy": o.get("rpy"),
            "mass": inertial.find("mass").get("value"),
            "inertia": {k: i.get(k) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")},
        }
    visual = e.find("visual")
    if visual is not None:
        if any(abs(v) > 0 for v in floats(visual.find("origin").get("xyz"))):
            raise ValueError("a visual off its link frame: not expected in Kinova's file")
        mesh = os.path.basename(substitute(visual.find("geometry/mesh").get("filename"), dof))
        link["mesh"] = f"{KINOVA}/{dof}dof/meshes/" + os.path.splitext(mesh)[0] + ".STL"
        link["rgba"] = visual.find("material/color").get("rgba")
    return link


def read_joint(e, name, dof):
    o, limit = e.find("origin"), e.find("limit")
    axis = e.find("axis")
    return {
        "name": name,
        "type": e.get("type"),
        "parent": substitute(e.find("parent").get("link"), dof),
        "child": substitute(e.find("child").get("link"), dof),
        "xyz": floats(o.get("xyz")),
        "rpy": tuple(right_angle(a) for a in floats(o.get("rpy"))),
        "axis": floats(axis.get("xyz")) if axis is not None else None,
        "limit": dict(limit.attrib) if limit is not None else None,
    }


def right_angle(a):
    """The multiple of pi/2 that Kinova's rounded angle stands for."""
    k = round(a / (PI / 2))
    if abs(a - k * PI / 2) > 1e-4:
        raise ValueError(f"angle {a} is not a rounded right angle")
    return k * PI / 2


# ---------------------------------------------------------------------------------------
# Meshes and fitted capsules


def stl_vertices(path):
    """The distinct vertices of a binary STL file (m)."""
    with open(path, "rb") as f:
        data = f.read()
    (count,) = struct.unpack_from("<I", data, 80)
    seen = set()
    for k in range(count):
        values = struct.unpack_from("<12f", data, 84 + 50 * k)
        for v in range(3):
            seen.add(values[3 + 3 * v : 6 + 3 * v])
    return sorted(seen)


def unit(v):
    n = math.sqrt(sum(c * c for c in v))
    return tuple(c / n for c in v)


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def dot(a, b):
    return sum(x * y for x, y in zip(a, b))


def plane_basis(axis):
    helper = (1.0, 0.0, 0.0) if abs(axis[0]) < 0.9 else (0.0, 1.0, 0.0)
    e1 = unit(cross(axis, helper))
    return e1, cross(axis, e1)


def hull(points):
    """Convex hull of 2-D points (Andrew's monotone chain)."""
    pts = sorted(set(points))
    if len(pts) < 3:
        return pts

    def half(seq):
        out = []
        for p in seq:
            while len(out) >= 2 and (
                (out[-1][0] - out[-2][0]) * (p[1] - out[-2][1])
                - (out[-1][1] - out[-2][1]) * (p[0] - out[-2][0])
            ) <= 0:
                out.pop()
            out.append(p)
        return out

    return half(pts)[:-1] + half(reversed(pts))[:-1]


def circle_of(points):
    """The smallest circle through 1–3 points (centre, radius)."""
    if len(points) == 1:
        return points[0], 0.0
    if len(points) == 2:
        (ax, ay), (bx, by) = points
        return ((ax + bx) / 2, (ay + by) / 2), math.hypot(ax - bx, ay - by) / 2
    (ax, ay), (bx, by), (cx, cy) = points
    d = 2 * (ax * (by - cy) + bx * (cy - ay) + cx * (ay - by))
    if abs(d) < 1e-18:
        pairs = [(points[i], points[j]) for i in range(3) for j in range(i + 1, 3)]
        return max((circle_of(list(p)) for p in pairs), key=lambda c: c[1])
    ux = ((ax * ax + ay * ay) * (by - cy) + (bx * bx + by * by) * (cy - ay) + (cx * cx + cy * cy) * (ay - by)) / d
    uy = ((ax * ax + ay * ay) * (cx - bx) + (bx * bx + by * by) * (ax - cx) + (cx * cx + cy * cy) * (bx - ax)) / d
    return (ux, uy), math.hypot(ax - ux, ay - uy)


def enclosing_circle(points):
    """Smallest enclosing circle (Welzl's incremental form, seeded shuffle)."""
    pts = list(points)
    random.Random(7).shuffle(pts)
    inside = lambda c, p: math.hypot(p[0] - c[0][0], p[1] - c[0][1]) <= c[1] * (1 + 1e-12) + 1e-15
    c = (pts[0], 0.0)
    for i, p in enumerate(pts):
        if inside(c, p):
            continue
        c = (p, 0.0)
        for j in range(i):
            if inside(c, pts[j]):
                continue
            c = circle_of([p, pts[j]])
            for k in range(j):
                if not inside(c, pts[k]):
                    c = circle_of([p, pts[j], pts[k]])
    return c


def capsule_along(vertices, axis):
    """The tightest capsule around `vertices` with its axis along `axis`: (a, b, radius)."""
    e1, e2 = plane_basis(axis)
    flat = [(dot(v, e1), dot(v, e2)) for v in vertices]
    (cx, cy), radius = enclosing_circle(hull(flat))
    radius += CAPSULE_MARGIN
    low, high = math.inf, -math.inf
    for v, (x, y) in zip(vertices, flat):
        t = dot(v, axis)
        reach = math.sqrt(max(radius * radius - (x - cx) ** 2 - (y - cy) ** 2, 0.0))
        low, high = min(low, t + reach), max(high, t - reach)
    if high < low:  # a ball suffices
        low = high = (low + high) / 2
    centre = tuple(cx * a + cy * b for a, b in zip(e1, e2))
    a = tuple(c + low * x for c, x in zip(centre, axis))
    b = tuple(c + high * x for c, x in zip(centre, axis))
    # The vertices that set the end caps lie on them: 10 nm more keeps them inside
    # through the round-off of the capsule's pose.
    return a, b, radius + 1e-8


def volume(capsule):
    a, b, r = capsule
    return PI * r * r * math.dist(a, b) + 4 / 3 * PI * r**3


@functools.lru_cache(maxsize=None)
def fitted_capsule(mesh):
    """The capsule of least volume around a mesh file's vertices: the best coordinate
    axis, refined by a local search over the axis direction."""
    vertices = stl_vertices(os.path.join(HERE, mesh))
    axes = [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)]
    capsule, axis = min(((capsule_along(vertices, a), a) for a in axes), key=lambda c: volume(c[0]))
    step = 0.2
    while step > 2e-3:
        improved = False
        e1, e2 = plane_basis(axis)
        for d in (e1, e2, tuple(-c for c in e1), tuple(-c for c in e2)):
            trial_axis = unit(tuple(a + step * c for a, c in zip(axis, d)))
            trial = capsule_along(vertices, trial_axis)
            if volume(trial) < volume(capsule) - 1e-12:
                capsule, axis, improved = trial, trial_axis, True
                break
        if not improved:
            step /= 2
    return capsule


# ---------------------------------------------------------------------------------------
# URDF text


def fmt(v):
    return " ".join(repr(float(x)) for x in v)


def segment_pose(a, b):
    """Midpoint and rpy that turn a shape's z axis onto the segment from `a` to `b`."""
    d = tuple(y - x for x, y in zip(a, b))
    length = math.sqrt(sum(c * c for c in d))
    ux, uy, uz = unit(d) if length > 0 else (0.0, 0.0, 1.0)
    # URDF rpy is R = Rz(yaw) Ry(pitch) Rx(roll); with yaw = 0, R z = u.
    roll = math.atan2(-uy, math.hypot(ux, uz))
    pitch = math.atan2(ux, uz)
    mid = tuple((x + y) / 2 for x, y in zip(a, b))
    return mid, (roll, pitch, 0.0), length


def origin(xyz, rpy):
    return f'<origin xyz="{fmt(xyz)}" rpy="{fmt(rpy)}"/>'


def kinova_link(name, link):
    i = link["inertial"]
    inertia = " ".join(f'{k}="{v}"' for k, v in i["inertia"].items())
    a, b, radius = fitted_capsule(link["mesh"])
    mid, rpy, length = segment_pose(a, b)
    return f"""  <link name="{name}">
    <inertial>
      <origin xyz="{i["xyz"]}" rpy="{i["rpy"]}"/>
      <mass value="{i["mass"]}"/>
      <inertia {inertia}/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="{link["mesh"]}"/></geometry>
      <material name="kinova"><color rgba="{link["rgba"]}"/></material>
    </visual>
    <collision>
      {origin(mid, rpy)}
      <geometry><capsule radius="{radius!r}" length="{length!r}"/></geometry>
    </collision>
  </link>
"""


def cylinder_link(name, mass, end, radius):
    """One of our instrument's links: a solid cylinder from its origin to `end`."""
    xyz, rpy, length = segment_pose((0, 0, 0), end)
    ixx = mass * (3 * radius * radius + length * length) / 12.0
    izz = mass * radius * radius / 2.0
    geom = f'<geometry><cylinder radius="{radius}" length="{round(length, 9)}"/></geometry>'
    return f"""  <link name="{name}">
    <inertial>
      {origin(xyz, rpy)}
      <mass value="{mass}"/>
      <inertia ixx="{ixx:.9g}" ixy="0" ixz="0" iyy="{ixx:.9g}" iyz="0" izz="{izz:.9g}"/>
    </inertial>
    <visual>
      {origin(xyz, rpy)}
      {geom}
      <material name="instrument"><color rgba="{INSTRUMENT_RGBA}"/></material>
    </visual>
    <collision>
      {origin(xyz, rpy)}
      {geom}
    </collision>
  </link>
"""


def frame_link(name):
    return f'  <link name="{name}"/>\n'


def joint(name, kind, parent, child, xyz, rpy, axis=(0, 0, 1), limit=None):
    lim = f"\n    {limit}" if limit else ""
    ax = f'\n    <axis xyz="{fmt(axis)}"/>' if kind != "fixed" else ""
    return f"""  <joint name="{name}" type="{kind}">
    <parent link="{parent}"/>
    <child link="{child}"/>
    {origin(xyz, rpy)}{ax}{lim}
  </joint>
"""


def kinova_joint(j):
    limit = None
    if j["limit"] is not None:
        limit = "<limit " + " ".join(f'{k}="{v}"' for k, v in j["limit"].items()) + "/>"
    return joint(j["name"], j["type"], j["parent"], j["child"], j["xyz"], j["rpy"], j["axis"], limit)


def arm(dof, carries_adapter):
    """Kinova's links and joints up to end_effector_link, which carries our instrument's
    adapter (a cylinder to the mount) or is a bare flange frame."""
    links, joints = read_arm(dof)
    out = [kinova_link("base_link", links["base_link"])]
    for j in joints:
        child = j["child"]
        if child == "end_effector_link":
            if carries_adapter:
                out.append(cylinder_link(child, ADAPTER_MASS, (0, 0, ADAPTER_LENGTH), ADAPTER_RADIUS))
            else:
                out.append(frame_link(child))
        else:
            out.append(kinova_link(child, links[child]))
        out.append(kinova_joint(j))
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
    text = f"""<?xml version="1.0"?>
<!-- {comment}
     Generated by assets/robots/generate.py from Kinova's Gen3 description in kinova-gen3/
     (BSD 3-clause, see kinova-gen3/LICENSE) and our instrument's figures in docs/ROBOTS.md;
     do not edit by hand. -->
<robot name="{robot_name}">
{"".join(parts)}</robot>
"""
    with open(os.path.join(HERE, filename), "w") as f:
        f.write(text)


def main():
    write("gen3_7dof.urdf", "gen3_7dof", arm(7, False), "Kinova Gen3 7-DoF arm.")
    write("gen3_6dof.urdf", "gen3_6dof", arm(6, False), "Kinova Gen3 6-DoF arm.")
    write(
        "gen3_7dof_instrument.urdf",
        "gen3_7dof_instrument",
        arm(7, True) + instrument(),
        "Kinova Gen3 7-DoF with a 2-DoF wristed 8 mm instrument (9 joints).",
    )
    write(
        "gen3_6dof_rod.urdf",
        "gen3_6dof_rod",
        arm(6, True) + rod(),
        "Kinova Gen3 6-DoF with a straight rigid rod (the paper's hardware set-up).",
    )


if __name__ == "__main__":
    main()
