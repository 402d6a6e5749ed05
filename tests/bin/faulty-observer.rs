//! An external observer that misbehaves at one step, for tests/external.rs:
//! `faulty-observer MODE K` passes the measurement on until step K, then
//! `kill` (SIGKILL to itself), `short` (one joint fewer than the robot has)
//! or `nan` (a NaN velocity of joint 2).

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (mode, at) = (args[0].clone(), args[1].parse::<u64>().expect("step"));
    let mut node = node::ObserverNode::from_env().expect("join");
    let n = node.dof();
    while let Some(step) = node.next() {
        let step = step.expect("step");
        let (q, mut qd) = (step.q(), [0.0; 7]);
        qd[..n].copy_from_slice(step.qd());
        if step.k == at {
            match mode.as_str() {
                // SAFETY: raise has no preconditions.
                "kill" => unsafe {
                    libc::raise(libc::SIGKILL);
                },
                "short" => {
                    node.reply(&q[..n - 1], &qd[..n - 1]).expect("reply");
                    continue;
                }
                "nan" => qd[1] = f64::NAN,
                m => panic!("unknown mode {m}"),
            }
        }
        node.reply(q, &qd[..n]).expect("reply");
    }
}
