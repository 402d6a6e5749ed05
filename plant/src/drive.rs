//! The drive electronics of each joint (`[drive]`): a DC or BLDC motor seen
//! as its q axis, a PI current loop on the torque command, a DC-bus voltage
//! limit with anti-windup and a current sensor (docs/drive.md).
//!
//! Per joint, with gear ratio `n`, motor velocity `ω = n q̇` and the current
//! reference `i* = τ_cmd / (n η k_t)`:
//! - winding: `L di/dt = u − R i − k_e ω`;
//! - current loop: `u = k_p (i* − i_m) + k_i z`, `ż = i* − i_m`, with the
//!   measured current `i_m = i + b` rounded to the sensor's resolution;
//! - bus limit: `|u| ≤ V_bus`; while the loop asks for more, `u = ±V_bus`
//!   and `z` is held (conditional integration, the anti-windup);
//! - applied torque: `τ = n η k_t i`, within the scenario's torque limit,
//!   and the rotor's reflected inertia `n² J_m` on the diagonal of `M`
//!   ([`Rotor`]).
//!
//! The drive steps at its own rate, and also at every instant at which the
//! plant's input changes (actuation, fault switches). Within a step the
//! torque command, `ω` and the sensor's rounding error are held; the
//! winding and the current loop are then a linear system, which the step
//! integrates exactly (the closed-form exponential): the drive's error is that of
//! holding `ω` and the torque for one drive step, not an integrator's. The
//! bus limit is decided at the start of each step.

use serde::{Deserialize, Serialize};

use crate::{FieldError, Matrix, PerJoint, Vector};

/// `[drive]`: the motor and its current loop on every joint.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct DriveSpec {
    /// Steps per second of the drive (Hz). It also steps at every instant at
    /// which the plant's input changes.
    #[serde(default = "default_rate")]
    pub rate: f64,
    /// Winding resistance `R` (Ω), per joint (required without `[drive.fmu]`).
    #[serde(default, skip_serializing_if = "PerJoint::is_empty")]
    pub resistance: PerJoint,
    /// Winding inductance `L` (H), per joint.
    #[serde(default, skip_serializing_if = "PerJoint::is_empty")]
    pub inductance: PerJoint,
    /// Torque constant `k_t` (N·m/A, motor side), per joint.
    #[serde(default, skip_serializing_if = "PerJoint::is_empty")]
    pub torque_constant: PerJoint,
    /// Back-EMF constant `k_e` (V·s/rad); not given: `k_t` (SI units make them equal).
    #[serde(default, skip_serializing_if = "PerJoint::is_empty")]
    pub back_emf: PerJoint,
    /// Gear ratio `n` (motor turns per joint turn).
    #[serde(default = "one")]
    pub gear_ratio: PerJoint,
    /// Gear efficiency `η`, in (0, 1].
    #[serde(default = "one")]
    pub efficiency: PerJoint,
    /// Rotor inertia `J_m` (kg·m², motor side); `n² J_m` adds to the joint's.
    #[serde(default = "zero")]
    pub rotor_inertia: PerJoint,
    /// DC-bus voltage `V_bus` (V): the most the current loop can apply.
    #[serde(default, skip_serializing_if = "PerJoint::is_empty")]
    pub bus_voltage: PerJoint,
    /// Bandwidth of the current loop (Hz) that sets the gains not given:
    /// `k_p = 2π f L`, `k_i = 2π f R` (the loop's pole cancels the winding's).
    #[serde(default = "default_bandwidth")]
    pub current_bandwidth: f64,
    /// Proportional gain `k_p` (V/A); not given: from `current_bandwidth`.
    #[serde(default, skip_serializing_if = "PerJoint::is_empty")]
    pub current_kp: PerJoint,
    /// Integral gain `k_i` (V/(A·s)); not given: from `current_bandwidth`.
    #[serde(default, skip_serializing_if = "PerJoint::is_empty")]
    pub current_ki: PerJoint,
    /// Resolution of the current sensor (A); 0: exact.
    #[serde(default = "zero")]
    pub current_resolution: PerJoint,
    /// Encoder counts per motor revolution; the measured joint position is
    /// a whole number of counts of `2π / (counts · n)` rad. 0: ideal.
    #[serde(default = "zero")]
    pub encoder_counts: PerJoint,
    /// An FMU as the motors and their current loops, in place of the
    /// built-in model (the electrical keys above are then refused).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fmu: Option<FmuDriveSpec>,
}

