# FMPy's own master loop over a drive FMU, for `cosim bench`'s (g) rows:
# per control step, per segment, the calls cosim makes (set the commands,
# set the velocities, step, get the torques, currents and voltages).
# argv: FMU, control steps, segments per step, segment length (s), command
# names, velocity names, output groups (';' between groups, ',' in one).
import json
import sys
import time

from fmpy import extract, read_model_description
from fmpy.fmi3 import FMU3Slave

path, steps, segments, h = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4])
md = read_model_description(path)
refs = {v.name: v.valueReference for v in md.modelVariables}
commands = [refs[n] for n in sys.argv[5].split(",")]
velocities = [refs[n] for n in sys.argv[6].split(",")]
outputs = [[refs[n] for n in g.split(",") if n in refs] for g in sys.argv[7].split(";")]
outputs = [g for g in outputs if g]
unzipped = extract(path)
fmu = FMU3Slave(
    guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bench"
)
fmu.instantiate()
fmu.enterInitializationMode()
fmu.exitInitializationMode()
tau, qd = [1.0] * len(commands), [0.1] * len(velocities)
t, sink = 0.0, 0.0
start = time.perf_counter()
for _ in range(steps * segments):
    fmu.setFloat64(commands, tau)
    fmu.setFloat64(velocities, qd)
    fmu.doStep(t, h)
    t += h
    for g in outputs:
        sink += fmu.getFloat64(g)[0]
elapsed = time.perf_counter() - start
fmu.terminate()
fmu.freeInstance()
print(json.dumps({"us_per_step": elapsed * 1e6 / steps, "sink": sink}))
