"""A PD law as cosim's controller node, in Python: tau = -Kp e - Kd ė with
e = q̂ - q_ref, ė = q̂̇ - q̇_ref (and s = ė + e recorded as the trace's s*).

    python examples/python/pd.py --kp 200 --kd 30

cosim starts it for configs/examples/python-pd.toml. With the gains of a
built-in ``kind = "pd"`` it writes the same trace byte for byte: the same
float64 operations in the same order as controller/src/baseline.rs.
"""

import argparse

import numpy as np

import cosim


def gains(text: str, dof: int, name: str) -> np.ndarray:
    """One value for every joint, or a comma-separated list of one per joint."""
    v = np.array([float(x) for x in text.split(",")])
    if v.size == 1:
        return np.full(dof, v[0])
    if v.size != dof:
        raise ValueError(f"{name} has {v.size} values, the robot has {dof} joints")
    return v


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--kp", required=True, help="proportional gain(s), N·m/rad")
    p.add_argument("--kd", required=True, help="derivative gain(s), N·m·s/rad")
    a = p.parse_args()
    with cosim.ControllerNode() as node:
        kp, kd = gains(a.kp, node.dof, "--kp"), gains(a.kd, node.dof, "--kd")
        for step in node:
            e = step.q - step.q_ref
            ed = step.qd - step.qd_ref
            # -(Kp e) - Kd ė, as nalgebra computes -kp.component_mul(&e) - kd.component_mul(&ed).
            node.reply(-(kp * e) - kd * ed, ed + e)


if __name__ == "__main__":
    main()
