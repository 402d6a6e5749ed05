#!/usr/bin/env python3
"""Reference values of M(q), C(q,q̇)q̇ and G(q) from Pinocchio for the UR5 and
Franka Panda URDFs in robots/, at seeded random states: the fixture of
plant/tests/urdf.rs.

    pip install pin            # Pinocchio's Python package
    python3 scripts/pinocchio_fixture.py

writes plant/tests/fixtures/pinocchio.json. Per robot: the URDF path, the
chain (base_link, tip_link, locked joints: the same selection the Rust test
asks plant::urdf for), the joint names in Pinocchio's order, gravity, and
100 states with

- m:   pin.crba (upper triangle) symmetrised, row-major;
- cqd: pin.nonLinearEffects − pin.computeGeneralizedGravity;
- g:   pin.computeGeneralizedGravity.

Chains: UR5, the whole arm (6 joints; the fixed ee_link, tool0 and base are
merged by both parsers). Panda, the 7-joint arm from panda_link0 to
panda_hand; the two finger joints (prismatic, the second a mimic of the
first) are locked at 0.02 m each: pin.buildReducedModel merges the fingers
into the hand at that opening, as plant::urdf does with `locked`.

Panda on a rail (robots/panda/panda_rail.urdf): the same Panda chain under a
prismatic linear axis, 8 joints. Snake12 (robots/snake12/snake12.urdf):
a synthetic 12-joint arm, the whole chain. Both come after the others, so
the rng gives the earlier robots the states they had.

Oblique (plant/tests/fixtures/oblique.urdf), a synthetic robot with
oblique unnormalised axes, a prismatic and a continuous joint, a fixed side
branch and j_lock locked at 0.7 rad between moving joints: 4 joints.

States: q uniform within each joint's position limits (±π for a continuous
joint, whose Pinocchio configuration is (cos q, sin q); the fixture stores
q), q̇ uniform within ± its velocity limit (2 where the URDF gives none);
numpy default_rng, seed 17.

It also writes plant/tests/fixtures/pinocchio_fk.json, the tip positions
of plant/src/tip.rs's test: per robot the frame FK_TIP names (UR5's tool0
and Oblique's tool, fixed links beyond the last moving joint, and Panda's
hand) at 50 configurations drawn as above (numpy default_rng, seed 23),
each with p = data.oMf[frame].translation after
pin.framesForwardKinematics, in the base frame (m).
It also writes plant/tests/fixtures/pinocchio_friction.json: forward
dynamics with each joint's `<dynamics damping friction>` as Pinocchio reads
them (model.damping d, model.friction f), q̈ = pin.aba(q, q̇, τ) with
τ = −d·q̇ − f·sign(q̇) (sign(0) = 0), for the torso fixture
(plant/tests/fixtures/torso.urdf: a TIAGo-like prismatic lift and a
two-joint arm; its wheel, a moving joint off the base that plant::urdf
leaves out, is locked in Pinocchio) and the Panda (damping 0.003). Per
robot: 100 states (seed 23) with `qdd`, and 0.5 s of free motion (τ = the
friction alone) by classic RK4 at h = 1 ms from a fixed state, every 10th
step, with the friction and without it (`free`, `free_frictionless`).
"""

import hashlib
import json
import pathlib
import platform
import sys

import numpy as np
import pinocchio as pin

ROOT = pathlib.Path(__file__).resolve().parent.parent
OUT = ROOT / "plant/tests/fixtures/pinocchio.json"
OUT_FK = ROOT / "plant/tests/fixtures/pinocchio_fk.json"
OUT_FRICTION = ROOT / "plant/tests/fixtures/pinocchio_friction.json"
SEED = 17
SEED_FK = 23
STATES = 100
STATES_FK = 50
FK_TIP = {"ur5": "tool0", "panda": "panda_hand", "oblique": "tool", "panda_rail": "panda_hand", "snake12": "tip"}

ROBOTS = [
    {"name": "ur5", "urdf": "robots/ur5/ur5_robot.urdf", "base_link": None, "tip_link": None, "locked": {}},
    {
        "name": "panda",
        "urdf": "robots/panda/panda.urdf",
        "base_link": None,
        "tip_link": "panda_hand",
        "locked": {"panda_finger_joint1": 0.02, "panda_finger_joint2": 0.02},
    },
    {
        "name": "oblique",
        "urdf": "plant/tests/fixtures/oblique.urdf",
        "base_link": None,
        "tip_link": None,
        "locked": {"j_lock": 0.7},
    },
    # More than 7 joints (scripts/long_chains.py writes both URDFs).
    {
        "name": "panda_rail",
        "urdf": "robots/panda/panda_rail.urdf",
        "base_link": None,
        "tip_link": "panda_hand",
        "locked": {"panda_finger_joint1": 0.02, "panda_finger_joint2": 0.02},
    },
    {"name": "snake12", "urdf": "robots/snake12/snake12.urdf", "base_link": None, "tip_link": None, "locked": {}},
]


