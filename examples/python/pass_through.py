"""A user's observer in Python: the measured state as the estimate, as the
built-in ``pass_through`` (same trace byte for byte). Run by a scenario with
``[observer] kind = "external"``, ``command = ["python3",
"examples/python/pass_through.py"]``."""

import cosim

node = cosim.ObserverNode()
node.run(lambda step: (step.q, step.qd))
