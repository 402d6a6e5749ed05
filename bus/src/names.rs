//! Service names under a per-run namespace: `cosim/<run>/<channel>`.

/// The channels of one run's graph.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Channel {
    /// Plant → supervisor.
    Sensors,
    /// Supervisor → observer.
    Measurement,
    /// Observer → controller (the supervisor listens too).
    Estimate,
    /// Controller → supervisor.
    Command,
    /// Supervisor → plant.
    Actuation,
    /// Supervisor → nodes: configuration, start, stop.
    Control,
    /// Node → supervisor: hello and heartbeat.
    Status,
    /// `cosim fault` → supervisor: live commands.
    Fault,
    /// Supervisor → anyone (`cosim ps`): step, time, rate.
    Progress,
}

impl Channel {
    /// The channel's last name component.
    pub fn as_str(self) -> &'static str {
        match self {
            Channel::Sensors => "sensors",
            Channel::Measurement => "measurement",
            Channel::Estimate => "estimate",
            Channel::Command => "command",
            Channel::Actuation => "actuation",
            Channel::Control => "control",
            Channel::Status => "status",
            Channel::Fault => "fault",
            Channel::Progress => "progress",
        }
    }
}

/// Prefix of every cosim service name.
pub const PREFIX: &str = "cosim";

/// The service name of `channel` in run `run`.
pub fn service(run: &str, channel: Channel) -> String {
    format!("{PREFIX}/{run}/{}", channel.as_str())
}

/// A 64-bit FNV-1a hash of the run id, carried in every message header.
pub fn run_hash(run: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in run.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// Whether `run` is a usable run id: 1–64 characters of `[A-Za-z0-9_.-]`.
pub fn valid_run_id(run: &str) -> bool {
    !run.is_empty() && run.len() <= 64 && run.bytes().all(|b| b.is_ascii_alphanumeric() || b"-_.".contains(&b))
}
