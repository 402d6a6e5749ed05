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
    let spec = toml::from_str::<DriveSpec>("resistance = 1\ninductance = 1e-3\nbus_voltage = 24").unwrap();
    let e = spec.validate(2).unwrap_err();
    assert_eq!((e.path.as_str(), e.message.as_str()), ("drive.torque_constant", "is required with [drive]"), "{e}");
    // With an FMU as the motors, an electrical key is the FMU's: refused.
    for (extra, field) in [
        ("resistance = 1", "drive.resistance"),
        ("current_bandwidth = 500", "drive.current_bandwidth"),
        ("gear_ratio = 0", "drive.gear_ratio"),
    ] {
        let spec: DriveSpec = toml::from_str(&format!("{extra}\n[fmu]\npath = \"motor.fmu\"")).unwrap();
        assert_eq!(spec.validate(2).unwrap_err().path, field, "{extra}");
    }
    let spec: DriveSpec = toml::from_str("gear_ratio = 100\nrotor_inertia = 1e-5\n[fmu]\npath = \"motor.fmu\"").unwrap();
    spec.validate(2).unwrap();
}

/// A rigid rotor of inertia `J` (no gravity, no Coriolis).
struct Inertia(f64);

impl Dynamics<1> for Inertia {
    fn mass_matrix(&self, _: &plant::Vector<1>) -> plant::Matrix<1> {
        plant::Matrix::<1>::from_element(self.0)
    }
    fn coriolis(&self, _: &plant::Vector<1>, _: &plant::Vector<1>) -> plant::Vector<1> {
        plant::Vector::<1>::zeros()
    }
    fn gravity(&self, _: &plant::Vector<1>) -> plant::Vector<1> {
        plant::Vector::<1>::zeros()
    }
}

/// The plant's rotor under a constant torque command through a drive
/// stepping at `rate`: `(q, q̇, i)` every millisecond for 50 ms.
fn rotor_run(rate: f64) -> Vec<[f64; 3]> {
    use plant::integrator::{Integrator, Method, Tolerance};
    let spec: DriveSpec = toml::from_str(&format!(
        "rate = {rate}\nresistance = 0.8\ninductance = 2.5e-3\ntorque_constant = 0.12\nbus_voltage = 1e6\ngear_ratio = 50\nefficiency = 0.9\nrotor_inertia = 3e-5\ncurrent_kp = 0.6\ncurrent_ki = 900"
    ))
    .unwrap();
    spec.validate(1).unwrap();
    let integ = Integrator::new(Method::Rk4, Tolerance::default());
    let zero = plant::Vector::<1>::zeros();
    let mut p = plant::Plant::new(
        Box::new(Inertia(0.05)),
        plant::friction::Friction::none(),
        plant::disturbance::Disturbance::none(),
        integ,
        1_000_000,
        zero,
        zero,
    )
    .with_drive(Drive::new(&spec));
    let act = bus::Actuation { dof: 1, tau: bus::joints(&plant::Vector::<1>::new(torque_for(&motor(), 2.0))), ..Default::default() };
    p.push(&act);
    // Later actuations are dropped: the first command holds.
    let mut held = act;
    held.dropped = 1;
    let mut out = Vec::new();
    for k in 1..=50 {
        let s = p.advance(&held, k * 1_000_000, k as u64);
        out.push([s.q[0], s.qd[0], s.drive.current[0]]);
    }
    out
}

