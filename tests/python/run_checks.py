"""cosim.run's input checks (tests/python.rs): ``run_checks.py OUT FIFO``.
Prints one JSON line per case: the case and the ValueError's text, or
"ok". Each case that cosim run refuses must be refused here the same way."""

import json
import pathlib
import sys

import cosim

out, fifo = pathlib.Path(sys.argv[1]), sys.argv[2]
short = {"run.duration": 0.05, "metrics.window_start": 0}


def attempt(case, **kw):
    try:
        cosim.run(**kw)
        text = "ok"
    except ValueError as e:
        text = str(e)
    print(json.dumps({"case": case, "text": text}), flush=True)


attempt("first", scenario=None, set=short, engine="in-process", out=out / "kept", name="py-kept")
before = (out / "kept" / "trace.csv").read_bytes()
attempt("again", scenario=None, set={**short, "controller.kind": "pd"}, engine="in-process", out=out / "kept", name="py-kept")
assert (out / "kept" / "trace.csv").read_bytes() == before, "a refused run changed the directory"
attempt("forced", scenario=None, set={**short, "controller.kind": "pd"}, engine="in-process", out=out / "kept", name="py-kept", force=True)
assert (out / "kept" / "trace.csv").read_bytes() != before, "force=True did not replace the run"
attempt("zero", scenario="/dev/zero", engine="in-process", out=out / "zero")
attempt("fifo", scenario=fifo, engine="in-process", out=out / "fifo")
attempt("name", scenario=None, engine="in-process", out=out / "name", name="a b")
attempt("deadline", scenario=None, engine="distributed", out=out / "deadline", step_deadline=0.0)
attempt("external", scenario=sys.argv[3], engine="in-process", out=out / "external")
