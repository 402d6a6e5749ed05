//! Fixed-size `#[repr(C)]` messages with room for [`MAX_DOF`] joints.
//!
//! Every message starts with a [`Header`]: the run id (hashed), the step
//! number `k`, the simulated time and a monotonic send stamp. A receiver
//! checks `k`; a gap or a repeat is an error.

use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;

use crate::Time;

/// Largest joint count a message can carry.
pub const MAX_DOF: usize = 12;

/// One value per joint; entries past `dof` are zero.
pub type Joints = [f64; MAX_DOF];

/// Common header of every message.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ZeroCopySend)]
pub struct Header {
    /// Hash of the run id ([`crate::names::run_hash`]).
    pub run: u64,
    /// Control step `k`.
    pub step: u64,
    /// Simulated time of the step (ns).
    pub t: Time,
    /// Monotonic clock at send (ns); 0 in the in-process engine.
    pub stamp: u64,
    /// The sender's write count on a step channel (1 for the first; 0 when
    /// not sent over one): a reader sees an unread, overwritten message.
    pub seq: u64,
}

impl Header {
    /// A header for step `k` at time `t`.
    pub fn new(run: u64, step: u64, t: Time) -> Self {
        Header { run, step, t, stamp: 0, seq: 0 }
    }
}

/// A message of one lockstep step (it travels over a step channel).
pub trait StepMessage: Copy + Default + std::fmt::Debug + ZeroCopySend + 'static {
    /// Its header.
    fn header(&self) -> &Header;
    /// Its header, to stamp.
    fn header_mut(&mut self) -> &mut Header;
}

macro_rules! step_message {
    ($($t:ty),*) => {$(
        impl StepMessage for $t {
            fn header(&self) -> &Header {
                &self.h
            }
            fn header_mut(&mut self) -> &mut Header {
                &mut self.h
            }
        }
    )*};
}

step_message!(Sensors, Measurement, Estimate, Command, Actuation);

/// Plant → supervisor: the true state at `t_k`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
#[type_name("cosim::Sensors")]
pub struct Sensors {
    /// Header.
    pub h: Header,
    /// Joint count.
    pub dof: u32,
    /// 1 when the plant state is no longer finite.
    pub diverged: u32,
    /// Joint positions (rad).
    pub q: Joints,
    /// Joint velocities (rad/s).
    pub qd: Joints,
    /// The drive's state at the sample, zero without `[drive]`.
    pub drive: DriveState,
}

/// What the drive of each joint applies at a sample (`[drive]`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
pub struct DriveState {
    /// Winding currents (A).
    pub current: Joints,
    /// Voltages the current loops apply (V).
    pub voltage: Joints,
    /// Joint torques the motors apply (N·m).
    pub tau: Joints,
}

/// The trace's per-joint columns of a run with a `[drive]`, after the others.
pub const DRIVE_COLUMNS: [&str; 3] = ["i", "u", "tau_drive"];

/// Supervisor → observer: the measurement after the sensor boundary.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
#[type_name("cosim::Measurement")]
pub struct Measurement {
    /// Header.
    pub h: Header,
    /// Joint count.
    pub dof: u32,
    /// Bit `i` set: joint `i`'s sample is held from a dropout.
    pub held: u32,
    /// Measured positions (rad).
    pub q: Joints,
    /// Measured velocities (rad/s), for observers that pass them through.
    pub qd: Joints,
    /// Torque applied over the previous period (the observer's input u).
    pub tau: Joints,
}

/// Observer → controller: the state estimate.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
#[type_name("cosim::Estimate")]
pub struct Estimate {
    /// Header.
    pub h: Header,
    /// Joint count.
    pub dof: u32,
    /// Padding.
    pub _pad: u32,
    /// Estimated positions (rad).
    pub q: Joints,
    /// Estimated velocities (rad/s).
    pub qd: Joints,
}

/// Number of law-specific diagnostic values a command carries: room for
/// two per joint and two more (CAFNTSM-FTC's θ̂1, θ̂2 per joint and κ_h).
pub const AUX: usize = 2 * MAX_DOF + 2;

/// The trace's per-joint columns: `q1` … `qN`, then `qd1` …, in this order.
pub const JOINT_COLUMNS: [&str; 10] = ["q", "qd", "qref", "qdref", "e", "qhat", "qdhat", "tau_cmd", "tau_act", "s"];