/// `[drive.fmu]`: an FMI 2.0 or 3.0 FMU as the drive of every
/// joint, stepped on the drive's segments (docs/guide/fmi.md). Each list
/// names one variable per joint; an empty list: the default names.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct FmuDriveSpec {
    /// The FMU file (FMI 2.0 or 3.0), relative to the scenario file.
    pub path: std::path::PathBuf,
    /// Which of its interfaces runs it; default: co-simulation if it offers
    /// it, else model exchange (its states integrated by `timing.integrator`
    /// over each of the drive's segments).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub interface: Option<crate::fmu_interface::FmuInterface>,
    /// Its parameters, by name, set before initialisation (`--set` and
    /// `--vary drive.fmu.parameters.NAME=…` reach them).
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub parameters: std::collections::BTreeMap<String, f64>,
    /// Inputs: the torque command (N·m); default `tau_cmd1` … `tau_cmdN`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub commands: Vec<String>,
    /// Inputs: the joint velocity (rad/s); default `qd1` … `qdN`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub velocities: Vec<String>,
    /// Outputs: the torque applied to the joint (N·m); default `tau1` … `tauN`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub torques: Vec<String>,
    /// Outputs recorded as the trace's `i` (A); default `i1` … `iN` if the FMU has them, else NaN.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub currents: Vec<String>,
    /// Outputs recorded as the trace's `u` (V); default `u1` … `uN` if the FMU has them, else NaN.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub voltages: Vec<String>,
    /// Inputs a current-bias fault sets (A); default `current_bias1` … if the FMU has them.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub current_bias: Vec<String>,
    /// Inputs a bus-sag fault sets to the fraction of `V_bus` left; default `bus_factor1` … if the FMU has them.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub bus_factor: Vec<String>,
}

fn default_rate() -> f64 {
    20_000.0
}
fn default_bandwidth() -> f64 {
    1_000.0
}
fn one() -> PerJoint {
    PerJoint::All(1.0)
}
fn zero() -> PerJoint {
    PerJoint::All(0.0)
}

impl DriveSpec {
    /// Checks every field against a robot of `dof` joints; the error names the field.
    pub fn validate(&self, dof: usize) -> Result<(), FieldError> {
        let field = |name: &str| format!("drive.{name}");
        if !(self.rate.is_finite() && self.rate > 0.0 && self.rate <= 1e9) {
            return Err(FieldError::new(field("rate"), format!("{} is out of range: a rate in Hz, above 0 and at most 1e9", self.rate)));
        }
        if !(self.current_bandwidth.is_finite() && self.current_bandwidth > 0.0) {
            return Err(FieldError::new(field("current_bandwidth"), format!("{} is out of range: above 0 Hz", self.current_bandwidth)));
        }
        if self.fmu.is_some() {
            return self.validate_with_fmu(dof);
        }
        let required = [
            ("resistance", &self.resistance, "above 0 Ω"),
            ("inductance", &self.inductance, "above 0 H"),
            ("torque_constant", &self.torque_constant, "above 0 N·m/A"),
            ("bus_voltage", &self.bus_voltage, "above 0 V"),
            ("gear_ratio", &self.gear_ratio, "above 0"),
        ];
        for (name, v, what) in required {
            if v.is_empty() {
                return Err(FieldError::new(field(name), "is required with [drive]"));
            }
            v.check(&field(name), dof, |x| x > 0.0, what)?;
        }
        self.efficiency.check(&field("efficiency"), dof, |x| x > 0.0 && x <= 1.0, "in (0, 1]")?;
        self.rotor_inertia.check(&field("rotor_inertia"), dof, |x| x >= 0.0, "0 or more kg·m²")?;
        self.current_resolution.check(&field("current_resolution"), dof, |x| x >= 0.0, "0 (exact) or more A")?;
        self.encoder_counts.check(
            &field("encoder_counts"),
            dof,
            |x| x >= 0.0 && x.fract() == 0.0,
            "0 (ideal) or a whole number of counts",
        )?;
        for (name, v, what) in [
            ("back_emf", &self.back_emf, "0 or more V·s/rad"),
            ("current_kp", &self.current_kp, "0 or more V/A"),
            ("current_ki", &self.current_ki, "0 or more V/(A·s)"),
        ] {
            if !v.is_empty() {
                v.check(&field(name), dof, |x| x >= 0.0, what)?;
            }
        }
        Ok(())
    }

