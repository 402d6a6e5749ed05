"""A hostile peer of cosim's two-host link, written with Zenoh's own Python
binding and no cosim code (tests/crosshost.rs).

Usage: hostile_peer.py MODE ENDPOINT [CA CERT KEY]

It dials ENDPOINT as host B would, then tries what an attacker would: read
the offer (the run id, host A and the remote roles), announce itself as the
run's remote controller (its liveliness token) and put a forged reply and a
forged ERROR status on the run's keys. MODE says what it holds:

  tcp       nothing: plain TCP (the link of `cosim run --insecure`);
  no-cert   QUIC with TLS, trusting host A's CA (it is not secret) but with
            no certificate of its own;
  cert      QUIC with mutual TLS and the certificate CERT / key KEY (of
            another CA, or of another graph);
  stall     as cert, then it subscribes to the run's measurement, control
            and progress and never reads them (until its standard input
            closes): a peer that would hold host A's blocking puts.

It prints one JSON object: "opened" (a session came up), "offer" (the
offer's text, or null), "announced" and "forged" (what it got out), and
"error" (why the session did not open). It exits 0 whatever it achieved:
the test judges the result.
"""

import json
import sys

import zenoh


def config(mode, endpoint, ca=None, cert=None, key=None):
    c = zenoh.Config()
    for k, v in [
        ("mode", '"client"'),
        ("connect/endpoints", json.dumps([endpoint])),
        ("scouting/multicast/enabled", "false"),
        ("scouting/gossip/enabled", "false"),
        ("transport/unicast/open_timeout", "3000"),
    ]:
        c.insert_json5(k, v)
    if mode in ("no-cert", "cert", "stall"):
        c.insert_json5("transport/link/tls/root_ca_certificate", json.dumps(ca))
        # The attacker does not care who host A is: no name check.
        c.insert_json5("transport/link/tls/verify_name_on_connect", "false")
    if mode in ("cert", "stall"):
        c.insert_json5("transport/link/tls/enable_mtls", "true")
        c.insert_json5("transport/link/tls/connect_certificate", json.dumps(cert))
        c.insert_json5("transport/link/tls/connect_private_key", json.dumps(key))
    return c


def main():
    mode, endpoint = sys.argv[1], sys.argv[2]
    ca, cert, key = (sys.argv[3:6] + [None, None, None])[:3]
    out = {"mode": mode, "opened": False, "offer": None, "announced": False, "forged": False, "error": None}
    try:
        session = zenoh.open(config(mode, endpoint, ca, cert, key))
    except Exception as e:  # zenoh.ZError: the link did not open
        out["error"] = str(e)
        print(json.dumps(out))
        return
    out["opened"] = True
    for reply in session.get("cosim/offer", timeout=3.0):
        if reply.ok is not None:
            out["offer"] = reply.ok.payload.to_bytes().decode("utf-8", "replace")
            break
    if mode == "stall":
        run = None
        while run is None:
            for reply in session.get("cosim/offer", timeout=1.0):
                if reply.ok is not None:
                    run = reply.ok.payload.to_bytes().decode("utf-8", "replace").split("\n")[0]
        held = [session.declare_subscriber(f"cosim/{run}/{w}", zenoh.handlers.FifoChannel(4)) for w in ("measurement", "control", "progress")]
        print(json.dumps({"mode": mode, "subscribed": run}), flush=True)
        sys.stdin.read()
        del held
        session.close()
        return
    if out["offer"] is not None:
        run = out["offer"].split("\n")[0]
        token = session.liveliness().declare_token(f"cosim/{run}/alive/controller")
        out["announced"] = True
        # A reply of absurd torques and an ERROR, in no valid framing: what
        # matters is whether host A's session lets them through.
        session.put(f"cosim/{run}/reply", b"\x00" * 64 + b"5000 N m")
        session.put(f"cosim/{run}/status", b"ERROR \x1b[31mforged\x1b[0m")
        out["forged"] = True
        token.undeclare()
    session.close()
    print(json.dumps(out))


if __name__ == "__main__":
    main()