/// The trace's columns after the law's diagnostics.
pub const STEP_COLUMNS: [&str; 6] = ["fault", "safety", "dropped", "latency", "t_sample", "t_actuate"];

/// Longest name of a law diagnostic (bytes): [`AUX`] names of this length,
/// one per line, fill a [`Status`] text.
pub const AUX_NAME_MAX: usize = STATUS_TEXT / AUX - 1;

/// Checks the names of a law's diagnostics, the trace's columns for
/// `Command::aux`: at most [`AUX`], each 1 to [`AUX_NAME_MAX`] ASCII
/// letters, digits and `_` starting with a letter or `_`, all distinct,
/// and none a column the trace has anyway (`t`, `q1`, `fault`, …).
pub fn check_aux_names<S: AsRef<str>>(names: &[S]) -> Result<(), String> {
    if names.len() > AUX {
        return Err(format!("{} diagnostic names, at most {AUX}", names.len()));
    }
    for (i, name) in names.iter().map(AsRef::as_ref).enumerate() {
        let word = name.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_');
        if name.is_empty() || name.len() > AUX_NAME_MAX || !word || name.as_bytes()[0].is_ascii_digit() {
            return Err(format!("diagnostic name {name:?}: use 1 to {AUX_NAME_MAX} letters, digits and _ (not starting with a digit)"));
        }
        let joint = |p: &&str| name.strip_prefix(*p).is_some_and(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit()));
        if name == "t" || STEP_COLUMNS.contains(&name) || JOINT_COLUMNS.iter().any(joint) {
            return Err(format!("diagnostic name {name:?} is a trace column of its own: choose another"));
        }
        if names[..i].iter().any(|n| n.as_ref() == name) {
            return Err(format!("diagnostic name {name:?} appears twice"));
        }
    }
    Ok(())
}

/// The text of a controller's READY: the names of its law's diagnostics
/// (checked by [`check_aux_names`]), one per line.
pub fn aux_names_text<S: AsRef<str>>(names: &[S]) -> Result<String, String> {
    check_aux_names(names)?;
    Ok(names.iter().map(AsRef::as_ref).collect::<Vec<_>>().join("\n"))
}

/// The diagnostic names a controller's READY `text` carries, checked.
pub fn aux_names_of(text: &str) -> Result<Vec<String>, String> {
    let names: Vec<String> = if text.is_empty() { Vec::new() } else { text.split('\n').map(String::from).collect() };
    check_aux_names(&names)?;
    Ok(names)
}

/// Controller → supervisor: the commanded torque and what it tracked.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
#[type_name("cosim::Command")]
pub struct Command {
    /// Header.
    pub h: Header,
    /// Joint count.
    pub dof: u32,
    /// Padding.
    pub _pad: u32,
    /// Commanded torque (N·m).
    pub tau: Joints,
    /// Reference position (rad).
    pub qref: Joints,
    /// Reference velocity (rad/s).
    pub qdref: Joints,
    /// Sliding variable (or the law's main error signal) per joint.
    pub s: Joints,
    /// Law-specific diagnostics (adaptive estimates); names from the law.
    pub aux: [f64; AUX],
}

/// Supervisor → plant: the torque to apply after the actuator boundary.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
#[type_name("cosim::Actuation")]
pub struct Actuation {
    /// Header.
    pub h: Header,
    /// Joint count.
    pub dof: u32,
    /// 1: the command was dropped on the link; the plant holds the last one.
    pub dropped: u32,
    /// Torque to apply (N·m).
    pub tau: Joints,
    /// Virtual instant from which the torque applies (ns).
    pub apply_at: Time,
    /// The next sampling instant `s_(k+1)`: the plant integrates to it.
    pub next_sample: Time,
    /// Entries used in `switch_at` / `switch_tau` (at most [`SWITCHES`]).
    pub switches: u32,
    /// Padding.
    pub _pad: u32,
    /// Instants after `apply_at` at which the torque of this command
    /// changes because an actuator fault starts or ends (ns, increasing).
    /// A later actuation cancels the switches at or after its `apply_at`.
    pub switch_at: [Time; SWITCHES],
    /// The torque from each `switch_at` on: the same command through the
    /// fault composition at that instant (N·m).
    pub switch_tau: [Joints; SWITCHES],
}

/// Most mid-period torque switches an [`Actuation`] carries.
pub const SWITCHES: usize = 4;

