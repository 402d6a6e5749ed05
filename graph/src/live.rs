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

fn port_factory(
    node: &Node<Svc>,
    run: &str,
    create: bool,
) -> Result<iceoryx2::service::port_factory::request_response::PortFactory<Svc, Request, (), Ack, ()>, RecvError> {
    let name = ServiceName::new(&service(run, Channel::Fault)).map_err(transport)?;
    let b = node.service_builder(&name).request_response::<Request, Ack>().max_clients(8).max_servers(1).max_nodes(16);
    if create { b.open_or_create().map_err(transport) } else { b.open().map_err(transport) }
}

/// The supervisor's end.
pub struct LiveServer {
    server: Server<Svc, Request, (), Ack, ()>,
}

impl LiveServer {
    /// Serves run `run` on `node`.
    pub fn new(node: &Node<Svc>, run: &str) -> Result<Self, RecvError> {
        Ok(LiveServer { server: port_factory(node, run, true)?.server_builder().create().map_err(transport)? })
    }

    /// Answers every pending request with `handle(request)`.
    pub fn serve(&self, mut handle: impl FnMut(&Request) -> Ack) -> Result<usize, RecvError> {
        let mut n = 0;
        while let Some(active) = self.server.receive().map_err(transport)? {
            let ack = handle(active.payload());
            let _ = active.send_copy(ack);
            n += 1;
        }
        Ok(n)
    }
}

/// Sends `bytes` to the supervisor of run `run` and waits for its answer.
pub fn request(run: &str, bytes: &[u8], timeout: Duration) -> Result<Ack, RecvError> {
    if bytes.len() > COMMAND_MAX {
        return Err(RecvError::TooLarge { what: "the command", bytes: bytes.len(), max: COMMAND_MAX });
    }
    let node = NodeBuilder::new().signal_handling_mode(SignalHandlingMode::Disabled).create::<Svc>().map_err(transport)?;
    let svc = port_factory(&node, run, false).map_err(|e| {
        tracing::debug!("opening the fault service of {run}: {e}");
        RecvError::Stopped(StopReason::NoGraph(run.to_string()))
    })?;
    let client = svc.client_builder().create().map_err(transport)?;
    let mut req = Request { run: bus::names::run_hash(run), len: bytes.len() as u32, bytes: [0; COMMAND_MAX] };
    req.bytes[..bytes.len()].copy_from_slice(bytes);
    // A supervisor that cannot be nudged is still polled every LIVE_POLL steps.
    let nudge = crate::transport::Nudge::new(&node, run).ok();
    let start = Instant::now();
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
            _ if start.elapsed() > timeout => return Err(RecvError::Timeout(timeout)),
            _ => std::thread::sleep(Duration::from_millis(5)),
        }
    };
    loop {
        if let Some(r) = pending.receive().map_err(transport)? {
            return Ok(*r);
        }
        if start.elapsed() > timeout {
            return Err(RecvError::Timeout(timeout));
        }
        std::thread::sleep(Duration::from_millis(2));
    }
}
