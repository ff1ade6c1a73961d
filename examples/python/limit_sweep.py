"""Sweeps joint 2's speed limit on the paper's velocity-level scene and shows what the
limit costs: the tip's tracking (periods the tip task is scaled) and the port (the RCM
error the physics plant measures). Plots with matplotlib if it is installed.

    pip install ./crates/python matplotlib
    python examples/python/limit_sweep.py
"""

from pathlib import Path

import numpy as np

import pivot

SCENE = Path(__file__).resolve().parents[2] / "scenes" / "paper-velocity.toml"
JOINT = 1  # joint_2, counted from 0

base = pivot.Scene.load(SCENE)
nominal = float(base.limits["velocity_max"][JOINT])
rows = []
for share in np.linspace(0.4, 1.6, 4):
    limit = share * nominal
    scene = pivot.Scene.load(SCENE, set={"limits.joints.joint_2.velocity": limit})
    run = scene.run()
    scaled = float(np.mean(run.log["status.tip"] != "met"))
    rcm_um = 1e6 * float(np.max(run.log["rcm_measured_m"]))
    rows.append((limit, scaled, rcm_um))
    print(f"joint_2 ≤ {limit:.3f} rad/s: tip scaled {100 * scaled:5.1f} % of periods, "
          f"port error ≤ {rcm_um:6.1f} µm, {'passed' if run.passed else 'failed'}")

try:
    import matplotlib.pyplot as plt
except ImportError:
    print("(matplotlib is not installed: no figure)")
else:
    limits, scaled, rcm = map(np.array, zip(*rows))
    fig, left = plt.subplots()
    left.plot(limits, 100 * scaled, "o-", color="tab:blue")
    left.set_xlabel("joint_2 speed limit (rad/s)")
    left.set_ylabel("periods with the tip scaled (%)", color="tab:blue")
    right = left.twinx()
    right.plot(limits, rcm, "s--", color="tab:red")
    right.set_ylabel("measured RCM error, max (µm)", color="tab:red")
    fig.tight_layout()
    fig.savefig("limit_sweep.png", dpi=120)
    print("wrote limit_sweep.png")