/// The first `N` entries of `j` as a vector.
#[inline]
pub fn to_vector<const N: usize>(j: &Joints) -> nalgebra::SVector<f64, N> {
    nalgebra::SVector::<f64, N>::from_fn(|i, _| j[i])
}

/// A joint array holding `v`, zero-padded.
#[inline]
pub fn joints<const N: usize>(v: &nalgebra::SVector<f64, N>) -> Joints {
    let mut out = [0.0; MAX_DOF];
    out[..N].copy_from_slice(v.as_slice());
    out
}

/// Version of the node protocol (docs/protocol.md, "Node protocol"): a
/// node announces it in its HELLO, the supervisor in its CONFIG, and each
/// side refuses a peer of another version. Bumped on any change of a
/// message layout, a type name or the handshake.
pub const PROTOCOL_VERSION: u32 = 5;

/// Bytes of scenario text a [`Control`] message carries.
pub const CONFIG_MAX: usize = 64 * 1024;

/// What a [`Control`] message asks.
pub mod control {
    /// The scenario follows in `bytes` (resolved TOML).
    pub const CONFIG: u32 = 1;
    /// Start stepping.
    pub const START: u32 = 2;
    /// Stop and exit.
    pub const STOP: u32 = 3;
}

/// Supervisor → nodes.
#[repr(C)]
#[derive(Clone, Copy, Debug, ZeroCopySend)]
#[type_name("cosim::Control")]
pub struct Control {
    /// Header (step unused).
    pub h: Header,
    /// One of [`control`].
    pub kind: u32,
    /// Bytes used in `bytes`.
    pub len: u32,
    /// The supervisor's [`PROTOCOL_VERSION`].
    pub version: u32,
    /// Padding.
    pub _pad: u32,
    /// Payload.
    pub bytes: [u8; CONFIG_MAX],
}

/// Bytes of text a [`Status`] message carries.
pub const STATUS_TEXT: usize = 32 * AUX;

/// What a [`Status`] message says.
pub mod status {
    /// The node has joined and opened its ports.
    pub const HELLO: u32 = 1;
    /// The node built its part from the scenario; a controller's `text`
    /// names its law's diagnostics ([`super::aux_names_text`]).
    pub const READY: u32 = 2;
    /// The node failed; `text` says why.
    pub const ERROR: u32 = 3;
    /// The node is leaving normally.
    pub const BYE: u32 = 4;
}

/// Node → supervisor.
#[repr(C)]
#[derive(Clone, Copy, Debug, ZeroCopySend)]
#[type_name("cosim::Status")]
pub struct Status {
    /// Header (step: the node's last step).
    pub h: Header,
    /// One of [`status`].
    pub kind: u32,
    /// Role index ([`crate::Role::index`]).
    pub role: u32,
    /// Process id.
    pub pid: u32,
    /// Bytes used in `text`.
    pub len: u32,
    /// The node's [`PROTOCOL_VERSION`] (what a HELLO announces).
    pub version: u32,
    /// A message (UTF-8).
    pub text: [u8; STATUS_TEXT],
}

impl Status {
    /// A status message with `text` (truncated to [`STATUS_TEXT`] bytes).
    pub fn new(run: u64, step: u64, kind: u32, role: u32, text: &str) -> Self {
        let mut t = [0u8; STATUS_TEXT];
        let b = text.as_bytes();
        let n = b.len().min(STATUS_TEXT);
        t[..n].copy_from_slice(&b[..n]);
        Status { h: Header::new(run, step, 0), kind, role, pid: std::process::id(), len: n as u32, version: PROTOCOL_VERSION, text: t }
    }

    /// The text, safe to print: another process wrote it ([`crate::printable`];
    /// a `len` past the buffer, as a peer may send, is cut to it).
    pub fn text(&self) -> String {
        let n = (self.len as usize).min(self.text.len());
        crate::printable(&String::from_utf8_lossy(&self.text[..n]))
    }
}

/// Supervisor → observers of the run (`cosim ps`), with history 1.
#[repr(C)]
#[derive(Clone, Copy, Debug, ZeroCopySend)]
#[type_name("cosim::Progress")]
pub struct Progress {
    /// Header: the last completed step and its time.
    pub h: Header,
    /// Steps in the run.
    pub steps: u64,
    /// Steps per second of wall time so far.
    pub rate: f64,
    /// Nodes alive.
    pub alive: u32,
    /// 1 while paused.
    pub paused: u32,
    /// Scenario name (UTF-8, zero-padded).
    pub scenario: [u8; 64],
    /// 1 + the first step at which a joint's command or error blew up
    /// (the run will end `unstable`); 0 while none has.
    pub unstable_since: u64,
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::mem::{offset_of, size_of};

