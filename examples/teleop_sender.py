#!/usr/bin/env python3
"""A hand-controller stand-in for `pivot teleop`: sends a figure-eight tip velocity as JSON
datagrams (scenes/README.md, "Live tele-operation"). Standard library only.

    python3 examples/teleop_sender.py --to 127.0.0.1:5005 --rate 1000 --seconds 20 \\
        --radius 0.02 --lap 5 --loss 0.1 --jitter-ms 2 --pause-at 8 --pause-s 1
"""
import argparse
import json
import math
import random
import socket
import time


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--to", default="127.0.0.1:5005", help="HOST:PORT pivot teleop listens on")
    p.add_argument("--rate", type=float, default=1000.0, help="datagrams per second")
    p.add_argument("--seconds", type=float, default=20.0, help="how long to send")
    p.add_argument("--radius", type=float, default=0.02, help="figure-eight half-width (m)")
    p.add_argument("--lap", type=float, default=5.0, help="seconds per lap")
    p.add_argument("--axis", default="y,z", help="the two base axes of the figure's plane")
    p.add_argument("--loss", type=float, default=0.0, help="share of datagrams not sent")
    p.add_argument("--jitter-ms", type=float, default=0.0, help="extra random delay (ms)")
    p.add_argument("--pause-at", type=float, default=None, help="stop sending at this time (s)")
    p.add_argument("--pause-s", type=float, default=0.0, help="... for this long")
    p.add_argument("--seed", type=int, default=1)
    a = p.parse_args()
    host, port = a.to.rsplit(":", 1)
    axes = ["xyz".index(c) for c in a.axis.split(",")]
    rng = random.Random(a.seed)
    sock = socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET, socket.SOCK_DGRAM)
    start = time.monotonic()
    seq = 0
    while True:
        t = time.monotonic() - start
        if t >= a.seconds:
            break
        seq += 1
        paused = a.pause_at is not None and a.pause_at <= t < a.pause_at + a.pause_s
        if not paused and rng.random() >= a.loss:
            w = 2.0 * math.pi / a.lap
            ramp = min(1.0, t / 0.5)
            v = [0.0, 0.0, 0.0]
            v[axes[0]] = a.radius * w * math.cos(w * t) * ramp
            v[axes[1]] = a.radius * w * math.cos(2.0 * w * t) * ramp
            msg = {"seq": seq, "t": t, "v": v, "w": [0.0, 0.0, 0.0], "clutch": True}
            sock.sendto(json.dumps(msg).encode(), (host, int(port)))
        due = start + seq / a.rate + rng.random() * a.jitter_ms * 1e-3
        time.sleep(max(0.0, due - time.monotonic()))


if __name__ == "__main__":
    main()