#[test]
fn a_rotor_through_its_drive_converges_to_the_coupled_systems_exponential() {
    // States (q, q̇, i, z) and the constant input: one linear system,
    // q̈ = n η k_t i / (J + n² J_m), L di/dt = u − R i − k_e n q̇, with the
    // loop's u (motor() has the gains used above).
    let m = motor();
    let (j, target) = (0.05 + m.gear * m.gear * m.rotor_inertia, 2.0);
    let mut a = nalgebra::SMatrix::<f64, 5, 5>::zeros();
    a[(0, 1)] = 1.0;
    a[(1, 2)] = m.gear * m.efficiency * m.kt / j;
    a[(2, 1)] = -m.ke * m.gear / m.l;
    a[(2, 2)] = -(m.kp + m.r) / m.l;
    a[(2, 3)] = m.ki / m.l;
    a[(2, 4)] = m.kp * target / m.l;
    a[(3, 2)] = -1.0;
    a[(3, 4)] = target;
    let exact = |t: f64| (a * t).exp() * nalgebra::SVector::<f64, 5>::new(0.0, 0.0, 0.0, 0.0, 1.0);
    let error = |rate: f64| {
        let run = rotor_run(rate);
        let mut worst = [0.0f64; 3];
        for (k, got) in run.iter().enumerate() {
            let x = exact((k + 1) as f64 * 1e-3);
            for c in 0..3 {
                worst[c] = worst[c].max((got[c] - x[c]).abs());
            }
        }
        worst
    };
    let (coarse, fine) = (error(20_000.0), error(40_000.0));
    eprintln!("drive at 20 kHz: |Δq|, |Δq̇|, |Δi| ≤ {coarse:?}; at 40 kHz: {fine:?}");
    // Holding the torque and the velocity for a drive step is a first-order
    // error: halving the step halves it, in every state.
    for c in 0..3 {
        let ratio = fine[c] / coarse[c];
        assert!((0.4..0.6).contains(&ratio), "state {c}: error {} at 20 kHz, {} at 40 kHz", coarse[c], fine[c]);
    }
    // And it is small: under 1 % of the current's step at 20 kHz.
    assert!(coarse[2] < 0.01 * target, "{coarse:?}");
}

#[test]
fn the_torque_limit_acts_on_the_applied_torque() {
    let spec: DriveSpec =
        toml::from_str("resistance = 1\ninductance = 1e-3\ntorque_constant = 0.1\nbus_voltage = 24\ngear_ratio = 10").unwrap();
    let mut d = Drive::<2>::new(&spec).with_torque_limit(plant::Vector::<2>::new(1.5, f64::INFINITY));
    // 24 V into 1 Ω: up to 24 A, 24 N·m at the joint.
    for k in 0..100 {
        d.advance(k * 50_000, 50_000, &plant::Vector::<2>::new(50.0, -50.0), &plant::Vector::<2>::zeros()).unwrap();
    }
    let (tau, i) = (d.torque(), d.current());
    assert_eq!(tau[0], 1.5, "{tau}");
    assert!((tau[1] - 10.0 * 0.1 * i[1]).abs() < 1e-12 && tau[1] < -20.0, "{tau}");
}

/// A one-joint drive of `motor()` with `fault`, stepping at 20 kHz.
fn faulty(fault: plant::drive::DriveFault, bus: f64) -> Drive<1> {
    let m = motor();
    let spec: DriveSpec = toml::from_str(&format!(
        "resistance = {}\ninductance = {}\ntorque_constant = {}\nback_emf = {}\ngear_ratio = {}\nefficiency = {}\nrotor_inertia = {}\nbus_voltage = {bus}\ncurrent_kp = {}\ncurrent_ki = {}",
        m.r, m.l, m.kt, m.ke, m.gear, m.efficiency, m.rotor_inertia, m.kp, m.ki
    ))
    .unwrap();
    Drive::new(&spec).with_faults(vec![fault])
}

/// Steps `d` from `from` to `to` (ns) as the plant does: on its grid and
/// at the faults' instants, entering each step's faults first.
fn step_drive(d: &mut Drive<1>, from: i64, to: i64, tau: f64) {
    let mut t = from;
    while t < to {
        let end = d.next_step(t).min(to);
        d.enter(t);
        d.advance(t, end - t, &plant::Vector::<1>::new(tau), &plant::Vector::<1>::zeros()).unwrap();
        t = end;
    }
    d.enter(t);
}

#[test]
fn an_open_phase_takes_its_fraction_of_the_torque_from_its_instant() {
    let m = motor();
    // An onset off the drive's grid: the drive steps there too.
    let fault = plant::drive::DriveFault { start: 1_010_000, open_phase: 0.25, ..Default::default() };
    let mut d = faulty(fault, f64::INFINITY);
    assert_eq!(d.next_step(1_000_000), 1_010_000);
    step_drive(&mut d, 0, 1_010_000, torque_for(&m, 2.0));
    let full = m.gear * m.efficiency * m.kt * d.current()[0];
    assert!((d.torque()[0] - full * 0.75).abs() < 1e-12 * full.abs(), "at the onset: {} against {}", d.torque()[0], full * 0.75);
    step_drive(&mut d, 1_010_000, 200_000_000, torque_for(&m, 2.0));
    // The loop still regulates the current (its reference does not know):
    // the joint gets 75 % of the commanded torque.
    assert!((d.current()[0] - 2.0).abs() < 1e-9, "{}", d.current()[0]);
    assert!((d.torque()[0] - 0.75 * torque_for(&m, 2.0)).abs() < 1e-9);
}