    /// The supervisor prints a node's ERROR text and HELLO host name as
    /// `Status::text` gives them: escaped, whatever the peer sent.
    #[test]
    fn a_status_text_reads_escaped_and_a_bad_len_is_cut() {
        let mut st = Status::new(1, 2, status::ERROR, 1, "boom \x1b[31mred\x1b[0m\r");
        assert_eq!(st.text(), "boom \\u{1b}[31mred\\u{1b}[0m\\u{d}");
        st.len = u32::MAX;
        assert!(st.text().starts_with("boom \\u{1b}[31m") && st.text().ends_with("\\u{0}"), "{}", st.text());
        let ack = crate::live::Ack::new(true, false, 0, 0, "ok\x1b]52;c;AAAA\x07");
        assert_eq!(ack.text(), "ok\\u{1b}]52;c;AAAA\\u{7}");
    }

    /// The layout docs/protocol.md documents (a change is a protocol change).
    #[test]
    fn layout_matches_the_protocol_document() {
        assert_eq!(size_of::<Header>(), 40);
        assert_eq!(
            (offset_of!(Estimate, dof), offset_of!(Estimate, q), offset_of!(Estimate, qd), size_of::<Estimate>()),
            (40, 48, 144, 240)
        );
        assert_eq!(
            (
                offset_of!(Command, dof),
                offset_of!(Command, tau),
                offset_of!(Command, qref),
                offset_of!(Command, qdref),
                offset_of!(Command, s),
                offset_of!(Command, aux)
            ),
            (40, 48, 144, 240, 336, 432)
        );
        assert_eq!(size_of::<Command>(), 640);
        assert_eq!(
            (
                offset_of!(Measurement, dof),
                offset_of!(Measurement, held),
                offset_of!(Measurement, q),
                offset_of!(Measurement, qd),
                offset_of!(Measurement, tau)
            ),
            (40, 44, 48, 144, 240)
        );
        assert_eq!(size_of::<Measurement>(), 336);
        assert_eq!(
            (offset_of!(Control, kind), offset_of!(Control, len), offset_of!(Control, version), offset_of!(Control, bytes)),
            (40, 44, 48, 56)
        );
        assert_eq!(
            (
                offset_of!(Status, kind),
                offset_of!(Status, role),
                offset_of!(Status, pid),
                offset_of!(Status, len),
                offset_of!(Status, version),
                offset_of!(Status, text)
            ),
            (40, 44, 48, 52, 56, 60)
        );
        assert_eq!(size_of::<Status>(), 896);
    }

    /// The longest list of the longest names fits a READY, and reads back.
    #[test]
    fn aux_names_fill_a_ready_and_read_back() {
        let names: Vec<String> = (0..AUX).map(|i| format!("{}{i:02}", "x".repeat(AUX_NAME_MAX - 2))).collect();
        let text = aux_names_text(&names).unwrap();
        assert_eq!(text.len(), STATUS_TEXT - 1);
        assert_eq!(aux_names_of(&Status::new(0, 0, status::READY, 3, &text).text()).unwrap(), names);
        assert_eq!(aux_names_of("").unwrap(), Vec::<String>::new());
    }

    /// Names that would make a confusing or broken trace header are refused.
    #[test]
    fn bad_aux_names_are_refused_with_the_name() {
        for (names, why) in [
            (&["ok", "ok"][..], "\"ok\" appears twice"),
            (&["q1"][..], "\"q1\" is a trace column"),
            (&["tau_act12"][..], "\"tau_act12\" is a trace column"),
            (&["t"][..], "\"t\" is a trace column"),
            (&["fault"][..], "\"fault\" is a trace column"),
            (&["a,b"][..], "\"a,b\": use 1 to 31"),
            (&[""][..], "\"\": use"),
            (&["1x"][..], "\"1x\": use"),
        ] {
            let e = check_aux_names(names).unwrap_err();
            assert!(e.contains(why), "{names:?}: {e}");
        }
        assert!(check_aux_names(&["q", "qd1x", "s_1", "phi_hat1", "P1"]).is_ok());
        let many: Vec<String> = (0..=AUX).map(|i| format!("a{i}")).collect();
        assert!(check_aux_names(&many).unwrap_err().contains("at most 26"));
    }
}
