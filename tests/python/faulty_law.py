"""A Python controller that misbehaves at one step, for tests/python.rs:
``faulty_law.py MODE K`` answers zero torque until step K, then ``kill``
(SIGKILL to itself), ``raise`` (an uncaught ZeroDivisionError in the law),
``sleep`` (3 s, past a 1 s step deadline) or ``short`` (one torque fewer
than the robot has joints); ``none`` never misbehaves. ``fork K MARKER``
never misbehaves either, but first prints to its standard output and starts
a child process (``MARKER`` in its command line) that would sleep 600 s."""

import os
import signal
import subprocess
import sys
import time

import numpy as np

import cosim


def law(step, at, mode, tau):
    if step.k == at:
        if mode == "kill":
            os.kill(os.getpid(), signal.SIGKILL)
        if mode == "raise":
            return 1 / 0
        if mode == "sleep":
            time.sleep(3)
        if mode == "short":
            return tau[:-1]
    return tau


def main():
    mode, at = sys.argv[1], int(sys.argv[2])
    if mode == "fork":
        print("the controller's own output", flush=True)
        subprocess.Popen([sys.executable, "-c", "import time; time.sleep(600)", sys.argv[3]])
    node = cosim.ControllerNode()
    tau = np.zeros(node.dof)
    # A plain loop, no `with`: an uncaught exception reaches the supervisor through cosim's excepthook.
    for step in node:
        node.reply(law(step, at, mode, tau))


if __name__ == "__main__":
    main()