    /// With `[drive.fmu]` the FMU is the motor and its loop: only the
    /// mechanical keys (`gear_ratio`, `rotor_inertia`, `encoder_counts`)
    /// and `rate` stay; an electrical key is refused, not ignored.
    fn validate_with_fmu(&self, dof: usize) -> Result<(), FieldError> {
        let electrical = [
            ("resistance", !self.resistance.is_empty()),
            ("inductance", !self.inductance.is_empty()),
            ("torque_constant", !self.torque_constant.is_empty()),
            ("back_emf", !self.back_emf.is_empty()),
            ("efficiency", self.efficiency != one()),
            ("bus_voltage", !self.bus_voltage.is_empty()),
            ("current_bandwidth", self.current_bandwidth != default_bandwidth()),
            ("current_kp", !self.current_kp.is_empty()),
            ("current_ki", !self.current_ki.is_empty()),
            ("current_resolution", self.current_resolution != zero()),
        ];
        if let Some((name, _)) = electrical.iter().find(|(_, given)| *given) {
            return Err(FieldError::new(
                format!("drive.{name}"),
                "is the FMU's with [drive.fmu]: remove it, or set it as one of drive.fmu.parameters",
            ));
        }
        self.gear_ratio.check("drive.gear_ratio", dof, |x| x > 0.0, "above 0")?;
        self.rotor_inertia.check("drive.rotor_inertia", dof, |x| x >= 0.0, "0 or more kg·m²")?;
        self.encoder_counts.check("drive.encoder_counts", dof, |x| x >= 0.0 && x.fract() == 0.0, "0 (ideal) or a whole number of counts")
    }

    /// The drive's step (ns), at least 1.
    pub fn step_ns(&self) -> bus::Time {
        ((1e9 / self.rate).round() as bus::Time).max(1)
    }

    /// The encoder's resolution at joint `j` (0-based), `2π / (counts · n)`
    /// rad; 0 for an ideal encoder.
    pub fn encoder_resolution(&self, j: usize) -> f64 {
        let counts = self.encoder_counts.get(j).unwrap_or(0.0);
        if counts > 0.0 { std::f64::consts::TAU / (counts * self.gear_ratio.get(j).unwrap_or(1.0)) } else { 0.0 }
    }

    /// The motor of joint `j` (0-based), gains filled in from the bandwidth.
    pub fn motor(&self, j: usize) -> Motor {
        let at = |v: &PerJoint, or: f64| v.get(j).unwrap_or(or);
        let (r, l, kt) = (at(&self.resistance, 1.0), at(&self.inductance, 1.0), at(&self.torque_constant, 1.0));
        let wc = 2.0 * std::f64::consts::PI * self.current_bandwidth;
        Motor {
            r,
            l,
            kt,
            ke: at(&self.back_emf, kt),
            gear: at(&self.gear_ratio, 1.0),
            efficiency: at(&self.efficiency, 1.0),
            rotor_inertia: at(&self.rotor_inertia, 0.0),
            bus: at(&self.bus_voltage, f64::INFINITY),
            kp: at(&self.current_kp, wc * l),
            ki: at(&self.current_ki, wc * r),
            resolution: at(&self.current_resolution, 0.0),
        }
    }
}

/// One joint's motor and current loop: the parameters of [`DriveSpec`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Motor {
    /// `R` (Ω).
    pub r: f64,
    /// `L` (H).
    pub l: f64,
    /// `k_t` (N·m/A).
    pub kt: f64,
    /// `k_e` (V·s/rad).
    pub ke: f64,
    /// `n`.
    pub gear: f64,
    /// `η`.
    pub efficiency: f64,
    /// `J_m` (kg·m²).
    pub rotor_inertia: f64,
    /// `V_bus` (V).
    pub bus: f64,
    /// `k_p` (V/A).
    pub kp: f64,
    /// `k_i` (V/(A·s)).
    pub ki: f64,
    /// Current sensor resolution (A); 0: exact.
    pub resolution: f64,
}

