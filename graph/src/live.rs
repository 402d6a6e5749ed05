//! The live-command channel of a run: `cosim fault` (client) → supervisor
//! (server) over iceoryx2 request-response `cosim/<run>/fault`. A request
//! carries an opaque, bincode-encoded command; the supervisor decodes,
//! validates and answers with an acknowledgement.

use std::time::{Duration, Instant};

use iceoryx2::port::server::Server;
use iceoryx2::prelude::*;

use bus::live::{Ack, COMMAND_MAX, Request};

use crate::transport::{RecvError, StopReason, Svc};
use bus::names::{Channel, service};

fn transport(e: impl std::fmt::Debug) -> RecvError {
    RecvError::Transport(format!("{e:?}"))
}

/// Most `cosim fault` clients connected to one run at once; more wait
/// for a free slot (see [`request`]).
pub const MAX_CLIENTS: usize = 16;
/// Most nodes attached to the fault service at once (the supervisor, its
/// clients, and some waiting to become clients).
const MAX_NODES: usize = 2 * MAX_CLIENTS + 2;

type Factory = iceoryx2::service::port_factory::request_response::PortFactory<Svc, Request, (), Ack, ()>;
type Client = iceoryx2::port::client::Client<Svc, Request, (), Ack, ()>;

fn service_name(run: &str) -> Result<ServiceName, RecvError> {
    ServiceName::new(&service(run, Channel::Fault)).map_err(transport)
}

fn create(node: &Node<Svc>, run: &str) -> Result<Factory, RecvError> {
    node.service_builder(&service_name(run)?)
        .request_response::<Request, Ack>()
        .max_clients(MAX_CLIENTS)
        .max_servers(1)
        .max_nodes(MAX_NODES)
        .open_or_create()
        .map_err(transport)
}

/// How many `cosim fault` clients hold a slot of run `run`'s fault service
/// now (at most [`MAX_CLIENTS`]).
pub fn clients(run: &str) -> Result<usize, RecvError> {
    let node = NodeBuilder::new()
        .config(crate::root::config().map_err(RecvError::Transport)?)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<Svc>()
        .map_err(transport)?;
    Ok(open(&node, &service_name(run)?).map_err(transport)?.dynamic_config().number_of_clients())
}

/// Opens the fault service without asking for more than one client: a
/// service of any size will do.
fn open(node: &Node<Svc>, name: &ServiceName) -> Result<Factory, iceoryx2::service::builder::request_response::RequestResponseOpenError> {
    node.service_builder(name).request_response::<Request, Ack>().max_clients(1).max_servers(1).max_nodes(1).open()
}

/// What one try of a client to connect came to.
enum Connect {
    Connected(Box<(Client, Factory)>),
    /// Every client or node slot is taken: wait and try again.
    Busy,
    Failed(RecvError),
}

fn connect(node: &Node<Svc>, run: &str) -> Connect {
    use iceoryx2::service::builder::request_response::RequestResponseOpenError as Open;
    use iceoryx2::service::port_factory::client::ClientCreateError;
    let name = match service_name(run) {
        Ok(n) => n,
        Err(e) => return Connect::Failed(e),
    };
    let svc = match open(node, &name) {
        Ok(s) => s,
        Err(Open::ExceedsMaxNumberOfNodes) => return Connect::Busy,
        Err(e) => {
            tracing::debug!("opening the fault service of {run}: {e:?}");
            return Connect::Failed(RecvError::Stopped(StopReason::NoGraph(run.to_string())));
        }
    };
    match svc.client_builder().create() {
        Ok(c) => Connect::Connected(Box::new((c, svc))),
        Err(ClientCreateError::ExceedsMaxSupportedClients) => Connect::Busy,
        Err(e) => Connect::Failed(transport(e)),
    }
}

/// The supervisor's end.
pub struct LiveServer {
    server: Server<Svc, Request, (), Ack, ()>,
}

impl LiveServer {
    /// Serves run `run` on `node`.
    pub fn new(node: &Node<Svc>, run: &str) -> Result<Self, RecvError> {
        Ok(LiveServer { server: create(node, run)?.server_builder().create().map_err(transport)? })
    }

