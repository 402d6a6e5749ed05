//! The live telemetry of a run: the supervisor publishes a decimated
//! [`Telemetry`] stream on `cosim/<run>/telemetry`, a publish-subscribe
//! service of iceoryx2's stock `ipc` service type (not the graph's
//! [`crate::service::FutexIpc`]), so that iceoryx2's own tools
//! (`iox2 service hz`) and its Python bindings can subscribe without cosim
//! (docs/protocol.md).
//!
//! Publishing costs the lockstep a modulo per step; at a decimated step one
//! loan, a write into shared memory and a send, no heap allocation. The
//! publisher overwrites the oldest sample of a slow subscriber, so no
//! subscriber can slow the graph.

use std::time::Duration;

use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::ipc;

pub use bus::telemetry::Telemetry;

use crate::transport::RecvError;

fn transport(e: impl std::fmt::Debug) -> RecvError {
    RecvError::Transport(format!("{e:?}"))
}

/// Subscribers a run's telemetry accepts at once.
pub const MAX_SUBSCRIBERS: usize = 8;

/// Samples a subscriber's queue holds (5 s at the default 100 Hz).
pub const BUFFER: usize = 512;

/// Default publication rate (Hz of simulated time).
pub const DEFAULT_HZ: f64 = 100.0;

/// How often telemetry is published.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Rate {
    /// Not at all.
    Off,
    /// At about this many samples per simulated second.
    Hz(f64),
    /// At every control step.
    Every,
}

impl Default for Rate {
    fn default() -> Self {
        Rate::Hz(DEFAULT_HZ)
    }
}

impl Rate {
    /// Parses `HZ` (a positive number), `every` or `off`.
    pub fn parse(s: &str) -> Result<Rate, String> {
        match s {
            "every" => Ok(Rate::Every),
            "off" | "0" => Ok(Rate::Off),
            _ => match s.parse::<f64>() {
                Ok(hz) if hz.is_finite() && hz > 0.0 => Ok(Rate::Hz(hz)),
                _ => Err(format!("telemetry rate: expected a positive number of Hz, `every` or `off`, got `{s}`")),
            },
        }
    }

    /// Steps between two samples at control period `period` (s); `None` when off.
    pub fn every(self, period: f64) -> Option<u64> {
        match self {
            Rate::Off => None,
            Rate::Every => Some(1),
            Rate::Hz(hz) => Some(((1.0 / (hz * period)).round() as u64).max(1)),
        }
    }
}

fn service_name(run: &str) -> Result<ServiceName, RecvError> {
    ServiceName::new(&bus::telemetry::service(run)).map_err(transport)
}

fn node() -> Result<Node<ipc::Service>, RecvError> {
    NodeBuilder::new().signal_handling_mode(SignalHandlingMode::Disabled).create::<ipc::Service>().map_err(transport)
}

/// The supervisor's end: publishes every `every`-th step.
pub struct TelemetryPublisher {
    publisher: Publisher<ipc::Service, Telemetry, ()>,
    every: u64,
    _node: Node<ipc::Service>,
}

impl TelemetryPublisher {
    /// Creates run `run`'s telemetry service, publishing every `every`-th step.
    pub fn new(run: &str, every: u64) -> Result<Self, RecvError> {
        let node = node()?;
        let svc = node
            .service_builder(&service_name(run)?)
            .publish_subscribe::<Telemetry>()
            .max_publishers(1)
            .max_subscribers(MAX_SUBSCRIBERS)
            .subscriber_max_buffer_size(BUFFER)
            .history_size(0)
            .enable_safe_overflow(true)
            .open_or_create()
            .map_err(transport)?;
        let publisher = svc.publisher_builder().max_loaned_samples(1).create().map_err(transport)?;
        Ok(TelemetryPublisher { publisher, every: every.max(1), _node: node })
    }

    /// Steps between two samples.
    pub fn every(&self) -> u64 {
        self.every
    }

    /// Whether step `k` is published.
    #[inline]
    pub fn due(&self, k: u64) -> bool {
        k.is_multiple_of(self.every)
    }

    /// Publishes one sample, filled in place in shared memory by `fill`
    /// (the header's `stamp` is set here).
    pub fn publish(&self, fill: impl FnOnce(&mut Telemetry)) -> Result<(), RecvError> {
        let mut m = Telemetry { every: self.every, ..Telemetry::default() };
        fill(&mut m);
        m.h.stamp = bus::monotonic_ns();
        let sample = self.publisher.loan_uninit().map_err(transport)?;
        sample.write_payload(m).send().map_err(transport)?;
        Ok(())
    }
}

/// A subscriber of a run's telemetry (`cosim watch`).
pub struct TelemetrySubscriber {
    subscriber: Subscriber<ipc::Service, Telemetry, ()>,
    _node: Node<ipc::Service>,
}

impl TelemetrySubscriber {
    /// Subscribes to run `run`'s telemetry, waiting up to `timeout` for the
    /// service to appear.
    pub fn open(run: &str, timeout: Duration) -> Result<Self, RecvError> {
        let node = node()?;
        let name = service_name(run)?;
        let start = std::time::Instant::now();
        let svc = loop {
            match node.service_builder(&name).publish_subscribe::<Telemetry>().open() {
                Ok(s) => break s,
                Err(e) if start.elapsed() >= timeout => {
                    tracing::debug!("opening the telemetry of {run}: {e:?}");
                    return Err(RecvError::Stopped(crate::transport::StopReason::NoGraph(run.to_string())));
                }
                Err(_) => std::thread::sleep(Duration::from_millis(20)),
            }
        };
        let subscriber = svc.subscriber_builder().buffer_size(BUFFER).create().map_err(transport)?;
        Ok(TelemetrySubscriber { subscriber, _node: node })
    }

    /// The next queued sample, if any.
    pub fn try_recv(&self) -> Result<Option<Telemetry>, RecvError> {
        Ok(self.subscriber.receive().map_err(transport)?.map(|s| *s.payload()))
    }
}

/// Publishes the sample of one lockstep step: its sensors, estimate,
/// command and actuation as the trace records them, with `flags` (fault
/// mask, safety flags) and the rates since `started`. A failed send is
/// logged, never fatal.
#[inline]
pub fn publish_step(
    tx: &TelemetryPublisher,
    flags: (u64, u32),
    s: &bus::Sensors,
    e: &bus::Estimate,
    c: &bus::Command,
    a: &bus::Actuation,
    started: std::time::Instant,
) {
    let r = tx.publish(|m| {
        let wall = started.elapsed().as_secs_f64().max(1e-9);
        let n = (s.dof as usize).min(bus::MAX_DOF);
        m.h = bus::Header::new(s.h.run, s.h.step, s.h.t);
        m.dof = s.dof;
        m.faults = flags.0;
        m.safety = flags.1;
        m.t = bus::secs(s.h.t);
        m.rate = s.h.step as f64 / wall;
        m.realtime = m.t / wall;
        m.q[..n].copy_from_slice(&s.q[..n]);
        m.qref[..n].copy_from_slice(&c.qref[..n]);
        (0..n).for_each(|i| m.e[i] = s.q[i] - c.qref[i]);
        m.qdhat[..n].copy_from_slice(&e.qd[..n]);
        m.tau_cmd[..n].copy_from_slice(&c.tau[..n]);
        m.tau_act[..n].copy_from_slice(&a.tau[..n]);
    });
    if let Err(e) = r {
        tracing::debug!("telemetry at step {}: {e}", s.h.step);
    }
}
