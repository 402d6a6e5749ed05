//! What crosses the network between hosts: a message's bytes behind a
//! 12-byte frame header (a magic, the sender's byte order, the message's
//! layout). A payload is read only when all three match and its length is
//! exactly the message's: a cut or padded payload, a peer of the other byte
//! order or of another build (`MAX_DOF`, a field more) is refused naming the
//! message, never read.

use bus::{CONFIG_MAX, Command, Control, Estimate, Measurement, Progress, STATUS_TEXT, Status};

use crate::transport::RecvError;

/// The first bytes of every frame.
const MAGIC: [u8; 4] = *b"csm1";
/// Written in the sender's byte order: its bytes tell a reader of the
/// other order.
const ORDER: u32 = 0x0102_0304;
/// Bytes before a message's own.
pub const HEADER: usize = 12;

/// Messages that cross as their bytes: `#[repr(C)]`, plain numbers and
/// byte arrays only, every bit pattern valid.
///
/// # Safety
/// `LEN` bytes from the start hold no padding, and any bytes are a valid value.
pub unsafe trait Wire: Copy {
    /// Bytes that travel (a trailing pad is left out).
    const LEN: usize;
    /// Tells the kinds of message apart in the frame's layout word.
    const TAG: u8;
    /// Its name in errors.
    const NAME: &'static str;
}

/// `unsafe impl Wire` for each `Type = TAG, "name", LEN;`.
macro_rules! wire {
    ($($t:ty = $tag:literal, $name:literal, $len:expr;)*) => {$(
        // SAFETY: u64/u32/f64 fields and byte arrays only, no padding before
        // LEN (Status ends with 4 pad bytes, left out).
        unsafe impl Wire for $t {
            const LEN: usize = $len;
            const TAG: u8 = $tag;
            const NAME: &'static str = $name;
        }
    )*};
}

wire! {
    Measurement = 1, "measurement", size_of::<Measurement>();
    Estimate = 2, "estimate", size_of::<Estimate>();
    Command = 3, "command", size_of::<Command>();
    Control = 4, "control", size_of::<Control>();
    Progress = 5, "progress", size_of::<Progress>();
    Status = 6, "status", std::mem::offset_of!(Status, text) + STATUS_TEXT;
    u64 = 7, "time", 8;
}

/// The layout word of a message of kind `tag` and `len` bytes.
const fn layout(tag: u8, len: usize) -> u32 {
    ((tag as u32) << 24) | (len as u32 & 0x00ff_ffff)
}

/// The layout word of a pair `A`, `B` sent as one message.
const fn pair_layout<A: Wire, B: Wire>() -> u32 {
    layout(A::TAG << 4 | B::TAG, A::LEN + B::LEN)
}

fn error(what: &str, why: String) -> RecvError {
    RecvError::Link(format!("refused a {what} message: {why}"))
}

fn bytes<T: Wire>(m: &T, len: usize) -> &[u8] {
    // SAFETY: `len <= T::LEN` bytes of a `Wire` value hold no padding.
    unsafe { std::slice::from_raw_parts((m as *const T).cast::<u8>(), len.min(T::LEN)) }
}

/// `T` from exactly `T::LEN` bytes.
fn read<T: Wire>(b: &[u8]) -> T {
    assert_eq!(b.len(), T::LEN, "the caller checks the length");
    read_head(b)
}

/// `T` from its first `b.len() <= T::LEN` bytes, the rest zero.
fn read_head<T: Wire>(b: &[u8]) -> T {
    assert!(b.len() <= T::LEN, "the caller checks the length");
    // SAFETY: all-zero is a valid `Wire` value, and so is any byte written over it.
    let mut m: T = unsafe { std::mem::zeroed() };
    // SAFETY: `b.len() <= T::LEN` bytes fit in `m`; the regions do not overlap.
    unsafe { std::ptr::copy_nonoverlapping(b.as_ptr(), (&mut m as *mut T).cast::<u8>(), b.len()) };
    m
}

