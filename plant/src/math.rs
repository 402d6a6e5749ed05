//! The two scalar functions every law and observer shares:
//! `sign` and the signed power `sig`.

/// `sign(x)` with `sign(0) = 0`, as every spec asks.
#[inline]
pub fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// `sig^a(x) = |x|^a sign(x)`, with `sig^a(0) = 0`.
#[inline]
pub fn sig(x: f64, a: f64) -> f64 {
    if x == 0.0 { 0.0 } else { x.abs().powf(a) * sign(x) }
}