FRICTION_ROBOTS = [
    {
        "name": "torso",
        "urdf": "plant/tests/fixtures/torso.urdf",
        "base_link": None,
        "tip_link": "forearm",
        "locked": {},
        "left_out": ["wheel_joint"],
        "q0": [0.2, 0.3, -0.4],
        "qd0": [-0.05, 0.5, -0.8],
    },
    {
        "name": "panda",
        "urdf": "robots/panda/panda.urdf",
        "base_link": None,
        "tip_link": "panda_hand",
        "locked": {"panda_finger_joint1": 0.02, "panda_finger_joint2": 0.02},
        "left_out": [],
        "q0": [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785],
        "qd0": [0.3, -0.2, 0.4, 0.1, -0.5, 0.2, 0.6],
    },
]
FRICTION_SEED = 23
FREE_H = 1e-3
FREE_STEPS = 500
FREE_EVERY = 10


def model_of(robot: dict) -> pin.Model:
    """The fixed-base Pinocchio model of the robot's chain (locked joints,
    and the moving joints plant::urdf leaves out, removed)."""
    full = pin.buildModelFromUrdf(str(ROOT / robot["urdf"]))
    held = {**robot["locked"], **{name: 0.0 for name in robot.get("left_out", [])}}
    if not held:
        return full
    q_ref = pin.neutral(full)
    ids = []
    for name, value in held.items():
        jid = full.getJointId(name)
        assert jid < full.njoints, f"{name}: no such joint"
        j = full.joints[jid]
        q_ref[j.idx_q : j.idx_q + j.nq] = [np.cos(value), np.sin(value)] if j.nq == 2 else [value]
        ids.append(jid)
    return pin.buildReducedModel(full, ids, q_ref)


def sample(model: pin.Model, rng: np.random.Generator) -> tuple:
    """One joint angle per joint (θ, also for a continuous joint, whose
    Pinocchio configuration is (cos θ, sin θ)), q̇, and Pinocchio's q."""
    theta, qd, q_pin = [], [], pin.neutral(model)
    for j in model.joints[1:]:
        lo, hi = model.lowerPositionLimit[j.idx_q], model.upperPositionLimit[j.idx_q]
        if j.nq == 2 or not (np.isfinite(lo) and np.isfinite(hi)):
            lo, hi = -np.pi, np.pi
        vmax = model.velocityLimit[j.idx_v]
        vmax = vmax if np.isfinite(vmax) and vmax > 0 else 2.0
        t, v = rng.uniform(lo, hi), rng.uniform(-vmax, vmax)
        q_pin[j.idx_q : j.idx_q + j.nq] = [np.cos(t), np.sin(t)] if j.nq == 2 else [t]
        theta.append(t)
        qd.append(v)
    return np.array(theta), np.array(qd), q_pin


def states(model: pin.Model, rng: np.random.Generator) -> list:
    data = model.createData()
    out = []
    for _ in range(STATES):
        theta, qd, q = sample(model, rng)
        m = pin.crba(model, data, q).copy()
        m = np.triu(m) + np.triu(m, 1).T
        g = pin.computeGeneralizedGravity(model, data, q).copy()
        nle = pin.nonLinearEffects(model, data, q, qd).copy()
        out.append(
            {"q": theta.tolist(), "qd": qd.tolist(), "m": m.tolist(), "cqd": (nle - g).tolist(), "g": g.tolist()}
        )
    return out


def tips(robot: dict, model: pin.Model, rng: np.random.Generator) -> list:
    """The tip frame's base-frame position at STATES_FK configurations."""
    data = model.createData()
    frame = model.getFrameId(FK_TIP[robot["name"]])
    assert frame < len(model.frames), f"{FK_TIP[robot['name']]}: no such frame"
    out = []
    for _ in range(STATES_FK):
        theta, _, q = sample(model, rng)
        pin.framesForwardKinematics(model, data, q)
        out.append({"q": theta.tolist(), "p": data.oMf[frame].translation.tolist()})
    return out


def friction_torque(model: pin.Model, qd: np.ndarray) -> np.ndarray:
    """τ = −d·q̇ − f·sign(q̇) with Pinocchio's own reading of <dynamics>."""
    return -model.damping * qd - model.friction * np.sign(qd)


