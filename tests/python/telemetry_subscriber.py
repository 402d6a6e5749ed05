"""Subscribes to a running cosim graph's telemetry with only the iceoryx2
PyPI package, and writes every sample it received as JSON lines.

Usage: telemetry_subscriber.py RUN_ID OUT.jsonl [TIMEOUT_S]

It waits up to TIMEOUT_S for the service `cosim/<RUN_ID>/telemetry`, then
reads until no sample came for 2 s after the first one. The payload layout
is docs/protocol.md's.
"""

import ctypes
import json
import sys
import time

import iceoryx2 as iox2

J = ctypes.c_double * 12


class Header(ctypes.Structure):
    _fields_ = [
        ("run", ctypes.c_uint64),
        ("step", ctypes.c_uint64),
        ("t", ctypes.c_int64),
        ("stamp", ctypes.c_uint64),
        ("seq", ctypes.c_uint64),
    ]


class Telemetry(ctypes.Structure):
    _fields_ = [
        ("h", Header),
        ("dof", ctypes.c_uint32),
        ("safety", ctypes.c_uint32),
        ("faults", ctypes.c_uint64),
        ("every", ctypes.c_uint64),
        ("t", ctypes.c_double),
        ("rate", ctypes.c_double),
        ("realtime", ctypes.c_double),
        ("q", J),
        ("qref", J),
        ("e", J),
        ("qdhat", J),
        ("tau_cmd", J),
        ("tau_act", J),
    ]

    @staticmethod
    def type_name() -> str:
        return "cosim::Telemetry"


def main() -> int:
    run, out = sys.argv[1], sys.argv[2]
    timeout = float(sys.argv[3]) if len(sys.argv) > 3 else 30.0
    assert ctypes.sizeof(Telemetry) == 664, ctypes.sizeof(Telemetry)
    iox2.set_log_level_from_env_or(iox2.LogLevel.Error)
    node = iox2.NodeBuilder.new().create(iox2.ServiceType.Ipc)
    name = iox2.ServiceName.new(f"cosim/{run}/telemetry")
    start = time.monotonic()
    while True:
        try:
            service = node.service_builder(name).publish_subscribe(Telemetry).open()
            break
        except Exception as e:  # not created yet
            if time.monotonic() - start > timeout:
                print(f"no telemetry service for {run} within {timeout} s: {e}", file=sys.stderr)
                return 1
            time.sleep(0.005)
    subscriber = service.subscriber_builder().buffer_size(512).create()
    print("subscribed", flush=True)
    rows = []
    last = time.monotonic()
    while True:
        sample = subscriber.receive()
        if sample is None:
            if rows and time.monotonic() - last > 2.0:
                break
            if not rows and time.monotonic() - start > timeout:
                break
            time.sleep(0.001)
            continue
        m = sample.payload().contents
        n = m.dof
        rows.append(
            {
                "step": m.h.step,
                "t": repr(m.t),
                "dof": n,
                "every": m.every,
                "faults": m.faults,
                "safety": m.safety,
                "q": [repr(v) for v in m.q[:n]],
                "qref": [repr(v) for v in m.qref[:n]],
                "e": [repr(v) for v in m.e[:n]],
                "qdhat": [repr(v) for v in m.qdhat[:n]],
                "tau_cmd": [repr(v) for v in m.tau_cmd[:n]],
                "tau_act": [repr(v) for v in m.tau_act[:n]],
            }
        )
        del sample
        last = time.monotonic()
    with open(out, "w") as f:
        for r in rows:
            f.write(json.dumps(r) + "\n")
    print(f"received {len(rows)} samples", flush=True)
    return 0 if rows else 1


if __name__ == "__main__":
    sys.exit(main())
