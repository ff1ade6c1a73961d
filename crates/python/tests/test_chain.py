"""pivot.Chain against `pivot kinematics`, and its Jacobian against finite differences
of its own forward kinematics."""

from __future__ import annotations

import json

import numpy as np

import pivot
from conftest import REPO, run_cli

URDF = REPO / "assets" / "robots" / "gen3_7dof_instrument.urdf"
BASE, TIP = "base_link", "tool_tip_link"


def chain() -> pivot.Chain:
    return pivot.Chain.from_urdf(URDF, BASE, TIP)


def test_chain_equals_the_command_line(cli, tmp_path):
    c = chain()
    rng = np.random.default_rng(5)
    q = rng.uniform(-2.0, 2.0, size=(40, c.dof))
    point = [0.01, -0.02, 0.03]
    path = tmp_path / "q.jsonl"
    path.write_text("".join(json.dumps(row) + "\n" for row in q.tolist()))
    args = ["kinematics", "--urdf", str(URDF), "--base", BASE, "--tip", TIP,
            "--point", "0.01,-0.02,0.03", "--q-file", str(path)]
    done = run_cli(cli, *args)
    assert done.returncode == 0, done.stderr
    lines = [json.loads(line) for line in done.stdout.splitlines()]
    poses, jacobians = c.fk(q, point=point), c.jacobian(q, point=point)
    assert poses.shape == (40, 4, 4) and jacobians.shape == (40, 6, c.dof)
    for k, line in enumerate(lines):
        assert poses[k].tolist() == line["T"], k
        assert jacobians[k].tolist() == line["J"], k
    # One vector gives the batch's row.
    assert c.fk(q[3], point=point).tolist() == poses[3].tolist()


def test_the_jacobian_is_the_derivative_of_the_pose():
    c = chain()
    rng = np.random.default_rng(11)
    h = 1e-6
    for q in rng.uniform(-2.0, 2.0, size=(20, c.dof)):
        jac = c.jacobian(q)
        for i in range(c.dof):
            e = np.zeros(c.dof)
            e[i] = h
            plus, minus = c.fk(q + e), c.fk(q - e)
            linear = (plus[:3, 3] - minus[:3, 3]) / (2 * h)
            d = plus[:3, :3] @ minus[:3, :3].T
            angular = np.array([d[2, 1] - d[1, 2], d[0, 2] - d[2, 0], d[1, 0] - d[0, 1]]) / (4 * h)
            assert np.allclose(jac[:3, i], linear, atol=1e-7), (q, i)
            assert np.allclose(jac[3:, i], angular, atol=1e-7), (q, i)


def test_batches_keep_their_axes():
    c = chain()
    q = np.zeros((2, 3, c.dof))
    assert c.fk(q).shape == (2, 3, 4, 4)
    assert c.jacobian(q).shape == (2, 3, 6, c.dof)
    assert c.joint_names[0] == "joint_1"
