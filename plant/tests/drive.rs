//! The drive (plant/src/drive.rs) against closed forms, with its own step
//! at 50 µs: the winding's first-order step with a locked rotor, the same
//! against the back-EMF of a turning one, the PI current loop's
//! second-order step response, and the first-order loop its default gains
//! give.

use nalgebra::Complex;
use nalgebra::{Matrix2, Vector2};
use plant::Dynamics;
use plant::drive::{Drive, DriveSpec, JointDrive, Motor, Rotor};

/// The drive's step (s).
const H: f64 = 50e-6;

fn motor() -> Motor {
    Motor {
        r: 0.8,
        l: 2.5e-3,
        kt: 0.12,
        ke: 0.12,
        gear: 50.0,
        efficiency: 0.9,
        rotor_inertia: 3e-5,
        bus: f64::INFINITY,
        kp: 0.6,
        ki: 900.0,
        resolution: 0.0,
    }
}

/// The joint torque that asks for current `i` of `m`.
fn torque_for(m: &Motor, i: f64) -> f64 {
    i * m.gear * m.efficiency * m.kt
}

#[test]
fn a_locked_rotor_under_a_voltage_step_follows_the_windings_exponential() {
    // A reference far beyond the bus: the loop applies +V_bus throughout.
    let m = Motor { bus: 24.0, ..motor() };
    let mut d = JointDrive::new(m);
    for k in 1..=200 {
        d.advance(H, 1e9, 0.0);
        let t = k as f64 * H;
        let exact = m.bus / m.r * (1.0 - (-t * m.r / m.l).exp());
        assert!((d.current() - exact).abs() < 1e-9, "t = {t}: i = {}, closed form {exact}", d.current());
        assert_eq!(d.voltage(), m.bus);
        // Anti-windup: the integral is held while the bus limits the loop.
        assert_eq!(d.integral(), 0.0);
    }
    assert!((d.torque() - torque_for(&m, d.current())).abs() < 1e-12);
}

#[test]
fn a_turning_rotor_meets_its_back_emf() {
    // ω = n q̇: the steady current is (V_bus − k_e n q̇) / R.
    let m = Motor { bus: 24.0, ..motor() };
    let qd = 2.0;
    let mut d = JointDrive::new(m);
    for k in 1..=200 {
        d.advance(H, 1e9, qd);
        let t = k as f64 * H;
        let exact = (m.bus - m.ke * m.gear * qd) / m.r * (1.0 - (-t * m.r / m.l).exp());
        assert!((d.current() - exact).abs() < 1e-9, "t = {t}: i = {}, closed form {exact}", d.current());
    }
}

/// The unit step response of `I/I* = (k_p s + k_i) / (L s² + (k_p + R) s + k_i)`
/// at `t`, by partial fractions at the two poles.
fn pi_step(m: &Motor, t: f64) -> f64 {
    let (a, b, c) = (m.l, m.kp + m.r, m.ki);
    let disc = Complex::new(b * b - 4.0 * a * c, 0.0).sqrt();
    let p = [(-b + disc) / (2.0 * a), (-b - disc) / (2.0 * a)];
    let mut i = Complex::new(1.0, 0.0);
    for k in 0..2 {
        let (pk, other) = (p[k], p[1 - k]);
        let residue = (pk * m.kp + m.ki) / (pk * a * (pk - other));
        i += residue * (pk * t).exp();
    }
    i.re
}

#[test]
fn the_closed_current_loop_follows_its_second_order_step_response() {
    let m = motor();
    // Underdamped: (k_p + R)² < 4 L k_i.
    assert!((m.kp + m.r).powi(2) < 4.0 * m.l * m.ki);
    let target = 3.0;
    let mut d = JointDrive::new(m);
    let mut peak: f64 = 0.0;
    for k in 1..=800 {
        d.advance(H, torque_for(&m, target), 0.0);
        let t = k as f64 * H;
        let exact = target * pi_step(&m, t);
        assert!((d.current() - exact).abs() < 1e-9, "t = {t}: i = {}, closed form {exact}", d.current());
        peak = peak.max(d.current());
    }
    // It overshoots, then settles on the reference (integral action).
    assert!(peak > 1.05 * target, "peak {peak}");
    assert!((d.current() - target).abs() < 1e-3 * target);
}

