//! The built-in observers against closed forms: pass-through, the filtered
//! finite difference (its pole T/(T + τ_f), its first sample) and Levant's
//! differentiator (Eq. 37 of docs/papers/004.md, one Euler step by hand,
//! its substeps).

use bus::{Header, Measurement, joints};
use nalgebra::SVector;
use observer::{Estimator, GainForm, Levant, ObserverSpec};

const T: f64 = 1e-3;

/// A measurement of step `k` (at k ms) with positions `q`, velocities `qd`
/// and torque `tau`.
fn meas(k: u64, q: [f64; 2], qd: [f64; 2], tau: [f64; 2]) -> Measurement {
    let v = |a: [f64; 2]| joints(&SVector::<f64, 2>::from(a));
    Measurement { h: Header::new(7, k, k as i64 * 1_000_000), dof: 2, held: 0, q: v(q), qd: v(qd), tau: v(tau) }
}

fn close(what: &str, got: f64, want: f64) {
    assert!((got - want).abs() <= 1e-12 * want.abs().max(1e-300), "{what}: got {got:e}, want {want:e}");
}

#[test]
fn pass_through_returns_the_measured_state_and_the_step() {
    let mut o = Estimator::<2>::new(&ObserverSpec::PassThrough, T);
    for k in 0..3 {
        let y = meas(k, [0.1 * k as f64, -0.4], [1.5, -2.0 * k as f64], [9.0, 9.0]);
        let e = o.update(&y);
        assert_eq!((e.q, e.qd), (y.q, y.qd), "step {k}");
        assert_eq!((e.h.run, e.h.step, e.h.t, e.dof), (7, k, k as i64 * 1_000_000, 2));
    }
}

/// The filter's time constant τ_f = 1/(2π f_c) at cut-off `hz`.
fn tau_f(hz: f64) -> f64 {
    1.0 / (2.0 * std::f64::consts::PI * hz)
}

#[test]
fn finite_difference_starts_at_zero_and_follows_a_ramp_through_its_pole() {
    let hz = 50.0;
    let mut o = Estimator::<2>::new(&ObserverSpec::FiniteDifference { cutoff_hz: hz }, T);
    let alpha = T / (T + tau_f(hz));
    // q = c t: the raw difference is c from the second sample on, so the
    // first-order filter gives v_k = c (1 − (1 − α)^k).
    let c = [0.8, -3.0];
    for k in 0..40u64 {
        let t = k as f64 * T;
        let y = meas(k, [c[0] * t, c[1] * t], [5.0, 5.0], [0.0; 2]);
        let e = o.update(&y);
        assert_eq!(e.q, y.q, "the position passes");
        for i in 0..2 {
            let want = c[i] * (1.0 - (1.0 - alpha).powi(k as i32));
            if k == 0 {
                assert_eq!(e.qd[i], 0.0, "the first sample has no difference: zero, not the measured velocity");
            } else {
                close(&format!("v{i} at step {k}"), e.qd[i], want);
            }
        }
    }
}

#[test]
fn finite_difference_decays_by_its_pole_after_a_position_step() {
    for hz in [5.0, 50.0, 400.0] {
        let mut o = Estimator::<2>::new(&ObserverSpec::FiniteDifference { cutoff_hz: hz }, T);
        let pole = tau_f(hz) / (T + tau_f(hz));
        o.update(&meas(0, [0.0; 2], [0.0; 2], [0.0; 2]));
        let first = o.update(&meas(1, [1e-3, -2e-3], [0.0; 2], [0.0; 2])).qd;
        close("the jump", first[0], (1.0 - pole) * 1e-3 / T);
        let mut prev = first;
        for k in 2..30 {
            let v = o.update(&meas(k, [1e-3, -2e-3], [0.0; 2], [0.0; 2])).qd;
            for i in 0..2 {
                close(&format!("{hz} Hz: v{i}(k)/v{i}(k−1) at {k}"), v[i] / prev[i], pole);
            }
            prev = v;
        }
    }
}

/// Levant's gains (ι1, ι2, ι3) for Lipschitz constant `iota`.
fn gains(iota: f64, form: GainForm) -> [f64; 3] {
    let l2 = match form {
        GainForm::Printed => 1.5 * iota.powf(1.0 / 3.0),
        GainForm::Standard => 1.5 * iota.powf(0.5),
    };
    [3.0 * iota.powf(1.0 / 3.0), l2, 1.1 * iota]
}

#[test]
fn levant_starts_at_the_first_sample_and_rests_on_a_constant() {
    let mut l = Levant::<2>::new(4.2, GainForm::Printed, T, 3);
    let q = SVector::<f64, 2>::new(0.7, -1.2);
    for k in 0..5 {
        assert_eq!(l.update(&q), SVector::<f64, 2>::zeros(), "step {k}: a constant has zero velocity");
        assert_eq!(l.state()[0], q);
        assert_eq!(l.state()[1..], [SVector::<f64, 2>::zeros(); 2], "sign(0) = 0 keeps φ2 at rest");
    }
}