fn frame(layout: u32, parts: &[&[u8]]) -> Vec<u8> {
    let mut v = Vec::with_capacity(HEADER + parts.iter().map(|p| p.len()).sum::<usize>());
    v.extend_from_slice(&MAGIC);
    v.extend_from_slice(&ORDER.to_ne_bytes());
    v.extend_from_slice(&layout.to_le_bytes());
    for p in parts {
        v.extend_from_slice(p);
    }
    v
}

/// The body of frame `b`, which must be of `layout` and hold `len` bytes
/// after the header (`None`: any length, the caller checks it).
fn body<'a>(b: &'a [u8], what: &str, layout: u32, len: Option<usize>) -> Result<&'a [u8], RecvError> {
    if b.len() < HEADER || b[..4] != MAGIC {
        return Err(error(what, format!("{} bytes that are not a cosim frame", b.len())));
    }
    if b[4..8] != ORDER.to_ne_bytes() {
        return Err(error(what, "the sender's byte order is not this host's".into()));
    }
    let got = u32::from_le_bytes(b[8..12].try_into().expect("4 bytes"));
    if got != layout {
        return Err(error(what, format!("layout {got:#010x}, here {layout:#010x} (a peer of another cosim build?)")));
    }
    let body = &b[HEADER..];
    if let Some(n) = len
        && body.len() != n
    {
        return Err(error(what, format!("{} bytes, expected {n}", body.len())));
    }
    Ok(body)
}

/// The frame of `m`.
pub fn encode<T: Wire>(m: &T) -> Vec<u8> {
    frame(layout(T::TAG, T::LEN), &[bytes(m, T::LEN)])
}

/// `m` from its frame.
pub fn decode<T: Wire>(b: &[u8]) -> Result<T, RecvError> {
    Ok(read(body(b, T::NAME, layout(T::TAG, T::LEN), Some(T::LEN))?))
}

/// The frame of `a` and `b` as one message.
pub fn encode_pair<A: Wire, B: Wire>(a: &A, b: &B) -> Vec<u8> {
    frame(pair_layout::<A, B>(), &[bytes(a, A::LEN), bytes(b, B::LEN)])
}

/// `a` and `b` from their frame ([`encode_pair`]).
pub fn decode_pair<A: Wire, B: Wire>(bytes: &[u8], what: &str) -> Result<(A, B), RecvError> {
    let b = body(bytes, what, pair_layout::<A, B>(), Some(A::LEN + B::LEN))?;
    Ok((read(&b[..A::LEN]), read(&b[A::LEN..])))
}

/// Offset of a control message's text.
const CONTROL_TEXT: usize = std::mem::offset_of!(Control, bytes);

/// The frame of control message `c`: its fixed fields and its `len` bytes
/// of text (at most [`CONFIG_MAX`]).
pub fn encode_control(c: &Control) -> Vec<u8> {
    frame(layout(Control::TAG, Control::LEN), &[bytes(c, CONTROL_TEXT + (c.len as usize).min(CONFIG_MAX))])
}

/// A control message from its frame: exactly its fixed fields and the
/// text they announce.
pub fn decode_control(b: &[u8]) -> Result<Control, RecvError> {
    let what = Control::NAME;
    let body = body(b, what, layout(Control::TAG, Control::LEN), None)?;
    if body.len() < CONTROL_TEXT {
        return Err(error(what, format!("{} bytes, shorter than its {CONTROL_TEXT} fixed ones", body.len())));
    }
    let len = u32::from_ne_bytes(body[std::mem::offset_of!(Control, len)..][..4].try_into().expect("4 bytes")) as usize;
    if len > CONFIG_MAX || body.len() != CONTROL_TEXT + len {
        return Err(error(what, format!("{} bytes announcing {len} of text (at most {CONFIG_MAX})", body.len())));
    }
    Ok(read_head(body))
}

