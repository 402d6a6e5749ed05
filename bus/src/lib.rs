//! The wire types of cosim: the fixed-size messages every engine passes,
//! the time base, the graph's roles and (in [`names`]) the per-run service
//! names. No transport lives here: the `graph` crate carries these types
//! over iceoryx2; `plant`, `observer` and `controller` use them as the
//! inputs and outputs of their step functions.
//!
//! The in-process engine and the distributed engine pass exactly these
//! values, so both write the same trace.

pub mod live;
pub mod messages;
pub mod names;
pub mod placement;
pub mod role;
pub mod telemetry;

pub use messages::*;
pub use placement::{Host, PlacementSpec};
pub use role::Role;

/// `text` received from another process (a node's error, a host name, an
/// acknowledgement), safe to print on a terminal: control characters (ESC
/// and so every ANSI escape sequence, carriage return, backspace, the C1
/// controls) and the Unicode bidirectional overrides become visible
/// escapes such as `\u{1b}`; newlines and tabs stay.
pub fn printable(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        let bidi = matches!(c, '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}' | '\u{200e}' | '\u{200f}' | '\u{61c}');
        if (c.is_control() && c != '\n' && c != '\t') || bidi {
            out.extend(c.escape_unicode());
        } else {
            out.push(c);
        }
    }
    out
}

/// Virtual time in integer nanoseconds.
pub type Time = i64;

/// Nanoseconds per second.
pub const NS_PER_S: i64 = 1_000_000_000;

/// Seconds of a [`Time`].
#[inline]
pub fn secs(t: Time) -> f64 {
    t as f64 * 1e-9
}

/// Seconds of a [`Time`] for people: the `f64` nearest to the decimal
/// value, so a time on the step grid prints at the grid's resolution
/// (`88.463`, where `t * 1e-9` of [`secs`] can print `88.46300000000001`).
/// Messages and `summary.json` use it; the trace keeps [`secs`].
#[inline]
pub fn secs_shown(t: Time) -> f64 {
    t as f64 / 1e9
}

/// The [`Time`] nearest to `s` seconds.
#[inline]
pub fn from_secs(s: f64) -> Time {
    (s * 1e9).round() as Time
}

/// The steps of a run of `duration` seconds at control period `period`
/// (both on the [`Time`] grid): the lockstep clock's last step number.
pub fn step_count(duration: f64, period: f64) -> u64 {
    (from_secs(duration) as f64 / from_secs(period) as f64).round() as u64
}

/// Calls `$body` with `const $n: usize` bound to the joint count `$dof`
/// (1 to [`MAX_DOF`]): where a run's joint count, known at run time, picks
/// the fixed-size types of its step loop.
#[macro_export]
macro_rules! with_dof {
    ($dof:expr, $n:ident => $body:expr) => {
        match $dof {
            1 => {
                const $n: usize = 1;
                $body
            }
            2 => {
                const $n: usize = 2;
                $body
            }
            3 => {
                const $n: usize = 3;
                $body
            }
            4 => {
                const $n: usize = 4;
                $body
            }
            5 => {
                const $n: usize = 5;
                $body
            }
            6 => {
                const $n: usize = 6;
                $body
            }
            7 => {
                const $n: usize = 7;
                $body
            }
            8 => {
                const $n: usize = 8;
                $body
            }
            9 => {
                const $n: usize = 9;
                $body
            }
            10 => {
                const $n: usize = 10;
                $body
            }
            11 => {
                const $n: usize = 11;
                $body
            }
            12 => {
                const $n: usize = 12;
                $body
            }
            d => panic!("unsupported joint count {d}"),
        }
    };
}

/// Monotonic clock reading in nanoseconds (the send stamp of messages).
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime writes into the valid timespec we pass.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

#[cfg(test)]
mod tests {
    #[test]
    fn printable_escapes_terminal_controls_and_keeps_text() {
        assert_eq!(
            super::printable("plant node: step 3 failed\n\tq1 = 0.5 rad, ünïcode"),
            "plant node: step 3 failed\n\tq1 = 0.5 rad, ünïcode"
        );
        assert_eq!(super::printable("\x1b[2J\x1b]0;pwned\x07host"), "\\u{1b}[2J\\u{1b}]0;pwned\\u{7}host");
        assert_eq!(super::printable("a\rb\x08c\u{9b}d\u{202e}e"), "a\\u{d}b\\u{8}c\\u{9b}d\\u{202e}e");
    }
}
