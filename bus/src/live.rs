//! The live-command channel of a run: `cosim fault` (client) → supervisor
//! (server) over iceoryx2 request-response `cosim/<run>/fault`. A request
//! carries an opaque, bincode-encoded command; the supervisor decodes,
//! validates and answers with an acknowledgement.

use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;

/// Largest encoded command.
pub const COMMAND_MAX: usize = 1024;

/// A request: the run hash and the encoded command.
#[repr(C)]
#[derive(Clone, Copy, Debug, ZeroCopySend)]
#[type_name("cosim::FaultRequest")]
pub struct Request {
    /// Hash of the run the sender means.
    pub run: u64,
    /// Bytes used.
    pub len: u32,
    /// Encoded command.
    pub bytes: [u8; COMMAND_MAX],
}

/// The answer.
#[repr(C)]
#[derive(Clone, Copy, Debug, ZeroCopySend)]
#[type_name("cosim::FaultAck")]
pub struct Ack {
    /// 1 if the command was applied (or scheduled).
    pub accepted: u32,
    /// 1 while the run is paused.
    pub paused: u32,
    /// Step at which it took (or will take) effect.
    pub step: u64,
    /// Simulated time of that step (ns).
    pub t: i64,
    /// Bytes used in `text`.
    pub len: u32,
    /// What happened (UTF-8).
    pub text: [u8; 512],
}

impl Ack {
    /// An acknowledgement.
    pub fn new(accepted: bool, paused: bool, step: u64, t: i64, text: &str) -> Self {
        let mut b = [0u8; 512];
        let n = text.len().min(512);
        b[..n].copy_from_slice(&text.as_bytes()[..n]);
        Ack { accepted: accepted as u32, paused: paused as u32, step, t, len: n as u32, text: b }
    }

    /// The text, safe to print: another process wrote it ([`crate::printable`];
    /// a `len` past the buffer, as a peer may send, is cut to it).
    pub fn text(&self) -> String {
        let n = (self.len as usize).min(self.text.len());
        crate::printable(&String::from_utf8_lossy(&self.text[..n]))
    }
}
