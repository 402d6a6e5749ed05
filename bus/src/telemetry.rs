//! The live telemetry message: a decimated stream of one run's signals on
//! the stock iceoryx2 `ipc` publish-subscribe service `cosim/<run>/telemetry`
//! (docs/protocol.md gives its layout field by field, for subscribers
//! outside cosim such as `iox2` and iceoryx2's Python bindings).

use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;

use crate::{Header, Joints};

/// The service name of run `run`'s telemetry.
pub fn service(run: &str) -> String {
    format!("{}/{run}/telemetry", crate::names::PREFIX)
}

/// One sample of a running graph, published every `every`-th control step.
///
/// 664 bytes, 8-byte aligned, no implicit padding: `h` at 0, `dof` at 40,
/// `safety` at 44, `faults` at 48, `every` at 56, `t` at 64, `rate` at 72,
/// `realtime` at 80, then the six joint arrays of 12 `f64` (96 bytes each)
/// from 88: `q`, `qref`, `e`, `qdhat`, `tau_cmd`, `tau_act`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
#[type_name("cosim::Telemetry")]
pub struct Telemetry {
    /// Header: run hash, control step `k`, simulated time (ns), send stamp.
    pub h: Header,
    /// Joint count; entries of the joint arrays past it are zero.
    pub dof: u32,
    /// Safety flags of the step (1 saturated, 2 torque off, 4 non-finite).
    pub safety: u32,
    /// Fault mask: bit `i` set while fault `i` is active.
    pub faults: u64,
    /// Steps between two samples (1: every step).
    pub every: u64,
    /// Simulated time of the step (s).
    pub t: f64,
    /// Control steps per second of wall time so far.
    pub rate: f64,
    /// Simulated seconds per wall second so far.
    pub realtime: f64,
    /// Joint positions (rad).
    pub q: Joints,
    /// Reference positions (rad).
    pub qref: Joints,
    /// Tracking error `q - qref` (rad), as in the trace.
    pub e: Joints,
    /// The observer's velocity estimate (rad/s).
    pub qdhat: Joints,
    /// Commanded torque (N·m).
    pub tau_cmd: Joints,
    /// Applied torque after faults and the safety policy (N·m).
    pub tau_act: Joints,
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::mem::{align_of, offset_of, size_of};

    #[test]
    fn layout_is_the_documented_one() {
        assert_eq!(size_of::<Telemetry>(), 664);
        assert_eq!(align_of::<Telemetry>(), 8);
        assert_eq!(offset_of!(Telemetry, dof), 40);
        assert_eq!(offset_of!(Telemetry, safety), 44);
        assert_eq!(offset_of!(Telemetry, faults), 48);
        assert_eq!(offset_of!(Telemetry, every), 56);
        assert_eq!(offset_of!(Telemetry, t), 64);
        assert_eq!(offset_of!(Telemetry, rate), 72);
        assert_eq!(offset_of!(Telemetry, realtime), 80);
        assert_eq!(offset_of!(Telemetry, q), 88);
        assert_eq!(offset_of!(Telemetry, qref), 184);
        assert_eq!(offset_of!(Telemetry, e), 280);
        assert_eq!(offset_of!(Telemetry, qdhat), 376);
        assert_eq!(offset_of!(Telemetry, tau_cmd), 472);
        assert_eq!(offset_of!(Telemetry, tau_act), 568);
    }
}
