"""FMPy as the master of an FMU on a fixed grid: prints, as JSON on its
last line, the recorded time and OUTPUTS at every step of STEP seconds up
to STOP. With --input NAME, that input follows sin(t), held over each step
(a step table, so FMPy's linear interpolation cannot blend two rows);
with --start NAME=VALUE, a parameter's value. With --model-exchange
SOLVER, FMPy integrates the FMU's model-exchange interface with its
SOLVER (Euler at STEP, or CVode to --rtol R); else it steps its
co-simulation interface.

usage: fmu_simulate.py FMU STEP STOP OUTPUT... [--input NAME] [--start NAME=VALUE]
                       [--model-exchange Euler|CVode] [--rtol R]
"""
import json
import math
import sys

import numpy as np
from fmpy import simulate_fmu

args = sys.argv[1:]
input_name = None
if "--input" in args:
    i = args.index("--input")
    input_name = args[i + 1]
    args = args[:i] + args[i + 2:]
start_values = {}
if "--start" in args:
    i = args.index("--start")
    name, value = args[i + 1].split("=")
    start_values[name] = float(value)
    args = args[:i] + args[i + 2:]
def option(name):
    global args
    if name not in args:
        return None
    i = args.index(name)
    value = args[i + 1]
    args = args[:i] + args[i + 2:]
    return value


solver = option("--model-exchange")
rtol = option("--rtol")
fmu, step, stop, outputs = args[0], float(args[1]), float(args[2]), args[3:]
n = round(stop / step)
table = None
if input_name:
    rows = []
    for k in range(n + 1):
        t0, t1 = k * step, (k + 1) * step
        rows += [(t0, math.sin(t0)), (t1, math.sin(t0))]
    table = np.array(rows, dtype=[("time", np.float64), (input_name, np.float64)])
kind = {"fmi_type": "ModelExchange", "solver": solver} if solver else {"fmi_type": "CoSimulation"}
if rtol:
    kind["relative_tolerance"] = float(rtol)
result = simulate_fmu(fmu, start_time=0.0, stop_time=stop, step_size=step, output_interval=step, input=table,
                      output=outputs, start_values=start_values, **kind)
# Each number as its shortest repr, a string: parsed exactly on the Rust side.
print(json.dumps({c: [repr(float(v)) for v in result[c]] for c in ["time"] + outputs}))
