"""cosim.run with both engines (tests/python.rs): ``run_engines.py OUT``.
Checks, against the run directory's own files read with the standard
library, that the summary is summary.json and the structured trace holds
exactly the values of trace.csv; prints one JSON line per engine."""

import csv
import json
import math
import pathlib
import sys

import cosim

out = pathlib.Path(sys.argv[1])
sets = {"run.duration": 0.5, "metrics.window_start": 0.1, "controller.kind": "pd", "controller.kp": 200, "controller.kd": [30, 30, 30]}
for engine in ["in-process", "distributed"]:
    d = out / engine
    summary, trace = cosim.run(None, set=sets, engine=engine, out=d, name=f"py-{engine}-{out.name}")
    assert summary == json.loads((d / "summary.json").read_text()), "summary differs from summary.json"
    assert summary["engine"] == engine, summary["engine"]
    with open(d / "trace.csv", newline="") as f:
        rows = list(csv.reader(f))
    header, rows = rows[0], rows[1:]
    assert list(trace.dtype.names) == header, (trace.dtype.names, header)
    assert len(trace) == len(rows), (len(trace), len(rows))
    for i, row in enumerate(rows):
        for name, text in zip(header, row):
            v, want = trace[name][i], float(text)
            assert v == want or (math.isnan(v) and math.isnan(want)), (engine, i, name, v, text)
    print(json.dumps({"engine": engine, "status": summary["status"], "steps": summary["steps"], "rows": len(trace), "dir": str(d)}))
