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
SEED = 17
SEED_FK = 23
STATES = 100
STATES_FK = 50
FK_TIP = {"ur5": "tool0", "panda": "panda_hand", "oblique": "tool"}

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
]


def model_of(robot: dict) -> pin.Model:
    """The fixed-base Pinocchio model of the robot's chain (locked joints removed)."""
    full = pin.buildModelFromUrdf(str(ROOT / robot["urdf"]))
    if not robot["locked"]:
        return full
    q_ref = pin.neutral(full)
    ids = []
    for name, value in robot["locked"].items():
        jid = full.getJointId(name)
        assert jid < full.njoints, f"{name}: no such joint"
        assert full.joints[jid].nq == 1
        q_ref[full.joints[jid].idx_q] = value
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


def write(path: pathlib.Path, doc: dict, key: str) -> None:
    """JSON with one state per line: diffable, and exact (json writes
    shortest round-trip floats)."""
    text = json.dumps(doc, indent=1)
    for r in doc["robots"]:
        for s in r[key]:
            text = text.replace(json.dumps(s, indent=1).replace("\n", "\n" + " " * 4), json.dumps(s), 1)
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
    doc = {
        "generator": "scripts/pinocchio_fixture.py",
        "pinocchio_version": pin.__version__,
        "numpy_version": np.__version__,
        "python_version": platform.python_version(),
        "seed": SEED,
        "robots": robots,
    }
    write(OUT, doc, "states")
    rng = np.random.default_rng(SEED_FK)
    fk = [
        {**{k: r[k] for k in ("name", "urdf", "base_link", "locked", "urdf_sha256")}, "tip_link": FK_TIP[r["name"]],
         "tips": tips(r, model_of(r), rng)}
        for r in robots
    ]
    write(OUT_FK, {**{k: v for k, v in doc.items() if k != "robots"}, "seed": SEED_FK, "robots": fk}, "tips")
    return 0


if __name__ == "__main__":
    sys.exit(main())