def free_motion(model: pin.Model, q0: list, qd0: list, friction: bool) -> list:
    """Classic RK4 of q̈ = aba(q, q̇, τ_friction) (τ = 0 without friction),
    [t, q, q̇] every FREE_EVERY steps from t = 0."""
    data = model.createData()

    def acc(q, qd):
        tau = friction_torque(model, qd) if friction else np.zeros(model.nv)
        return pin.aba(model, data, q, qd, tau).copy()

    q, v = np.array(q0, dtype=float), np.array(qd0, dtype=float)
    out = [{"t": 0.0, "q": q.tolist(), "qd": v.tolist()}]
    h, h2 = FREE_H, FREE_H * 0.5
    for k in range(1, FREE_STEPS + 1):
        k1q, k1v = v, acc(q, v)
        q2, v2 = q + k1q * h2, v + k1v * h2
        k2q, k2v = v2, acc(q2, v2)
        q3, v3 = q + k2q * h2, v + k2v * h2
        k3q, k3v = v3, acc(q3, v3)
        q4, v4 = q + k3q * h, v + k3v * h
        k4q, k4v = v4, acc(q4, v4)
        s = h / 6.0
        q, v = q + (k1q + (k2q + k3q) * 2.0 + k4q) * s, v + (k1v + (k2v + k3v) * 2.0 + k4v) * s
        if k % FREE_EVERY == 0:
            out.append({"t": k * h, "q": q.tolist(), "qd": v.tolist()})
    return out


def friction_fixture() -> dict:
    rng = np.random.default_rng(FRICTION_SEED)
    robots = []
    for robot in FRICTION_ROBOTS:
        model = model_of(robot)
        data = model.createData()
        states = []
        for _ in range(STATES):
            theta, qd, q = sample(model, rng)
            qdd = pin.aba(model, data, q, qd, friction_torque(model, qd)).copy()
            states.append({"q": theta.tolist(), "qd": qd.tolist(), "qdd": qdd.tolist()})
        robots.append(
            {
                **robot,
                "urdf_sha256": hashlib.sha256((ROOT / robot["urdf"]).read_bytes()).hexdigest(),
                "joints": list(model.names)[1:],
                "damping": model.damping.tolist(),
                "friction": model.friction.tolist(),
                "states": states,
                "free": free_motion(model, robot["q0"], robot["qd0"], True),
                "free_frictionless": free_motion(model, robot["q0"], robot["qd0"], False),
            }
        )
        print(f"{robot['name']}: damping {model.damping.tolist()}, friction {model.friction.tolist()}")
    return {"robots": robots}


def write(path: pathlib.Path, doc: dict, rows: list) -> None:
    """`doc` as JSON with each dict of `rows` on one line: diffable, and
    exact (json writes shortest round-trip floats)."""
    text = json.dumps(doc, indent=1)
    for row in rows:
        text = text.replace(json.dumps(row, indent=1).replace("\n", "\n" + " " * 4), json.dumps(row), 1)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text + "\n")
    print(f"wrote {path.relative_to(ROOT)} (Pinocchio {pin.__version__})")


def main() -> int:
    rng = np.random.default_rng(SEED)
    robots = []
    for robot in ROBOTS:
        model = model_of(robot)
        urdf = (ROOT / robot["urdf"]).read_bytes()
        robots.append(
            {
                **robot,
                "urdf_sha256": hashlib.sha256(urdf).hexdigest(),
                "joints": list(model.names)[1:],
                "gravity": model.gravity.linear.tolist(),
                "states": states(model, rng),
            }
        )
        print(f"{robot['name']}: {model.nv} joints {list(model.names)[1:]}")
    versions = {
        "generator": "scripts/pinocchio_fixture.py",
        "pinocchio_version": pin.__version__,
        "numpy_version": np.__version__,
        "python_version": platform.python_version(),
    }
    rng = np.random.default_rng(SEED_FK)
    fk = [
        {**{k: r[k] for k in ("name", "urdf", "base_link", "locked", "urdf_sha256")}, "tip_link": FK_TIP[r["name"]],
         "tips": tips(r, model_of(r), rng)}
        for r in robots
    ]
    write(OUT, {**versions, "seed": SEED, "robots": robots}, [s for r in robots for s in r["states"]])
    write(OUT_FK, {**versions, "seed": SEED_FK, "robots": fk}, [s for r in fk for s in r["tips"]])
    doc = {**versions, "seed": FRICTION_SEED, "h": FREE_H, **friction_fixture()}
    rows = [s for r in doc["robots"] for key in ("states", "free", "free_frictionless") for s in r[key]]
    write(OUT_FRICTION, doc, rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
