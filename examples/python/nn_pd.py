"""PD plus a small NumPy MLP adapted online from the sliding variable, as
cosim's controller node (issue 16's NN-augmented example):

    tau = -Kp e - Kd ė + W2ᵀ σ(W1ᵀ x),   s = ė + Λ e,   e = q̂ - q_ref,

with x = [e, ė, q_ref, q̇_ref, q̈_ref, 1], σ = tanh, and the two-layer
adaptation of Lewis, Yesildirek and Liu (1996) with e-modification, stepped
by forward Euler at the control period:

    Ẇ2 = -Γ2 (σ sᵀ + κ ‖s‖ W2),   Ẇ1 = -Γ1 (x (σ' ⊙ W2 s)ᵀ + κ ‖s‖ W1).

The network learns what the PD lacks on the true robot (gravity, friction,
the disturbance, the 20 % model error), so the tracking error shrinks as it
adapts. cosim starts it for configs/examples/python-nn-pd.toml.

    python examples/python/nn_pd.py --kp 200 --kd 30
"""

import argparse

import numpy as np

import cosim


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--kp", type=float, default=200.0, help="proportional gain, N·m/rad")
    p.add_argument("--kd", type=float, default=30.0, help="derivative gain, N·m·s/rad")
    p.add_argument("--lam", type=float, default=5.0, help="Λ of s = ė + Λ e, 1/s")
    p.add_argument("--hidden", type=int, default=16, help="hidden neurons")
    p.add_argument("--gamma1", type=float, default=2.0, help="hidden-layer adaptation gain")
    p.add_argument("--gamma2", type=float, default=200.0, help="output-layer adaptation gain")
    p.add_argument("--kappa", type=float, default=0.01, help="e-modification gain")
    p.add_argument("--seed", type=int, default=0, help="seed of the hidden layer's initial weights")
    a = p.parse_args()
    with cosim.ControllerNode() as node:
        n, dt = node.dof, node.period
        rng = np.random.default_rng(a.seed)
        w1 = rng.normal(0.0, 1.0 / np.sqrt(5 * n + 1), size=(5 * n + 1, a.hidden))
        w2 = np.zeros((a.hidden, n))
        x = np.empty(5 * n + 1)
        x[-1] = 1.0
        for step in node:
            e = step.q - step.q_ref
            ed = step.qd - step.qd_ref
            s = ed + a.lam * e
            x[:n], x[n : 2 * n], x[2 * n : 3 * n], x[3 * n : 4 * n], x[4 * n : 5 * n] = e, ed, step.q_ref, step.qd_ref, step.qdd_ref
            h = np.tanh(x @ w1)
            node.reply(-a.kp * e - a.kd * ed + h @ w2, s)
            # Adapt after the reply: the step's torque used the weights as they were.
            ns = a.kappa * np.linalg.norm(s)
            back = (1.0 - h * h) * (w2 @ s)
            w2 -= dt * a.gamma2 * (np.outer(h, s) + ns * w2)
            w1 -= dt * a.gamma1 * (np.outer(x, back) + ns * w1)


if __name__ == "__main__":
    main()
