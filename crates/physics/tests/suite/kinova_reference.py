"""Kinova's Gen3 as its own xacro macro says, read here independently of pivot's
generator and of urdf-rs, and its gravity torques computed with numpy.

Usage: python3 kinova_reference.py XACRO GRAVITY_Z [--right-angles] < poses
(one pose per line, joint angles in rad, chain order). With --right-angles the joints'
rounded right angles (1.5708, 3.1416) are read as the exact multiples of pi/2 they stand
for, as pivot's URDFs write them. Prints JSON: the arm's links
(mass, centre of mass, inertia tensor), its joints (origin, axis, limits) and, per pose,
the generalized gravity force of every joint (N m): g_i = sum over the links it moves of
(z_i x (c_k - p_i)) . (m_k g).
"""
import json
import sys
import xml.etree.ElementTree as ET

import numpy as np

XACRO = "{http://ros.org/wiki/xacro}"
# The macro as pivot uses it: the internal cable (continuous joints), no vision module.
FLAGS = {"${use_external_cable}": False, "${vision}": False}


def elements(node):
    """The macro's children with its xacro:if / xacro:unless decided."""
    for child in node:
        if child.tag == XACRO + "if":
            if FLAGS[child.get("value")]:
                yield from elements(child)
        elif child.tag == XACRO + "unless":
            if not FLAGS[child.get("value")]:
                yield from elements(child)
        elif not child.tag.startswith(XACRO):
            yield child


def name(e, key="name"):
    return e.get(key).replace("${prefix}", "")


def vector(text):
    return [float(v) for v in text.split()]


def rotation(rpy):
    r, p, y = rpy
    rx = np.array([[1, 0, 0], [0, np.cos(r), -np.sin(r)], [0, np.sin(r), np.cos(r)]])
    ry = np.array([[np.cos(p), 0, np.sin(p)], [0, 1, 0], [-np.sin(p), 0, np.cos(p)]])
    rz = np.array([[np.cos(y), -np.sin(y), 0], [np.sin(y), np.cos(y), 0], [0, 0, 1]])
    return rz @ ry @ rx


def about(axis, angle):
    """Rotation by `angle` about the unit `axis` (Rodrigues)."""
    k = np.array(axis) / np.linalg.norm(axis)
    skew = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * skew + (1 - np.cos(angle)) * skew @ skew


def read(path):
    root = ET.parse(path).getroot()
    macro = [m for m in root.iter(XACRO + "macro") if m.get("name") == "load_arm"][0]
    links, joints = {}, []
    for e in elements(macro):
        if e.tag == "link" and e.find("inertial") is not None:
            i = e.find("inertial")
            t = {k: float(v) for k, v in i.find("inertia").attrib.items()}
            links[name(e)] = {
                "mass": float(i.find("mass").get("value")),
                "com": vector(i.find("origin").get("xyz")),
                "inertia": [
                    [t["ixx"], t["ixy"], t["ixz"]],
                    [t["ixy"], t["iyy"], t["iyz"]],
                    [t["ixz"], t["iyz"], t["izz"]],
                ],
            }
        elif e.tag == "joint" and e.find("origin") is not None:
            limit = e.find("limit")
            joints.append(
                {
                    "name": name(e),
                    "type": e.get("type"),
                    "parent": name(e.find("parent"), "link"),
                    "child": name(e.find("child"), "link"),
                    "xyz": vector(e.find("origin").get("xyz")),
                    "rpy": vector(e.find("origin").get("rpy")),
                    "axis": vector(e.find("axis").get("xyz")),
                    "limit": {k: float(v) for k, v in limit.attrib.items()} if limit is not None else {},
                }
            )
    return links, joints


def gravity_forces(links, joints, q, g):
    """Generalized gravity forces of the moving joints at `q`."""
    moving = [j for j in joints if j["type"] != "fixed"]
    pose = {"base_link": (np.eye(3), np.zeros(3))}
    origins = []
    k = 0
    for j in joints:
        r, p = pose[j["parent"]]
        p = p + r @ np.array(j["xyz"])
        r = r @ rotation(j["rpy"])
        if j["type"] != "fixed":
            origins.append((p, r @ np.array(j["axis"])))
            r = r @ about(j["axis"], q[k])
            k += 1
        pose[j["child"]] = (r, p)
    forces = []
    for i, (p_i, z_i) in enumerate(origins):
        moved = {j["child"] for j in joints[joints.index(moving[i]) :]}
        total = 0.0
        for link, m in links.items():
            if link in moved:
                r, p = pose[link]
                c = p + r @ np.array(m["com"])
                total += np.cross(z_i, c - p_i) @ (m["mass"] * g)
        forces.append(float(total))
    return forces


def snapped(angle):
    k = round(angle / (np.pi / 2))
    return k * np.pi / 2 if abs(angle - k * np.pi / 2) < 1e-4 else angle


def main():
    links, joints = read(sys.argv[1])
    if "--right-angles" in sys.argv[3:]:
        for j in joints:
            j["rpy"] = [snapped(a) for a in j["rpy"]]
    g = np.array([0.0, 0.0, float(sys.argv[2])])
    poses = [vector(line) for line in sys.stdin if line.strip()]
    print(
        json.dumps(
            {
                "links": links,
                "joints": joints,
                "gravity": [gravity_forces(links, joints, q, g) for q in poses],
            }
        )
    )


if __name__ == "__main__":
    main()