/// A fault of the drive (`[[fault]]` with `target = "drive"`): from
/// `start` until `end` (ns), on `joint` (0-based; every joint if `None`),
/// its magnitude scaled by the onset profile `β(t) = 1 − e^(−κ(t − start))`
/// (`ramp` κ; a step if `None`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DriveFault {
    /// Onset (ns).
    pub start: bus::Time,
    /// End (ns); never if `None`.
    pub end: Option<bus::Time>,
    /// Onset rate κ (1/s).
    pub ramp: Option<f64>,
    /// The joint (0-based); every joint if `None`.
    pub joint: Option<usize>,
    /// Current-sensor bias `b` (A): the loop sees `i + b`.
    pub current_bias: f64,
    /// An open phase: the lost fraction of `k_t`.
    pub open_phase: f64,
    /// The lost fraction of `V_bus`.
    pub bus_sag: f64,
}

impl DriveFault {
    /// `β` at `t` (ns): 0 outside the fault.
    fn profile(&self, t: bus::Time) -> f64 {
        if t < self.start || self.end.is_some_and(|e| t >= e) {
            return 0.0;
        }
        self.ramp.map_or(1.0, |k| 1.0 - (-k * bus::secs(t - self.start)).exp())
    }
}

/// What the active drive faults do to one joint's drive.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Impairment {
    /// Added to the measured current (A).
    pub bias: f64,
    /// Factor on `k_t` in the applied torque (an open phase).
    pub torque: f64,
    /// Factor on `V_bus` (a bus sag).
    pub bus: f64,
}

impl Impairment {
    /// No fault.
    pub const NONE: Impairment = Impairment { bias: 0.0, torque: 1.0, bus: 1.0 };
}

/// One joint's drive: its motor and the loop's state `(i, z)`.
#[derive(Clone, Copy, Debug)]
pub struct JointDrive {
    motor: Motor,
    /// What the drive faults do now.
    impaired: Impairment,
    /// Winding current (A).
    i: f64,
    /// The current loop's integral of its error (A·s).
    z: f64,
    /// The inputs of the last step: current reference and motor velocity.
    reference: f64,
    omega: f64,
    /// `(h, Φ(h), Ψ(h))` of the unsaturated loop for the drive's own step.
    cached: (f64, nalgebra::Matrix2<f64>, nalgebra::Matrix2<f64>),
}

impl JointDrive {
    /// At rest: no current, an empty integral.
    pub fn new(motor: Motor) -> Self {
        JointDrive {
            motor,
            impaired: Impairment::NONE,
            i: 0.0,
            z: 0.0,
            reference: 0.0,
            omega: 0.0,
            cached: (f64::NAN, Default::default(), Default::default()),
        }
    }

    /// The winding current `i` (A).
    pub fn current(&self) -> f64 {
        self.i
    }

    /// The current loop's integral `z` (A·s).
    pub fn integral(&self) -> f64 {
        self.z
    }

    /// The current the loop sees: `i` plus a sensor fault's bias, rounded
    /// to the sensor's resolution.
    pub fn measured(&self) -> f64 {
        let (res, seen) = (self.motor.resolution, self.i + self.impaired.bias);
        if res > 0.0 { (seen / res).round() * res } else { seen }
    }

    /// The bus voltage available now (V).
    fn bus(&self) -> f64 {
        self.motor.bus * self.impaired.bus
    }

    /// The voltage the loop applies now, within the bus limit (V).
    pub fn voltage(&self) -> f64 {
        let m = &self.motor;
        (m.kp * (self.reference - self.measured()) + m.ki * self.z).clamp(-self.bus(), self.bus())
    }

    /// The joint torque the motor applies (N·m): `n η k_t i`, times what
    /// an open phase leaves of `k_t`.
    pub fn torque(&self) -> f64 {
        let m = &self.motor;
        m.gear * m.efficiency * m.kt * self.i * self.impaired.torque
    }

