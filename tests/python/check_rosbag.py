"""Opens a pivot MCAP recording as a ROS 2 bag with the `rosbags` package (a reader of
rosbag2 storage independent of the `mcap` packages) and checks it against the run's
log.csv.

Usage: python3 check_rosbag.py RUN.mcap LOG.csv [--body-wall K,C,KT,CT]
Checks: rosbags opens the file as a bag; every message of every topic deserializes with
the definitions the file carries (pivot_msgs/Period and Event among them); /pivot/period
holds one message a period whose t_s, rcm_error_m, scales, statuses and box equal
log.csv's to the last digit; /pivot/summary is summary JSON; on the physics plant
/pivot/trocar/wrench has one message a period in the cannula's frame. With --body-wall
(the scene's body wall: stiffness N/m, damping N s/m, tilt stiffness N m/rad, tilt damping
N m s/rad) each wrench must be the body wall's law recomputed from the recording's own
poses: the load k (x - x_rest) + c v on the wall, in the cannula's frame, with x from /tf's
cannula frame, x_rest from the cannula marker, v the poses' backward difference over the
period (and likewise the torque from the tilt). Rapier's end-of-step velocity departs from
that difference by under 1 mm/s, hence 5 mN and 1e-4 N m of slack.
Prints a JSON line of counts and the largest departures.
"""
import csv
import json
import math
import sys
from pathlib import Path

import numpy as np
from rosbags.highlevel import AnyReader


def matrix(q):
    """Rotation matrix of a geometry_msgs/Quaternion."""
    x, y, z, w = q.x, q.y, q.z, q.w
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def rotation_vector(r):
    """Axis times angle of a rotation matrix (small and moderate angles)."""
    angle = math.acos(max(-1.0, min(1.0, (np.trace(r) - 1) / 2)))
    v = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    return v * (0.5 if angle < 1e-8 else angle / (2 * math.sin(angle)))


def vector(v):
    return np.array([v.x, v.y, v.z])


def body_wall_departures(rest, poses, wrenches, law, period_s):
    """Largest |recorded - recomputed| force (N) and torque (N m) over the run."""
    k, c, kt, ct = law
    (x_rest, r_rest), previous = rest, rest
    worst = [0.0, 0.0]
    for (x, r), (force, torque) in zip(poses, wrenches):
        v = (x - previous[0]) / period_s
        w = rotation_vector(r @ previous[1].T) / period_s
        want_force = r.T @ (k * (x - x_rest) + c * v)
        want_torque = r.T @ (kt * rotation_vector(r @ r_rest.T) + ct * w)
        worst[0] = max(worst[0], float(np.abs(want_force - force).max()))
        worst[1] = max(worst[1], float(np.abs(want_torque - torque).max()))
        previous = (x, r)
    return worst


def main():
    mcap_path, log_path = Path(sys.argv[1]), sys.argv[2]
    with open(log_path, newline="") as f:
        rows = list(csv.reader(f))
    header, rows = rows[0], rows[1:]
    col = {h: i for i, h in enumerate(header)}
    lo = [i for i, h in enumerate(header) if h.startswith(("dq_lo.", "ddq_lo."))]
    law = None
    if "--body-wall" in sys.argv:
        law = [float(v) for v in sys.argv[sys.argv.index("--body-wall") + 1].split(",")]
    counts, periods, wrenches = {}, 0, 0
    rest, poses, wrench_values = None, [], []
    with AnyReader([mcap_path]) as reader:
        for connection, stamp, raw in reader.messages():
            msg = reader.deserialize(raw, connection.msgtype)
            topic = connection.topic
            counts[topic] = counts.get(topic, 0) + 1
            if topic == "/pivot/period":
                row = rows[periods]
                assert msg.t_s == float(row[col["t_s"]]), (periods, msg.t_s)
                assert msg.rcm_error_m == float(row[col["rcm_error_m"]]), periods
                assert msg.scale_tip == float(row[col["scale.tip"]]), periods
                assert msg.status_rcm == row[col["status.rcm"]], periods
                assert list(msg.box_lo) == [float(row[i]) for i in lo], periods
                if "rcm_measured_m" in col:
                    assert msg.rcm_measured_m == float(row[col["rcm_measured_m"]]), periods
                else:
                    assert math.isnan(msg.rcm_measured_m), periods
                assert stamp == round(msg.t_s * 1e9), (periods, stamp)
                periods += 1
            elif topic == "/pivot/summary":
                assert "rcm" in json.loads(msg.data), "summary is not summary.json"
            elif topic == "/pivot/trocar/wrench":
                assert msg.header.frame_id == "cannula"
                assert all(math.isfinite(v) for v in (msg.wrench.force.x, msg.wrench.torque.z))
                wrench_values.append((vector(msg.wrench.force), vector(msg.wrench.torque)))
                wrenches += 1
            elif topic == "/pivot/markers":
                (m,) = [m for m in msg.markers if m.ns == "cannula"]
                rest = (vector(m.pose.position), matrix(m.pose.orientation))
            elif topic == "/tf":
                for t in msg.transforms:
                    if t.child_frame_id == "cannula":
                        assert t.header.frame_id == "base_link", t.header.frame_id
                        poses.append((vector(t.transform.translation), matrix(t.transform.rotation)))
            elif topic == "/pivot/events":
                assert msg.event in ("estop", "rcm_lost", "insertion_limited"), msg.event
                assert msg.phase in ("start", "end"), msg.phase
    assert periods == len(rows), (periods, len(rows))
    assert wrenches in (0, periods), (wrenches, periods)
    assert ("rcm_measured_m" in col) == (wrenches > 0), "wrench on the physics plant only"
    report = {"periods": periods, "topics": counts}
    if law is not None:
        assert wrenches and len(poses) == wrenches, (len(poses), wrenches)
        period_s = float(rows[1][col["t_s"]]) - float(rows[0][col["t_s"]])
        force, torque = body_wall_departures(rest, poses, wrench_values, law, period_s)
        assert force < 5e-3 and torque < 1e-4, (force, torque)
        report["body_wall_departure"] = {"force_n": force, "torque_n_m": torque}
    print(json.dumps(report))


if __name__ == "__main__":
    main()