    /// Answers every pending request with `handle(request)`. A command
    /// whose answer cannot be sent has still taken effect: that is logged,
    /// naming the command's answer, as its client waits in vain.
    pub fn serve(&self, mut handle: impl FnMut(&Request) -> Ack) -> Result<usize, RecvError> {
        let mut n = 0;
        while let Some(active) = self.server.receive().map_err(transport)? {
            let ack = handle(active.payload());
            if let Err(e) = active.send_copy(ack) {
                tracing::warn!("{}", unacknowledged(&ack, &e));
            }
            n += 1;
        }
        Ok(n)
    }
}

/// The message of a live command whose acknowledgement `ack` was not sent.
fn unacknowledged(ack: &Ack, e: &dyn std::fmt::Debug) -> String {
    let done = if ack.accepted != 0 { "applied" } else { "refused" };
    format!("a live command was {done} ({}) but its acknowledgement could not be sent ({e:?}): the client will time out", ack.text())
}

/// Sends `bytes` to the supervisor of run `run` and waits for its answer.
pub fn request(run: &str, bytes: &[u8], timeout: Duration) -> Result<Ack, RecvError> {
    if bytes.len() > COMMAND_MAX {
        return Err(RecvError::TooLarge { what: "the command", bytes: bytes.len(), max: COMMAND_MAX });
    }
    let node = NodeBuilder::new()
        .config(crate::root::config().map_err(RecvError::Transport)?)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<Svc>()
        .map_err(transport)?;
    let start = Instant::now();
    // With every client slot taken (MAX_CLIENTS commands in flight), wait
    // for one to free up, within the same timeout; then refuse as busy.
    let mut pause = 2;
    let (client, svc) = *loop {
        match connect(&node, run) {
            Connect::Connected(c) => break c,
            Connect::Failed(e) => return Err(e),
            Connect::Busy if start.elapsed() > timeout => return Err(RecvError::Busy(timeout)),
            Connect::Busy => {
                // Spread the retries of clients that collided (pid-seeded jitter).
                std::thread::sleep(Duration::from_millis(pause + u64::from(std::process::id() % 7)));
                pause = (pause * 2).min(50);
            }
        }
    };
    let mut req = Request { run: bus::names::run_hash(run), len: bytes.len() as u32, bytes: [0; COMMAND_MAX] };
    req.bytes[..bytes.len()].copy_from_slice(bytes);
    // A supervisor that cannot be nudged is still polled every LIVE_POLL steps.
    let nudge = crate::transport::Nudge::new(&node, run).ok();
    // The server sees a new client at its next receive; retry until then.
    // Each try nudges the supervisor, which serves the fault service at the
    // step boundary after a nudge (and every LIVE_POLL steps regardless).
    let pending = loop {
        let sent = client.send_copy(req);
        if let Some(n) = &nudge {
            let _ = n.send();
        }
        match sent {
            Ok(p) if p.number_of_server_connections() > 0 => break p,
            _ if svc.dynamic_config().number_of_servers() == 0 => return Err(RecvError::Stopped(StopReason::SupervisorGone)),
            _ if start.elapsed() > timeout => return Err(RecvError::Timeout(timeout)),
            _ => std::thread::sleep(Duration::from_millis(5)),
        }
    };
    loop {
        if let Some(r) = pending.receive().map_err(transport)? {
            return Ok(*r);
        }
        // The supervisor ended without answering (a run that finished, or
        // was stopped, while this request waited); the answer may have
        // come just before its request was dropped, so look once more.
        if !pending.is_connected() {
            return pending.receive().map_err(transport)?.map(|r| *r).ok_or(RecvError::Stopped(StopReason::SupervisorGone));
        }
        if start.elapsed() > timeout {
            return Err(RecvError::Timeout(timeout));
        }
        std::thread::sleep(Duration::from_millis(2));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An injected send failure (a real one cannot be provoked on demand):
    /// the message says the command took effect, what it answered, and why
    /// the client hears nothing.
    #[test]
    fn an_unsent_acknowledgement_says_what_was_applied() {
        let ack = Ack::new(true, false, 42, 42_000_000, "injected fault 2 on joint 1");
        let m = unacknowledged(&ack, &iceoryx2::port::SendError::ConnectionCorrupted);
        assert!(m.contains("applied (injected fault 2 on joint 1)") && m.contains("ConnectionCorrupted") && m.contains("time out"), "{m}");
        let refused = Ack::new(false, false, 42, 42_000_000, "no such joint");
        assert!(unacknowledged(&refused, &"x").contains("refused (no such joint)"));
    }
}
