//! The first-order integrators (`Integrator::step_states`, used for
//! model-exchange FMUs) against closed forms, and against the `(q, v)`
//! integrators they mirror.

use plant::Vector;
use plant::integrator::{Integrator, Method, Stages, Tolerance};

/// ẋ = λ x with `method`, `n` steps of `h` from x = 1.
fn decay(method: Method, lambda: f64, h: f64, n: usize) -> f64 {
    let mut integ = Integrator::new(method, Tolerance::default());
    let (mut x, mut stages) = ([1.0], Stages::new(1));
    for k in 0..n {
        integ
            .step_states(k as f64 * h, h, &mut x, &mut stages, |_, x, dx| {
                dx[0] = lambda * x[0];
                Ok::<(), ()>(())
            })
            .unwrap();
    }
    x[0]
}

#[test]
fn on_a_linear_ode_each_method_gives_its_amplification_factor_to_the_power_of_the_steps() {
    let (lambda, h, n) = (-2.0, 0.05, 200);
    let z: f64 = lambda * h;
    // One step of each method on ẋ = λx multiplies x by its stability polynomial in z = λh.
    let euler = (1.0 + z).powi(n as i32);
    let rk4 = (1.0 + z + z * z / 2.0 + z.powi(3) / 6.0 + z.powi(4) / 24.0).powi(n as i32);
    for (method, expected) in [(Method::Euler, euler), (Method::Rk4, rk4)] {
        let x = decay(method, lambda, h, n);
        assert!(((x - expected) / expected).abs() <= 1e-12, "{method:?}: {x} against {expected}");
    }
    // RK4's global error at t = 10 is well below Euler's and matches e^{λt} to O(h⁴).
    let exact = (lambda * h * n as f64).exp();
    assert!(((rk4 - exact) / exact).abs() < 1e-4 && ((euler - exact) / exact).abs() > 1e-2);
    // Dormand–Prince keeps to its tolerance (rtol 1e-10) over the run (x stays well above atol 1e-12).
    let (x, exact) = (decay(Method::Dopri5, -0.5, h, n), (-0.5 * h * n as f64).exp());
    assert!(((x - exact) / exact).abs() <= 1e-8, "dopri5: {x} against e^(λt) = {exact}");
}

#[test]
fn on_a_pendulum_each_method_matches_the_second_order_integrator_to_the_bit() {
    // q̈ = −9.81 sin q − 0.3 q̇, as (q, v) and as x = [q, v].
    let a = |_: f64, q: &Vector<1>, v: &Vector<1>| Vector::<1>::new(-9.81 * q[0].sin() - 0.3 * v[0]);
    for method in [Method::Euler, Method::Rk4, Method::Dopri5] {
        let (mut second, mut first) = (Integrator::new(method, Tolerance::default()), Integrator::new(method, Tolerance::default()));
        let (mut q, mut v) = (Vector::<1>::new(1.2), Vector::<1>::new(0.0));
        let (mut x, mut stages) = ([1.2, 0.0], Stages::new(2));
        for k in 0..500 {
            let (t, h) = (k as f64 * 0.01, 0.01);
            (q, v) = second.step(t, h, &q, &v, a);
            first
                .step_states(t, h, &mut x, &mut stages, |t, x, dx| {
                    dx[0] = x[1];
                    dx[1] = a(t, &Vector::<1>::new(x[0]), &Vector::<1>::new(x[1]))[0];
                    Ok::<(), ()>(())
                })
                .unwrap();
            assert!(x == [q[0], v[0]], "{method:?}, step {k}: {x:?} against ({}, {})", q[0], v[0]);
        }
        assert!(q[0].abs() < 1.2, "{method:?}: the damped pendulum swings lower");
    }
}

#[test]
fn the_first_error_of_the_derivative_stops_the_step() {
    for method in [Method::Euler, Method::Rk4, Method::Dopri5] {
        let mut integ = Integrator::new(method, Tolerance::default());
        let (mut x, mut stages, mut calls) = ([1.0], Stages::new(1), 0);
        let r = integ.step_states(0.0, 0.1, &mut x, &mut stages, |_, _, _| {
            calls += 1;
            Err("the FMU failed")
        });
        assert_eq!((r, calls), (Err("the FMU failed"), 1), "{method:?}");
    }
}