#[test]
fn levant_takes_one_euler_step_of_eq_37() {
    let (iota, delta): (f64, f64) = (4.2, 1e-3);
    for form in [GainForm::Printed, GainForm::Standard] {
        let [l1, l2, l3] = gains(iota, form);
        for (i, g) in Levant::<1>::new(iota, form, T, 1).gains.iter().zip([l1, l2, l3]) {
            close("gain", *i, g);
        }
        let mut l = Levant::<1>::new(iota, form, T, 1);
        l.update(&SVector::from([0.0]));
        // From φ = 0 with q = δ > 0: v0 = ι1 δ^(2/3), v1 = ι2 √v0, φ̇2 = ι3.
        let v0 = l1 * delta.powf(2.0 / 3.0);
        let v1 = l2 * v0.sqrt();
        assert_eq!(l.update(&SVector::from([delta]))[0], 0.0, "the estimate is φ1 before the step");
        let [p0, p1, p2] = l.state().map(|p| p[0]);
        close("φ0", p0, T * v0);
        close("φ1", p1, T * v1);
        close("φ2", p2, T * l3);
    }
}

#[test]
fn levant_substeps_are_euler_steps_of_the_period_divided() {
    // Over a smooth signal, one update with n substeps is n updates of a
    // differentiator at period T/n fed the same sample.
    for n in [2u32, 5] {
        let mut sub = Levant::<2>::new(4.2, GainForm::Standard, T, n);
        let mut fine = Levant::<2>::new(4.2, GainForm::Standard, T / n as f64, 1);
        for k in 0..300 {
            let t = k as f64 * T;
            let q = SVector::<f64, 2>::new((3.0 * t).sin(), 0.2 * t * t);
            sub.update(&q);
            for _ in 0..n {
                fine.update(&q);
            }
            assert_eq!(sub.state(), fine.state(), "{n} substeps, step {k}");
        }
    }
}

#[test]
fn levant_takes_a_second_euler_step_of_eq_37_from_a_moving_state() {
    // The first step leaves every φ non-zero, so the second one uses all
    // three terms of Eq. 37: v0 = −ι1 sig^{2/3}(φ0 − q) + φ1,
    // v1 = −ι2 sig^{1/2}(φ1 − v0) + φ2, φ̇2 = −ι3 sign(φ2 − v1).
    let (iota, delta): (f64, f64) = (4.2, 1e-3);
    for form in [GainForm::Printed, GainForm::Standard] {
        let [l1, l2, l3] = gains(iota, form);
        let mut l = Levant::<1>::new(iota, form, T, 1);
        l.update(&SVector::from([0.0]));
        l.update(&SVector::from([delta]));
        let (p0, p1, p2) = (T * l1 * delta.powf(2.0 / 3.0), T * l2 * (l1 * delta.powf(2.0 / 3.0)).sqrt(), T * l3);
        close("the estimate is φ1 before the step", l.update(&SVector::from([delta]))[0], p1);
        // The signs by hand: φ0 = 4.8e-5 < δ, φ1 = 5e-4 < v0, φ2 = 4.6e-3 < v1.
        let v0 = l1 * (delta - p0).powf(2.0 / 3.0) + p1;
        let v1 = l2 * (v0 - p1).sqrt() + p2;
        assert!(p0 < delta && p1 < v0 && p2 < v1);
        let [q0, q1, q2] = l.state().map(|p| p[0]);
        close("φ0", q0, p0 + T * v0);
        close("φ1", q1, p1 + T * v1);
        close("φ2", q2, p2 + T * l3);
    }
}

#[test]
fn levant_converges_to_the_derivatives_of_a_parabola() {
    // q = a t²/2 has a constant q̈ (Lipschitz constant 0 ≤ ι): the
    // differentiator is exact after a finite transient, up to the sampling
    // period T: |φ0 − q| = O(T), |φ1 − q̇| = O(T^{2/3}), |φ2 − q̈| = O(T^{1/3}).
    let a = [1.5, -0.8];
    for (form, n) in [(GainForm::Printed, 1), (GainForm::Standard, 10)] {
        let mut l = Levant::<2>::new(4.2, form, T, n);
        let mut worst = [0.0f64; 3];
        for k in 0..6000 {
            let t = k as f64 * T;
            let q = SVector::<f64, 2>::new(0.5 * a[0] * t * t, 0.5 * a[1] * t * t);
            let est = l.update(&q);
            // The state is now at t + T.
            let s = t + T;
            if s >= 4.0 {
                for i in 0..2 {
                    assert!(est[i].is_finite());
                    let e = [l.state()[0][i] - 0.5 * a[i] * s * s, l.state()[1][i] - a[i] * s, l.state()[2][i] - a[i]];
                    for (w, e) in worst.iter_mut().zip(e) {
                        *w = w.max(e.abs());
                    }
                }
            }
        }
        // The bounds with unit constants in T (the sample is held over a
        // period, so φ0 may lag q by up to |q̇| T < 1.5 · 6 · T ≈ 9e-3).
        let bound = [10.0 * T, T.powf(2.0 / 3.0), T.powf(1.0 / 3.0)];
        for i in 0..3 {
            assert!(worst[i] < bound[i], "{form:?}, {n} substeps: |φ{i} − q^({i})| up to {:e} ≥ {:e}", worst[i], bound[i]);
        }
    }
}