    /// Advances `h` seconds under torque command `tau` (N·m, joint side) at
    /// joint velocity `qd`, both held.
    pub fn advance(&mut self, h: f64, tau: f64, qd: f64) {
        let m = self.motor;
        self.reference = tau / (m.gear * m.efficiency * m.kt);
        self.omega = m.gear * qd;
        let emf = m.ke * self.omega;
        // The loop's error uses the measured current; its rounding is held.
        let target = self.reference - (self.measured() - self.i);
        let u = m.kp * (target - self.i) + m.ki * self.z;
        if u.abs() > self.bus() {
            // Saturated: u = ±V_bus, the integral held; L di/dt = u − R i − k_e ω.
            let steady = (u.signum() * self.bus() - emf) / m.r;
            self.i = steady + (self.i - steady) * (-h * m.r / m.l).exp();
            return;
        }
        // x = (i, z): ẋ = A x + c, exactly x(h) = Φ x + Ψ c.
        let (phi, psi) = self.transition(h);
        let (x0, x1, c0, c1) = (self.i, self.z, (m.kp * target - emf) / m.l, target);
        self.i = (phi[(0, 0)] * x0 + phi[(0, 1)] * x1) + (psi[(0, 0)] * c0 + psi[(0, 1)] * c1);
        self.z = (phi[(1, 0)] * x0 + phi[(1, 1)] * x1) + (psi[(1, 0)] * c0 + psi[(1, 1)] * c1);
    }

    /// `Φ(h) = e^{Ah}` and `Ψ(h) = ∫₀ʰ e^{As} ds` of the unsaturated loop,
    /// `A = [[a, b], [−1, 0]]`, in closed form from its eigenvalues (with
    /// `expm1`, so that a short step loses no digits); the drive's own step
    /// is kept.
    fn transition(&mut self, h: f64) -> (nalgebra::Matrix2<f64>, nalgebra::Matrix2<f64>) {
        if self.cached.0 == h {
            return (self.cached.1, self.cached.2);
        }
        let m = &self.motor;
        let (phi, psi) = transition(-(m.kp + m.r) / m.l, m.ki / m.l, h);
        self.cached = (h, phi, psi);
        (phi, psi)
    }
}

/// `expm1(λh)/λ`, and `h` at `λ = 0`.
fn phi1(l: f64, h: f64) -> f64 {
    if l == 0.0 { h } else { (l * h).exp_m1() / l }
}

/// `(Φ(h), Ψ(h))` of `ẋ = A x + c` with `A = [[a, b], [−1, 0]]`: for real
/// distinct eigenvalues λ₁, λ₂ by Sylvester's formula
/// `Φ = (e^{λ₁h}(A − λ₂I) − e^{λ₂h}(A − λ₁I))/(λ₁ − λ₂)` (and `Ψ` with
/// `expm1(λh)/λ` for `e^{λh}`), else `Φ = e^{αh}(cos βh I + sin βh/β (A − αI))`
/// and `Ψ = A⁻¹(Φ − I)` (here `b > 0`). tests/fmus/dcmotor/dcmotor.c
/// computes the same in C.
fn transition(a: f64, b: f64, h: f64) -> (nalgebra::Matrix2<f64>, nalgebra::Matrix2<f64>) {
    let am = [[a, b], [-1.0, 0.0]];
    let eye = |r: usize, c: usize| if r == c { 1.0 } else { 0.0 };
    let (mut phi, mut psi) = (nalgebra::Matrix2::<f64>::zeros(), nalgebra::Matrix2::<f64>::zeros());
    let disc = a * a - 4.0 * b;
    if disc > 0.0 {
        let s = disc.sqrt();
        let l2 = 0.5 * (a - s);
        let l1 = if l2 != 0.0 { b / l2 } else { 0.5 * (a + s) };
        let (e1, e2, f1, f2, w) = ((l1 * h).exp(), (l2 * h).exp(), phi1(l1, h), phi1(l2, h), 1.0 / (l1 - l2));
        for r in 0..2 {
            for c in 0..2 {
                let (m2, m1) = (am[r][c] - l2 * eye(r, c), am[r][c] - l1 * eye(r, c));
                phi[(r, c)] = (e1 * m2 - e2 * m1) * w;
                psi[(r, c)] = (f1 * m2 - f2 * m1) * w;
            }
        }
        return (phi, psi);
    }
    let (al, be) = (0.5 * a, 0.5 * (-disc).sqrt());
    let e = (al * h).exp();
    let (cs, sn) = if be > 0.0 { ((be * h).cos(), (be * h).sin() / be) } else { (1.0, h) };
    for r in 0..2 {
        for c in 0..2 {
            phi[(r, c)] = e * (cs * eye(r, c) + sn * (am[r][c] - al * eye(r, c)));
        }
    }
    let inv = [[0.0, -1.0], [1.0 / b, a / b]];
    for r in 0..2 {
        for c in 0..2 {
            psi[(r, c)] = inv[r][0] * (phi[(0, c)] - eye(0, c)) + inv[r][1] * (phi[(1, c)] - eye(1, c));
        }
    }
    (phi, psi)
}

