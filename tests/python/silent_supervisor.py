"""A supervisor that offers a run and never configures it: a Zenoh peer
written with Zenoh's own Python binding (tests/crosshost.rs).

Usage: silent_supervisor.py ENDPOINT RUN_ID ROLES

It listens on ENDPOINT (plain TCP), answers the offer (RUN_ID, host A,
ROLES: e.g. "controller"), holds the supervisor's liveliness token and the
subscriptions a remote node waits for, prints "ready" and then sends
nothing until its standard input closes.
"""

import sys

import zenoh


def main():
    endpoint, run, roles = sys.argv[1:4]
    c = zenoh.Config()
    for k, v in [
        ("mode", '"peer"'),
        ("listen/endpoints", f'["{endpoint}"]'),
        ("scouting/multicast/enabled", "false"),
        ("scouting/gossip/enabled", "false"),
    ]:
        c.insert_json5(k, v)
    session = zenoh.open(c)
    offer = f"{run}\nA\n{roles}".encode()
    queryable = session.declare_queryable("cosim/offer", lambda q: q.reply("cosim/offer", offer))
    token = session.liveliness().declare_token(f"cosim/{run}/alive/supervisor")
    subscribers = [session.declare_subscriber(f"cosim/{run}/{what}", lambda s: None) for what in ("status", "reply", "observed")]
    print("ready", flush=True)
    sys.stdin.read()
    for s in subscribers:
        s.undeclare()
    token.undeclare()
    queryable.undeclare()
    session.close()


if __name__ == "__main__":
    main()