/// A status message from its frame, whose text length is at most
/// [`STATUS_TEXT`].
pub fn decode_status(b: &[u8]) -> Result<Status, RecvError> {
    let s: Status = decode(b)?;
    if s.len as usize > STATUS_TEXT {
        return Err(error(Status::NAME, format!("a text of {} bytes (at most {STATUS_TEXT})", s.len)));
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use bus::{Header, status};

    #[test]
    fn every_message_crosses_whole() {
        let mut m = Measurement { h: Header::new(7, 3, 3_000_000), dof: 3, ..Default::default() };
        m.q[..3].copy_from_slice(&[0.1, -0.2, 0.3]);
        assert_eq!(decode::<Measurement>(&encode(&m)).unwrap(), m);
        let e = Estimate { h: Header::new(7, 3, 0), dof: 3, ..Default::default() };
        let c = Command { h: Header::new(7, 3, 0), dof: 3, ..Default::default() };
        assert_eq!(decode_pair::<Estimate, Command>(&encode_pair(&e, &c), "reply").unwrap(), (e, c));
        assert_eq!(decode_pair::<Estimate, u64>(&encode_pair(&e, &42u64), "estimate").unwrap(), (e, 42));
        let st = Status::new(7, 3, status::READY, 1, "ready on host b");
        let back = decode_status(&encode(&st)).unwrap();
        assert_eq!((back.h.run, back.kind, back.text()), (7, status::READY, "ready on host b".to_string()));
        let mut c = Control { h: Header::new(7, 0, 0), kind: 1, len: 5, version: 1, _pad: 0, bytes: [0; CONFIG_MAX] };
        c.bytes[..5].copy_from_slice(b"a = 1");
        let sent = encode_control(&c);
        assert_eq!(sent.len(), HEADER + CONTROL_TEXT + 5, "a control message carries only its text");
        let back = decode_control(&sent).unwrap();
        assert_eq!((back.kind, back.len, &back.bytes[..6]), (1, 5, &b"a = 1\0"[..]));
    }

    #[test]
    fn a_cut_padded_foreign_or_misordered_payload_is_refused_naming_it() {
        let m = encode(&Measurement::default());
        let refused = |b: &[u8], want: &str| {
            let e = decode::<Measurement>(b).unwrap_err().to_string();
            assert!(e.contains("refused a measurement message") && e.contains(want), "{e}");
        };
        refused(&m[..m.len() - 1], "expected");
        refused(&[&m[..], &[0]].concat(), "expected");
        refused(&m[..HEADER - 1], "not a cosim frame");
        refused(&vec![0u8; m.len()], "not a cosim frame");
        let mut swapped = m.clone();
        swapped[4..8].reverse();
        refused(&swapped, "byte order");
        let mut other = m.clone();
        other[8] ^= 1;
        refused(&other, "layout");
        // Another message kind of the same length is not this one.
        let e = decode::<Estimate>(&m).unwrap_err().to_string();
        assert!(e.contains("refused a estimate message") && e.contains("layout"), "{e}");
        let (est, cmd) = (Estimate::default(), Command::default());
        let reply = encode_pair(&est, &cmd);
        assert!(decode_pair::<Estimate, u64>(&reply, "estimate").is_err(), "a reply read as an estimate");
        assert!(decode_pair::<Estimate, Command>(&reply[..reply.len() - 1], "reply").is_err());
    }

    #[test]
    fn a_text_longer_than_its_room_or_its_payload_is_refused() {
        let mut c = Control { h: Header::new(7, 0, 0), kind: 1, len: 5, version: 1, _pad: 0, bytes: [0; CONFIG_MAX] };
        c.bytes[..5].copy_from_slice(b"a = 1");
        let sent = encode_control(&c);
        for cut in [sent.len() - 1, HEADER + CONTROL_TEXT - 1, HEADER + 8] {
            let e = decode_control(&sent[..cut]).unwrap_err().to_string();
            assert!(e.contains("refused a control message"), "{e}");
        }
        assert!(decode_control(&[&sent[..], b"x"].concat()).is_err(), "a text beyond what the message announces");
        let mut huge = sent.clone();
        let at = HEADER + std::mem::offset_of!(Control, len);
        huge[at..at + 4].copy_from_slice(&u32::MAX.to_ne_bytes());
        assert!(decode_control(&huge).unwrap_err().to_string().contains("at most"));
        let mut st = Status::new(7, 3, status::READY, 1, "x");
        st.len = STATUS_TEXT as u32 + 1;
        assert!(decode_status(&encode(&st)).unwrap_err().to_string().contains("at most"));
    }
}