/// The motors and current loops of all `N` joints from elsewhere (an FMU,
/// `[drive.fmu]`), stepped by [`Drive`] on its segments.
pub trait MotorModel<const N: usize>: Send {
    /// What the drive faults do to each joint from now on (their torque
    /// factor [`Drive`] applies to [`MotorModel::torque`]); called at every
    /// instant at which the drive steps, before [`MotorModel::step`]. A
    /// failure here is returned by the next step.
    fn enter(&mut self, impaired: &[Impairment; N]);
    /// From `t` by `dt` (ns) under the torque command `tau` (N·m) at joint
    /// velocities `qd`, both held.
    fn step(&mut self, t: bus::Time, dt: bus::Time, tau: &Vector<N>, qd: &Vector<N>) -> Result<(), String>;
    /// The joint torques the motors apply now, without a fault (N·m).
    fn torque(&self) -> Vector<N>;
    /// The winding currents (A); NaN where the model gives none.
    fn current(&self) -> Vector<N>;
    /// The voltages applied (V); NaN where the model gives none.
    fn voltage(&self) -> Vector<N>;
}

/// The motors of a [`Drive`]: the built-in model, or one from elsewhere.
enum Motors<const N: usize> {
    Model([JointDrive; N]),
    External(Box<dyn MotorModel<N>>),
}

/// The drives of all `N` joints, stepped at their own rate.
pub struct Drive<const N: usize> {
    motors: Motors<N>,
    step: bus::Time,
    /// The most torque each joint's drive applies (N·m).
    limit: Vector<N>,
    faults: Vec<DriveFault>,
    /// What the drive faults do now, per joint.
    impaired: [Impairment; N],
    /// `n² J_m` per joint (kg·m²).
    inertia: Vector<N>,
}

impl<const N: usize> Drive<N> {
    /// The drive of a (validated) spec, at rest.
    pub fn new(spec: &DriveSpec) -> Self {
        Self::of(spec, Motors::Model(std::array::from_fn(|j| JointDrive::new(spec.motor(j)))))
    }

    /// The drive of a (validated) spec with `motors` as its motors and
    /// current loops (`[drive.fmu]`): the spec gives the rate and the
    /// rotors' reflected inertia.
    pub fn with_motors(spec: &DriveSpec, motors: Box<dyn MotorModel<N>>) -> Self {
        Self::of(spec, Motors::External(motors))
    }

    fn of(spec: &DriveSpec, motors: Motors<N>) -> Self {
        Drive {
            motors,
            step: spec.step_ns(),
            limit: Vector::repeat(f64::INFINITY),
            faults: Vec::new(),
            impaired: [Impairment::NONE; N],
            inertia: Vector::from_fn(|j, _| {
                let m = spec.motor(j);
                m.gear * m.gear * m.rotor_inertia
            }),
        }
    }

    /// Limits the torque each joint's drive applies to ±`limit` (N·m): the
    /// torque limit acts on the applied torque, as it does without a drive.
    pub fn with_torque_limit(mut self, limit: Vector<N>) -> Self {
        self.limit = limit;
        self
    }

    /// Adds the drive faults of the scenario.
    pub fn with_faults(mut self, faults: Vec<DriveFault>) -> Self {
        self.faults = faults;
        self
    }

    /// The drive's own step (ns).
    pub fn step_ns(&self) -> bus::Time {
        self.step
    }

    /// The next instant after `t` (ns) at which the drive steps: its own
    /// grid, or a drive fault's start or end.
    pub fn next_step(&self, t: bus::Time) -> bus::Time {
        let grid = (t.div_euclid(self.step) + 1) * self.step;
        self.faults.iter().flat_map(|f| [Some(f.start), f.end]).flatten().filter(|&e| e > t).fold(grid, bus::Time::min)
    }

