#!/usr/bin/env python3
"""Times Pinocchio's forward dynamics (ABA) on the 7-joint Panda of
robots/panda/panda.urdf (tip panda_hand, fingers locked at 0.02 m: the chain
of plant/benches/urdf.rs and plant/tests/urdf.rs) at the bench's state, for
comparison with `cargo bench -p cosim-plant --bench urdf` (urdf/panda/forward_dynamics).

Each figure is the best of 7 runs of 200,000 calls (timeit). Python's call
into Pinocchio costs time of its own (argument conversion by eigenpy, the
binding, the returned array), so the same calls are timed on an empty model
(0 joints: the whole call with no dynamics) and the difference is reported as
the estimate of ABA itself:

    pip install pin
    python3 scripts/pinocchio_bench.py
"""

import importlib.util
import pathlib
import platform
import sys
import timeit

import numpy as np
import pinocchio as pin

HERE = pathlib.Path(__file__).resolve().parent
CALLS = 200_000
REPEATS = 7

# The state of plant/benches/urdf.rs.
Q = [0.1, -0.4, 0.2, -1.8, 0.3, 1.2, 0.5]
QD = [0.3, -0.2, 0.4, 0.1, -0.5, 0.6, 0.2]
TAU = [1.0, -2.0, 0.5, 3.0, -0.2, 0.1, 0.05]


def panda() -> pin.Model:
    spec = importlib.util.spec_from_file_location("fixture", HERE / "pinocchio_fixture.py")
    fixture = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(fixture)
    return fixture.model_of(next(r for r in fixture.ROBOTS if r["name"] == "panda"))


def best_ns(stmt: str, env: dict) -> float:
    times = timeit.Timer(stmt, globals=env).repeat(repeat=REPEATS, number=CALLS)
    return min(times) / CALLS * 1e9


def main() -> int:
    model = panda()
    assert model.nv == 7
    data = model.createData()
    q, v, tau = (np.array(x) for x in (Q, QD, TAU))
    empty = pin.Model()
    e = np.zeros(0)
    env = {
        "pin": pin,
        "model": model,
        "data": data,
        "q": q,
        "v": v,
        "tau": tau,
        "empty": empty,
        "edata": empty.createData(),
        "e": e,
    }
    # The same answer as the Rust model at this state is checked in plant/tests/urdf.rs
    # (M, C, G at 100 states); here only the timing.
    aba = best_ns("pin.aba(model, data, q, v, tau)", env)
    aba_empty = best_ns("pin.aba(empty, edata, e, e, e)", env)
    crba_nle = best_ns("pin.crba(model, data, q); pin.nonLinearEffects(model, data, q, v)", env)
    loop = best_ns("pass", env)
    print(f"Pinocchio {pin.__version__}, numpy {np.__version__}, Python {platform.python_version()}")
    print(f"panda (7 joints) aba, per Python call:             {aba:8.1f} ns")
    print(f"aba on an empty model (call overhead):             {aba_empty:8.1f} ns")
    print(f"panda aba without the call overhead (estimate):    {aba - aba_empty:8.1f} ns")
    print(f"panda crba + nonLinearEffects, per Python pair:    {crba_nle:8.1f} ns")
    print(f"(empty timeit loop:                                 {loop:8.1f} ns)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
