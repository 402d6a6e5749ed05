//! cosim's own nodes: the plant, observer and controller loops that
//! `cosim node ROLE` runs, on host A or joined from host B.

use bus::{Role, control, status};
use supervisor::engine::{build_controller, build_observer, build_plant, step_count};
use supervisor::scenario::Scenario;

use crate::remote::{Connect, Uplink};
use crate::transport::{RecvError, StopReason, Wake};
use node::NodeError;
use node::shell::{Ports, Shell, next, next_remote, publish, publish_command, publish_estimate};

/// Runs the node `role` of run `run_id` until the supervisor stops it.
pub fn run_node(role: Role, run_id: &str, wake: Wake) -> Result<(), NodeError> {
    // Ctrl-C reaches the whole process group: the supervisor decides.
    // SAFETY: setting a signal disposition to SIG_IGN is always sound.
    // A terminal's hang-up too: the supervisor ends the run and stops us.
    // SAFETY: setting signal dispositions to SIG_IGN is always sound.
    unsafe {
        libc::signal(libc::SIGINT, libc::SIG_IGN);
        libc::signal(libc::SIGHUP, libc::SIG_IGN);
    }
    crate::transport::quiet_iceoryx();
    let shell = Shell::join(run_id, role, wake)?;
    finish_node(&shell, role, node_body(&shell, role))
}

/// Runs node `role` on another host than the supervisor's: connects to
/// `to.endpoint`, joins the run it offers and runs until the supervisor
/// stops it or is gone (docs/ARCHITECTURE.md, "Two hosts").
pub fn run_remote_node(role: Role, to: &Connect, wake: Wake) -> Result<(), NodeError> {
    if !matches!(role, Role::Observer | Role::Controller) {
        return Err(NodeError::NotRemote(role));
    }
    crate::transport::quiet_iceoryx();
    let shell = Shell::join_remote(to, role, wake)?;
    let result = finish_node(&shell, role, node_body(&shell, role));
    if shell.remote().is_some_and(|up| up.split().relay() == role) {
        crate::discovery::remove_hosts(shell.graph.run());
    }
    result
}

/// Says BYE, or ERROR with the message, and returns `result`.
fn finish_node(shell: &Shell, role: Role, result: Result<(), NodeError>) -> Result<(), NodeError> {
    // Told to stop before the run began (a start-up that failed elsewhere): not this node's error.
    let result = match result {
        Err(NodeError::Transport(RecvError::Stopped(StopReason::Requested))) => Ok(()),
        r => r,
    };
    match &result {
        Ok(()) => shell.say(status::BYE, 0, ""),
        Err(e) => {
            tracing::error!("{role} node: {e}");
            shell.say(status::ERROR, 0, &e.to_string());
        }
    }
    result
}

fn node_body(shell: &Shell, role: Role) -> Result<(), NodeError> {
    shell.say(status::HELLO, 0, "");
    let text = shell.config()?;
    let loaded =
        supervisor::scenario::load_checked("<scenario from the supervisor>", &text).map_err(|e| NodeError::Scenario(e.to_string()))?;
    // Ports after the scenario: its [placement] says which hops stay on
    // this host. The supervisor starts the run only once every node is READY.
    let ports = Ports::open(&shell.graph, role, &loaded.scenario.placement)?;
    supervisor::with_dof!(loaded.dof, N => node_loop::<N>(shell, &loaded.scenario, ports))
}

fn node_loop<const N: usize>(shell: &Shell, s: &Scenario, ports: Ports) -> Result<(), NodeError> {
    let steps = step_count(s);
    let run = shell.run;
    match ports {
        Ports::Plant(input, output) => {
            let mut plant = build_plant::<N>(s, run).map_err(built)?;
            shell.say(status::READY, 0, "");
            shell.wait_control(control::START)?;
            publish(shell, &output, plant.sense(0), 0)?;
            for k in 0..steps {
                let Some(a) = next(shell, &input, "Actuation", "supervisor", k)? else { return Ok(()) };
                plant.push(&a);
                plant.advance_to(a.next_sample);
                if let Some(e) = plant.failure() {
                    return Err(NodeError::Plant(e.to_string()));
                }
                publish(shell, &output, plant.sense(k + 1), k + 1)?;
            }
        }
        Ports::Observer(input, output) => {
            let mut obs = build_observer::<N>(s).map_err(built)?;
            shell.say(status::READY, 0, "");
            shell.wait_control(control::START)?;
            for k in 0..=steps {
                let m = match &input {
                    Some(input) => next(shell, input, "Measurement", "supervisor", k)?,
                    None => next_remote(shell, k, "Measurement", Uplink::recv_measurement)?,
                };
                let Some(m) = m else { return Ok(()) };
                publish_estimate(shell, output.as_ref(), obs.update(&m), k)?;
            }
        }
        Ports::Controller(input, output) => {
            let mut ctl = build_controller::<N>(s, run).map_err(built)?;
            // The law's diagnostic names: the trace's columns for Command.aux.
            shell.say(status::READY, 0, &bus::aux_names_text(ctl.aux_names()).map_err(NodeError::User)?);
            shell.wait_control(control::START)?;
            for k in 0..=steps {
                let e = match &input {
                    Some(input) => next(shell, input, "Estimate", "observer", k)?,
                    None => next_remote(shell, k, "Estimate", Uplink::recv_estimate)?,
                };
                let Some(e) = e else { return Ok(()) };
                let command = ctl.update(&e);
                if let Some(why) = ctl.failure() {
                    return Err(NodeError::Controller(why.to_string()));
                }
                publish_command(shell, output.as_ref(), &e, command, k)?;
            }
        }
    }
    // The run is over: wait for the supervisor's stop.
    match shell.wait_control(u32::MAX) {
        Err(RecvError::Stopped(_)) | Ok(_) => Ok(()),
        Err(e) => Err(e.into()),
    }
}

/// A part of the graph that could not be built, as the node's error.
fn built(e: supervisor::engine::BuildError) -> NodeError {
    NodeError::Build(e.to_string())
}