    /// Sets what the drive faults active at `t` (ns) do, for the step from `t`.
    pub fn enter(&mut self, t: bus::Time) {
        for (j, w) in self.impaired.iter_mut().enumerate() {
            *w = Impairment::NONE;
            for f in self.faults.iter().filter(|f| f.joint.is_none_or(|k| k == j)) {
                let b = f.profile(t);
                w.bias += b * f.current_bias;
                w.torque *= 1.0 - b * f.open_phase;
                w.bus *= 1.0 - b * f.bus_sag;
            }
        }
        match &mut self.motors {
            Motors::Model(joints) => {
                for (d, w) in joints.iter_mut().zip(&self.impaired) {
                    d.impaired = *w;
                }
            }
            Motors::External(m) => m.enter(&self.impaired),
        }
    }

    /// Advances from `t` by `dt` (ns) under torque command `tau` at joint
    /// velocities `qd`; an external model's failure is its error.
    pub fn advance(&mut self, t: bus::Time, dt: bus::Time, tau: &Vector<N>, qd: &Vector<N>) -> Result<(), String> {
        match &mut self.motors {
            Motors::Model(joints) => {
                for (j, d) in joints.iter_mut().enumerate() {
                    d.advance(bus::secs(dt), tau[j], qd[j]);
                }
                Ok(())
            }
            Motors::External(m) => m.step(t, dt, tau, qd),
        }
    }

    /// The joint torques applied now, within the torque limit (N·m).
    pub fn torque(&self) -> Vector<N> {
        let torque = match &self.motors {
            Motors::Model(joints) => Vector::from_fn(|j, _| joints[j].torque()),
            Motors::External(m) => m.torque().zip_map(&Vector::from_fn(|j, _| self.impaired[j].torque), |tau, k| tau * k),
        };
        Vector::from_fn(|j, _| torque[j].clamp(-self.limit[j], self.limit[j]))
    }

    /// The winding currents (A).
    pub fn current(&self) -> Vector<N> {
        match &self.motors {
            Motors::Model(joints) => Vector::from_fn(|j, _| joints[j].current()),
            Motors::External(m) => m.current(),
        }
    }

    /// The voltages applied (V).
    pub fn voltage(&self) -> Vector<N> {
        match &self.motors {
            Motors::Model(joints) => Vector::from_fn(|j, _| joints[j].voltage()),
            Motors::External(m) => m.voltage(),
        }
    }

    /// `n² J_m` of each joint (kg·m²).
    pub fn reflected_inertia(&self) -> Vector<N> {
        self.inertia
    }
}

/// A model with each joint's reflected rotor inertia on the diagonal of `M`.
pub struct Rotor<const N: usize> {
    /// The rigid body.
    pub inner: Box<dyn crate::Dynamics<N>>,
    /// `n² J_m` per joint (kg·m²).
    pub inertia: Vector<N>,
}

impl<const N: usize> crate::Dynamics<N> for Rotor<N> {
    fn mass_matrix(&self, q: &Vector<N>) -> Matrix<N> {
        self.inner.mass_matrix(q) + Matrix::from_diagonal(&self.inertia)
    }
    fn coriolis(&self, q: &Vector<N>, qd: &Vector<N>) -> Vector<N> {
        self.inner.coriolis(q, qd)
    }
    fn gravity(&self, q: &Vector<N>) -> Vector<N> {
        self.inner.gravity(q)
    }
    fn terms(&self, q: &Vector<N>, qd: &Vector<N>) -> crate::Terms<N> {
        let mut t = self.inner.terms(q, qd);
        t.m += Matrix::from_diagonal(&self.inertia);
        t
    }
    /// A constant diagonal keeps the inner model's zero pattern.
    fn solve_mass(&self, m: &Matrix<N>, b: &Vector<N>) -> Option<Vector<N>> {
        self.inner.solve_mass(m, b)
    }
    fn coriolis_matrix(&self, q: &Vector<N>, qd: &Vector<N>) -> Matrix<N> {
        self.inner.coriolis_matrix(q, qd)
    }
}
