"""Computed-torque control on ``node.model()``, for tests/python.rs: the
built-in ``ctc`` law's formula (controller/src/baseline.rs, docs/papers/003.md
§5.9) in the same operation order,

    tau = M0(q) (q̈_ref − Kd ė − Kp e) + C0(q, q̇) q̇ + G0(q),   s = ė,

and at every step the model compared with elbow3's closed form of
docs/papers/000.md §2.4 and its Table A1 parameters, written out here in
NumPy: M0 symmetric positive definite, M0, C0 q̇ and G0 equal to the closed
form with masses and inertias scaled by ``[uncertainty] nominal_link_scale``
(the nominal model; m_scale, c_scale, g_scale scale only the true plant).

    ctc_model.py REPORT --kp 150 --kd 20

writes the largest deviations over the run to REPORT (JSON) once it ends.
"""

import argparse
import json

import numpy as np

import cosim

# docs/papers/000.md Table A1 (§2.3); g = 9.81 (A11).
L2, L3, LC2, LC3, G = 0.7, 0.6, 0.3477, 0.3142, 9.81
M2, M3 = 34.129, 15.612
I1ZZ = 0.5570
I2XX, I2YY, I2ZZ = 0.3080, 2.4655, 2.3938
I3XX, I3YY, I3ZZ = 0.0446, 0.7092, 0.7207


def closed_form(q, qd, k):
    """(M, C q̇, G) of docs/papers/000.md §2.4 with every link's mass and inertia times k."""
    m2, m3 = k * M2, k * M3
    i1zz, i2xx, i2yy, i2zz, i3xx, i3yy, i3zz = (k * v for v in (I1ZZ, I2XX, I2YY, I2ZZ, I3XX, I3YY, I3ZZ))
    s2, c2, s3, c3 = np.sin(q[1]), np.cos(q[1]), np.sin(q[2]), np.cos(q[2])
    s23, c23 = np.sin(q[1] + q[2]), np.cos(q[1] + q[2])
    r = L2 * c2 + LC3 * c23
    m11 = i1zz + i2xx * s2**2 + (i2zz + m2 * LC2**2) * c2**2 + i3xx * s23**2 + i3zz * c23**2 + m3 * r**2
    m22 = i2yy + i3yy + m2 * LC2**2 + m3 * (L2**2 + LC3**2 + 2 * L2 * LC3 * c3)
    m23 = i3yy + m3 * (LC3**2 + L2 * LC3 * c3)
    m33 = i3yy + m3 * LC3**2
    mass = np.array([[m11, 0, 0], [0, m22, m23], [0, m23, m33]])
    b2 = s2 * c2 * (i2xx - i2zz - m2 * LC2**2) + s23 * c23 * (i3xx - i3zz) - m3 * r * (L2 * s2 + LC3 * s23)
    b3 = s23 * c23 * (i3xx - i3zz) - m3 * r * LC3 * s23
    h3 = m3 * L2 * LC3 * s3
    c = np.array(
        [
            [b2 * qd[1] + b3 * qd[2], b2 * qd[0], b3 * qd[0]],
            [-b2 * qd[0], -h3 * qd[2], -h3 * (qd[1] + qd[2])],
            [-b3 * qd[0], h3 * qd[1], 0.0],
        ]
    )
    g3 = G * m3 * LC3 * c23
    grav = np.array([0.0, G * (m2 * LC2 + m3 * L2) * c2 + g3, g3])
    return mass, c @ qd, grav


def rel(a, b):
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1.0))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("report", help="JSON file written at the end")
    p.add_argument("--kp", type=float, required=True, help="Kp (1/s²)")
    p.add_argument("--kd", type=float, required=True, help="Kd (1/s)")
    a = p.parse_args()
    worst = {"steps": 0, "asymmetry": 0.0, "min_eigenvalue": np.inf, "m": 0.0, "cqd": 0.0, "g": 0.0}
    with cosim.ControllerNode() as node:
        assert node.scenario["robot"]["model"] == "elbow3", node.scenario["robot"]
        k = node.scenario.get("uncertainty", {}).get("nominal_link_scale", 1.0)
        for step in node:
            e = step.q - step.q_ref
            ed = step.qd - step.qd_ref
            v = step.qdd_ref - a.kd * ed - a.kp * e
            m, cqd, g = node.model(step.q, step.qd)
            node.reply(m @ v + cqd + g, ed)
            mc, cqdc, gc = closed_form(step.q, step.qd, k)
            worst["steps"] += 1
            worst["asymmetry"] = max(worst["asymmetry"], float(np.max(np.abs(m - m.T))))
            worst["min_eigenvalue"] = min(worst["min_eigenvalue"], float(np.min(np.linalg.eigvalsh(m))))
            for name, x, y in (("m", m, mc), ("cqd", cqd, cqdc), ("g", g, gc)):
                worst[name] = max(worst[name], rel(x, y))
    worst["nominal_link_scale"] = k
    with open(a.report, "w") as f:
        json.dump(worst, f)


if __name__ == "__main__":
    main()
