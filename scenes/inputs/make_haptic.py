#!/usr/bin/env python3
"""Writes haptic-session.csv: a synthetic tele-operation input (translation only).

A surgeon's hand position is modelled as a sum of slow sinusoids per axis (lateral sweeps,
a little insertion and retraction), faded in and out; the file holds its time derivative
sampled at 250 Hz (pivot interpolates between samples), as a haptic console streaming Cartesian velocity would. Deterministic:
the coefficients are fixed, so the file is reproducible byte for byte.
"""
import math
import os

RATE_HZ = 250
DURATION_S = 20.0
FADE_S = 1.0
# (amplitude m, frequency Hz, phase rad) per axis, base frame.
TERMS = {
    "x": [(0.020, 0.11, 0.0), (0.008, 0.37, 1.1), (0.002, 0.83, 2.0)],
    "y": [(0.0015, 0.09, 0.7), (0.0012, 0.29, 2.4), (0.0006, 0.71, 0.3)],
    "z": [(0.006, 0.13, 1.9), (0.003, 0.47, 0.4)],
}


def envelope(t):
    """Smoothstep fade-in and fade-out, and its derivative."""
    def s(x):
        return x * x * (3 - 2 * x), 6 * x * (1 - x)
    if t < FADE_S:
        g, dg = s(t / FADE_S)
        return g, dg / FADE_S
    if t > DURATION_S - FADE_S:
        g, dg = s((DURATION_S - t) / FADE_S)
        return g, -dg / FADE_S
    return 1.0, 0.0


def velocity(axis, t):
    g, dg = envelope(t)
    p = sum(a * (math.sin(2 * math.pi * f * t + ph) - math.sin(ph)) for a, f, ph in TERMS[axis])
    dp = sum(a * 2 * math.pi * f * math.cos(2 * math.pi * f * t + ph) for a, f, ph in TERMS[axis])
    return dg * p + g * dp


def main():
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "haptic-session.csv")
    with open(path, "w", newline="\n") as f:
        f.write("# synthetic haptic session, written by make_haptic.py\n")
        f.write("t_s,vx,vy,vz,wx,wy,wz\n")
        for k in range(int(DURATION_S * RATE_HZ) + 1):
            t = k / RATE_HZ
            v = [velocity(a, t) for a in "xyz"]
            f.write(f"{t:.3f},{v[0]:.7f},{v[1]:.7f},{v[2]:.7f},0,0,0\n")


if __name__ == "__main__":
    main()
