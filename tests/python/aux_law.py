"""A Python PD with diagnostics, for tests/python.rs: it names them when it
joins (``aux_names``) and sends ``t_sq`` = t² and, per joint, ``ehat_i`` =
q̂_i − q_ref,i with each reply: values the test recomputes from the trace's
own ``t``, ``qhat*`` and ``qref*`` columns."""

import cosim

with cosim.ControllerNode(aux_names=["t_sq", "ehat_1", "ehat_2", "ehat_3"]) as node:
    for step in node:
        e, ed = step.q - step.q_ref, step.qd - step.qd_ref
        node.reply(-200.0 * e - 30.0 * ed, ed + e, aux=[step.t * step.t, *e])