#[test]
fn the_default_gains_give_a_first_order_loop_at_the_bandwidth() {
    let spec: DriveSpec = toml::from_str(
        "resistance = 0.8\ninductance = 2.5e-3\ntorque_constant = 0.12\nbus_voltage = 48\ngear_ratio = 50\ncurrent_bandwidth = 800",
    )
    .unwrap();
    spec.validate(1).unwrap();
    let m = spec.motor(0);
    let wc = 2.0 * std::f64::consts::PI * 800.0;
    let mut d = JointDrive::new(m);
    for k in 1..=100 {
        d.advance(H, torque_for(&m, 2.0), 0.0);
        let exact = 2.0 * (1.0 - (-wc * k as f64 * H).exp());
        assert!((d.current() - exact).abs() < 1e-9, "step {k}: i = {}, closed form {exact}", d.current());
    }
}

#[test]
fn a_coarse_current_sensor_keeps_the_current_within_its_resolution() {
    let m = Motor { resolution: 0.05, ..motor() };
    let mut d = JointDrive::new(m);
    let target = 1.23;
    for _ in 0..4000 {
        d.advance(H, torque_for(&m, target), 0.0);
    }
    assert_eq!(d.measured(), (d.current() / 0.05).round() * 0.05);
    for _ in 0..200 {
        d.advance(H, torque_for(&m, target), 0.0);
        assert!((d.current() - target).abs() <= 0.05, "i = {}", d.current());
    }
}

#[test]
fn the_rotor_adds_its_reflected_inertia_to_the_mass_matrix_only() {
    struct Point;
    impl Dynamics<2> for Point {
        fn mass_matrix(&self, q: &Vector2<f64>) -> Matrix2<f64> {
            Matrix2::new(2.0 + q[1].cos(), 0.3, 0.3, 1.0)
        }
        fn coriolis(&self, _: &Vector2<f64>, qd: &Vector2<f64>) -> Vector2<f64> {
            qd * 0.1
        }
        fn gravity(&self, q: &Vector2<f64>) -> Vector2<f64> {
            Vector2::new(q[0].sin(), 0.0)
        }
    }
    let spec: DriveSpec = toml::from_str(
        "resistance = 1\ninductance = 1e-3\ntorque_constant = 0.1\nbus_voltage = 24\ngear_ratio = [100, 10]\nrotor_inertia = 2e-5",
    )
    .unwrap();
    spec.validate(2).unwrap();
    let drive = Drive::<2>::new(&spec);
    assert_eq!(drive.reflected_inertia(), Vector2::new(100.0 * 100.0 * 2e-5, 10.0 * 10.0 * 2e-5));
    let rotor = Rotor { inner: Box::new(Point), inertia: drive.reflected_inertia() };
    let (q, qd) = (Vector2::new(0.4, 1.1), Vector2::new(-0.5, 2.0));
    let t = rotor.terms(&q, &qd);
    assert_eq!(t.m, Point.mass_matrix(&q) + Matrix2::new(0.2, 0.0, 0.0, 0.002));
    assert_eq!((t.cqd, t.g), (Point.coriolis(&q, &qd), Point.gravity(&q)));
}

#[test]
fn a_drive_spec_names_the_field_it_refuses() {
    let base = "resistance = 1\ninductance = 1e-3\ntorque_constant = 0.1\nbus_voltage = 24\n";
    for (extra, field) in [
        ("efficiency = 1.2", "drive.efficiency"),
        ("rate = 0", "drive.rate"),
        ("gear_ratio = [1, 2, 3]", "drive.gear_ratio"),
        ("current_kp = -1", "drive.current_kp"),
        ("rotor_inertia = nan", "drive.rotor_inertia"),
    ] {
        let spec: DriveSpec = toml::from_str(&format!("{base}{extra}")).unwrap();
        let e = spec.validate(2).unwrap_err();
        assert_eq!(e.path, field, "{extra}: {e}");
    }
    let e = toml::from_str::<DriveSpec>("resistance = 1\ninductance = 1e-3\nbus_voltage = 24").unwrap_err();
    assert!(e.to_string().contains("torque_constant"), "{e}");
}