#[test]
fn a_biased_current_sensor_shifts_the_current_by_its_bias() {
    // The integral drives the measured current i + b to the reference: i → i* − b.
    let m = motor();
    let fault = plant::drive::DriveFault { start: 150_000_000, end: Some(400_000_000), current_bias: 0.4, ..Default::default() };
    let mut d = faulty(fault, f64::INFINITY);
    step_drive(&mut d, 0, 150_000_000, torque_for(&m, 2.0));
    assert!((d.current()[0] - 2.0).abs() < 1e-9);
    step_drive(&mut d, 150_000_000, 400_000_000, torque_for(&m, 2.0));
    assert!((d.current()[0] - 1.6).abs() < 1e-9, "{}", d.current()[0]);
    // It ends: back to the reference.
    step_drive(&mut d, 400_000_000, 650_000_000, torque_for(&m, 2.0));
    assert!((d.current()[0] - 2.0).abs() < 1e-9, "{}", d.current()[0]);
}

#[test]
fn a_bus_sag_lowers_a_saturated_current_along_the_windings_exponential() {
    let m = motor();
    let (bus, sag, at) = (24.0, 0.3, 100_000_000);
    let mut d = faulty(plant::drive::DriveFault { start: at, bus_sag: sag, ..Default::default() }, bus);
    // Locked rotor, a reference far beyond the bus: +V_bus throughout.
    step_drive(&mut d, 0, at, 1e9);
    let i0 = d.current()[0];
    assert!((i0 - bus / m.r).abs() < 1e-9);
    for k in 1..=100 {
        let t = at + k * 50_000;
        step_drive(&mut d, t - 50_000, t, 1e9);
        let low = bus * (1.0 - sag) / m.r;
        let exact = low + (i0 - low) * (-((t - at) as f64 * 1e-9) * m.r / m.l).exp();
        assert!((d.current()[0] - exact).abs() < 1e-9, "t = {t}: {} against {exact}", d.current()[0]);
        assert_eq!(d.voltage()[0], bus * (1.0 - sag));
    }
}

/// One unsaturated step of the loop, for real and for complex eigenvalues
/// of its 2×2 matrix, against nalgebra's exponential of the
/// augmented 3×3 system `[[A, c], [0, 0]]` (Padé, independent of the
/// drive's closed form): the same `(i, z)` to 1e-13, relative.
#[test]
fn one_step_of_the_loop_equals_the_exponential_of_the_augmented_system() {
    // kp = 6 R: distinct real roots; the default-like gains; kp small, ki large: complex roots.
    let m = motor();
    for (kp, ki) in [(4.8, 900.0), (2.0 * std::f64::consts::PI * 1000.0 * m.l, 2.0 * std::f64::consts::PI * 1000.0 * m.r), (0.05, 5e5)] {
        let m = Motor { kp, ki, ..m };
        let mut d = JointDrive::new(m);
        let tau = torque_for(&m, 1.5);
        for _ in 0..7 {
            d.advance(H, tau, 0.0);
        }
        let (i0, z0) = (d.current(), d.integral());
        d.advance(H, tau, 0.0);
        let target = tau / (m.gear * m.efficiency * m.kt);
        let mut a = nalgebra::Matrix3::<f64>::zeros();
        a[(0, 0)] = -(m.kp + m.r) / m.l;
        a[(0, 1)] = m.ki / m.l;
        a[(1, 0)] = -1.0;
        a[(0, 2)] = m.kp * target / m.l;
        a[(1, 2)] = target;
        let x = (a * H).exp() * nalgebra::Vector3::new(i0, z0, 1.0);
        let disc = a[(0, 0)].powi(2) - 4.0 * a[(0, 1)];
        for (got, want, what) in [(d.current(), x[0], "i"), (d.integral(), x[1], "z")] {
            assert!((got - want).abs() <= 1e-13 * want.abs(), "kp {kp}, ki {ki} (discriminant {disc:e}): {what} {got} vs {want}");
        }
    }
}
