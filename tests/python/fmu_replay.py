"""FMPy, as an independent FMI master, replays a cosim run through an FMU of
its plant: the input table holds the trace's applied torques tau_act, each
held from its row's t to the next (a step table, so FMPy's interpolation
cannot blend two rows), stepped at the trace's period. Prints, as JSON, the
validator's problems, the rows FMPy recorded and, per output q_j and qd_j,
the largest difference from the trace.

usage: fmu_replay.py ROBOT.fmu TRACE.csv PERIOD_S
"""
import csv
import json
import sys

import numpy as np
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

fmu, trace, period = sys.argv[1], sys.argv[2], float(sys.argv[3])
rows = list(csv.DictReader(open(trace)))
dof = sum(1 for c in rows[0] if c.startswith("tau_act"))
names = [f"q{j}" for j in range(1, dof + 1)] + [f"qd{j}" for j in range(1, dof + 1)]
md = read_model_description(fmu, validate=True)
inputs = [v.name for v in md.modelVariables if v.causality == "input"]
assert inputs == [f"tau{j}" for j in range(1, dof + 1)], inputs

t = [float(r["t"]) for r in rows]
t.append(t[-1] + period)
table = []
for k, r in enumerate(rows):
    tau = tuple(float(r[f"tau_act{j}"]) for j in range(1, dof + 1))
    table.append((t[k],) + tau)
    table.append((t[k + 1],) + tau)
dtype = np.dtype([("time", np.float64)] + [(n, np.float64) for n in inputs])
result = simulate_fmu(
    fmu, start_time=0.0, stop_time=t[-2], step_size=period, output_interval=period,
    input=np.array(table, dtype=dtype), output=names,
)
n = min(len(rows), len(result))
diff = {c: float(np.max(np.abs(result[c][:n] - np.array([float(r[c]) for r in rows[:n]])))) for c in names}
print(json.dumps({"problems": validate_fmu(fmu), "rows": len(result), "trace_rows": len(rows),
                  "max_abs": diff, "fmi_version": md.fmiVersion}))
