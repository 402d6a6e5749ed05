//! An external controller that misbehaves at one step, for tests/external.rs:
//! `faulty-controller MODE K` answers zero torque until step K, then
//! `kill` (SIGKILL to itself), `sleep` (3 s, past a 1 s step deadline) or
//! `short` (one torque fewer than the robot has joints).

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (mode, at) = (args[0].clone(), args[1].parse::<u64>().expect("step"));
    let mut node = node::ControllerNode::from_env().expect("join");
    let n = node.dof();
    let tau = [0.0; 7];
    while let Some(step) = node.next() {
        let step = step.expect("step");
        if step.k == at {
            match mode.as_str() {
                // SAFETY: raise has no preconditions.
                "kill" => unsafe {
                    libc::raise(libc::SIGKILL);
                },
                "sleep" => std::thread::sleep(std::time::Duration::from_secs(3)),
                "short" => {
                    node.reply(&tau[..n - 1]).expect("reply");
                    continue;
                }
                m => panic!("unknown mode {m}"),
            }
        }
        node.reply(&tau[..n]).expect("reply");
    }
}
