//! Reference trajectories `(q_d, q̇_d, q̈_d)(t)`: sinusoids, the exponential
//! reference of docs/papers/004.md, docs/papers/000.md's Cartesian path
//! through the robot's inverse kinematics (elbow3's closed form, any other
//! chain's tip by `crate::cartesian`), polynomials and set-points.

use serde::{Deserialize, Serialize};

use plant::Vector;
use plant::config::{ModelName, RobotSpec};
use plant::models::elbow3::{Elbow3, ElbowBranch};
use plant::tip::TipKinematics;

use crate::cartesian::{ChainPath, Helix};
use crate::gains::PerJoint;
use plant::FieldError;

/// A reference sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RefPoint<const N: usize> {
    /// Position (rad).
    pub q: Vector<N>,
    /// Velocity (rad/s).
    pub qd: Vector<N>,
    /// Acceleration (rad/s²).
    pub qdd: Vector<N>,
}

impl<const N: usize> RefPoint<N> {
    /// NaN everywhere: a Cartesian path out of the robot's reach.
    pub fn undefined() -> Self {
        RefPoint { q: Vector::repeat(f64::NAN), qd: Vector::repeat(f64::NAN), qdd: Vector::repeat(f64::NAN) }
    }
}

/// `[reference]` of a scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ReferenceSpec {
    /// `q_d = offset + amplitude · sin(omega·t + phase)` per joint.
    Sine {
        /// Offset (rad).
        #[serde(default = "zero")]
        offset: PerJoint,
        /// Amplitude (rad).
        amplitude: PerJoint,
        /// Angular frequency (rad/s).
        omega: PerJoint,
        /// Phase (rad).
        #[serde(default = "zero")]
        phase: PerJoint,
    },
    /// `q_d = offset + Σ_k coef_k · exp(−rate_k · t)` per joint (docs/papers/004.md §3.1:
    /// offsets [1.25, 1.25, 1.0], rates [1, 4]).
    Exponential {
        /// Offset (rad).
        offset: PerJoint,
        /// Decay rates (1/s).
        rates: Vec<f64>,
        /// One coefficient list per rate, each per joint (rad).
        coef: Vec<PerJoint>,
    },
    /// docs/papers/000.md Eq. 44: `X = x0 + vx t, Y = y0 + ay sin(ω t), Z = z0 + az cos(ω t)`
    /// for the robot's tip (elbow3's end effector, the end of a DH table,
    /// a URDF's `tip_link`) in the base frame, mapped through the robot's
    /// inverse kinematics: elbow3's closed form on the branch `elbow`, any
    /// other robot's by Newton from `seed` (controller/src/cartesian.rs).
    CartesianHelix {
        /// X at t = 0 (m).
        #[serde(default = "x0")]
        x0: f64,
        /// X velocity (m/s).
        #[serde(default = "vx")]
        vx: f64,
        /// Y centre (m).
        #[serde(default = "y0")]
        y0: f64,
        /// Y amplitude (m).
        #[serde(default = "a02")]
        ay: f64,
        /// Z centre (m).
        #[serde(default = "z0")]
        z0: f64,
        /// Z amplitude (m).
        #[serde(default = "a02")]
        az: f64,
        /// Angular frequency (rad/s).
        #[serde(default = "w05")]
        omega: f64,
        /// elbow3's inverse-kinematics branch: `"up"` (q3 = −acos D, the default) or
        /// `"down"` (q3 = +acos D), docs/papers/000.md §2.4.
        #[serde(default)]
        elbow: ElbowBranch,
        /// Other robots: the configuration (rad) the inverse kinematics
        /// starts from at t = 0, which picks the branch kept along the path;
        /// default `initial.q` when given, else zero.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        seed: Option<PerJoint>,
    },
    /// `q_d = Σ_i c_i t^i` per joint, `coef[i]` per joint.
    Polynomial {
        /// Coefficients of t⁰, t¹, … (each per joint).
        coef: Vec<PerJoint>,
    },
    /// A constant set-point.
    Constant {
        /// Position (rad).
        q: PerJoint,
    },
}

fn zero() -> PerJoint {
    PerJoint::All(0.0)
}
fn x0() -> f64 {
    0.85
}
fn vx() -> f64 {
    -0.01
}
fn y0() -> f64 {
    0.2
}
fn z0() -> f64 {
    0.7
}
fn a02() -> f64 {
    0.2
}
fn w05() -> f64 {
    0.5
}

impl ReferenceSpec {
    /// docs/papers/004.md §3.1's exponential reference.
    pub fn spec004() -> Self {
        ReferenceSpec::Exponential {
            offset: [1.25, 1.25, 1.0].into(),
            rates: vec![1.0, 4.0],
            coef: vec![[-1.4, 1.0, -1.4].into(), [0.35, -0.25, 0.35].into()],
        }
    }

    /// docs/papers/000.md's Cartesian path.
    pub fn spec000() -> Self {
        ReferenceSpec::CartesianHelix {
            x0: x0(),
            vx: vx(),
            y0: y0(),
            ay: a02(),
            z0: z0(),
            az: a02(),
            omega: w05(),
            elbow: ElbowBranch::Up,
            seed: None,
        }
    }

    /// Checks lengths against `dof` (and that a Cartesian path has at least 3 joints).
    pub fn validate(&self, dof: usize) -> Result<(), FieldError> {
        let any = |_| true;
        match self {
            ReferenceSpec::Sine { offset, amplitude, omega, phase } => {
                offset.check("reference.offset", dof, any, "")?;
                amplitude.check("reference.amplitude", dof, any, "")?;
                omega.check("reference.omega", dof, any, "")?;
                phase.check("reference.phase", dof, any, "")?;
            }
            ReferenceSpec::Exponential { offset, rates, coef } => {
                offset.check("reference.offset", dof, any, "")?;
                if rates.len() != coef.len() || rates.len() > 4 {
                    return Err(FieldError::new("reference.coef", "needs one coefficient list per rate (at most 4)"));
                }
                for c in coef {
                    c.check("reference.coef", dof, any, "")?;
                }
            }
            ReferenceSpec::CartesianHelix { x0, vx, y0, ay, z0, az, omega, seed, .. } => {
                if dof < 3 {
                    return Err(FieldError::new(
                        "reference.kind",
                        format!("cartesian_helix positions the tip in 3-D: it needs 3 or more joints, the robot has {dof}"),
                    ));
                }
                for (name, v) in [("x0", x0), ("vx", vx), ("y0", y0), ("ay", ay), ("z0", z0), ("az", az), ("omega", omega)] {
                    if !v.is_finite() {
                        return Err(FieldError::new(format!("reference.{name}"), format!("must be finite, got {v}")));
                    }
                }
                if let Some(seed) = seed {
                    seed.check("reference.seed", dof, f64::is_finite, "finite")?;
                }
            }
            ReferenceSpec::Polynomial { coef } => {
                if coef.is_empty() || coef.len() > 8 {
                    return Err(FieldError::new("reference.coef", "needs 1 to 8 coefficient lists"));
                }
                for c in coef {
                    c.check("reference.coef", dof, any, "")?;
                }
            }
            ReferenceSpec::Constant { q } => q.check("reference.q", dof, any, "")?,
        }
        Ok(())
    }
}

/// A reference evaluator with fixed-size storage.
#[derive(Clone, Debug)]
pub enum Reference<const N: usize> {
    /// Sinusoid `offset + amplitude ∘ sin(omega t + phase)`.
    #[allow(missing_docs)]
    Sine { offset: Vector<N>, amplitude: Vector<N>, omega: Vector<N>, phase: Vector<N> },
    /// `offset + Σ_i coef_i exp(−rates_i t)` over the first `n` terms.
    #[allow(missing_docs)]
    Exponential { offset: Vector<N>, rates: [f64; 4], coef: [Vector<N>; 4], n: usize },
    /// The helix through elbow3's closed-form inverse kinematics.
    #[allow(missing_docs)]
    Cartesian { arm: Elbow3, helix: Helix, elbow: ElbowBranch },
    /// The helix through any chain's inverse kinematics.
    CartesianChain(Box<ChainPath<N>>),
    /// `Σ_i coef_i tⁱ` over the first `n` coefficients.
    #[allow(missing_docs)]
    Polynomial { coef: [Vector<N>; 8], n: usize },
    /// Set-point.
    Constant {
        /// The joint positions held.
        q: Vector<N>,
    },
}

impl<const N: usize> Reference<N> {
    /// The reference of a run: `spec` on `robot`, a Cartesian path's
    /// inverse kinematics started from the scenario's `initial.q` when it
    /// gives one (a non-finite value is an error on `initial.q`).
    pub fn of_run(spec: &ReferenceSpec, robot: &RobotSpec, initial_q: Option<&PerJoint>) -> Result<Self, FieldError> {
        let q0 = initial_q.filter(|q| !q.is_empty());
        if let Some(q) = q0 {
            q.check("initial.q", N, f64::is_finite, "finite")?;
        }
        Reference::new(spec, robot, q0.map(|q| q.vec::<N>()))
    }

    /// Builds the evaluator for `robot`, whose kinematics a Cartesian path
    /// follows; `seed` is the configuration its inverse kinematics starts
    /// from when the spec gives none (`initial.q`). A Cartesian path whose
    /// start is out of reach or singular is an error on `reference`.
    pub fn new(spec: &ReferenceSpec, robot: &RobotSpec, seed: Option<Vector<N>>) -> Result<Self, FieldError> {
        Ok(match spec {
            ReferenceSpec::Sine { offset, amplitude, omega, phase } => {
                Reference::Sine { offset: offset.vec(), amplitude: amplitude.vec(), omega: omega.vec(), phase: phase.vec() }
            }
            ReferenceSpec::Exponential { offset, rates, coef } => {
                let mut r = [0.0; 4];
                let mut c = [Vector::<N>::zeros(); 4];
                for (i, (rate, co)) in rates.iter().zip(coef).enumerate() {
                    r[i] = *rate;
                    c[i] = co.vec();
                }
                Reference::Exponential { offset: offset.vec(), rates: r, coef: c, n: rates.len() }
            }
            ReferenceSpec::CartesianHelix { x0, vx, y0, ay, z0, az, omega, elbow, seed: own } => {
                let helix = Helix { x0: *x0, vx: *vx, y0: *y0, ay: *ay, z0: *z0, az: *az, omega: *omega };
                if robot.model == ModelName::Elbow3 {
                    Reference::Cartesian { arm: Elbow3 { p: robot.elbow3.clone().unwrap_or_default() }, helix, elbow: *elbow }
                } else {
                    let tip = TipKinematics::<N>::of_robot(robot).map_err(|e| FieldError::new("robot", e.to_string()))?;
                    let seed = own.as_ref().map(PerJoint::vec).or(seed).unwrap_or_else(Vector::zeros);
                    let path = ChainPath::new(tip, helix, &seed).map_err(|e| FieldError::new("reference", e.to_string()))?;
                    Reference::CartesianChain(Box::new(path))
                }
            }
            ReferenceSpec::Polynomial { coef } => {
                let mut c = [Vector::<N>::zeros(); 8];
                for (i, co) in coef.iter().enumerate() {
                    c[i] = co.vec();
                }
                Reference::Polynomial { coef: c, n: coef.len() }
            }
            ReferenceSpec::Constant { q } => Reference::Constant { q: q.vec() },
        })
    }

    /// The reference at time `t` (s).
    pub fn at(&self, t: f64) -> RefPoint<N> {
        match self {
            Reference::Sine { offset, amplitude, omega, phase } => {
                let th = omega * t + phase;
                let s = th.map(f64::sin);
                let c = th.map(f64::cos);
                RefPoint {
                    q: offset + amplitude.component_mul(&s),
                    qd: amplitude.component_mul(omega).component_mul(&c),
                    qdd: -amplitude.component_mul(omega).component_mul(omega).component_mul(&s),
                }
            }
            Reference::Exponential { offset, rates, coef, n } => {
                let mut p = RefPoint { q: *offset, qd: Vector::zeros(), qdd: Vector::zeros() };
                for k in 0..*n {
                    let e = (-rates[k] * t).exp();
                    p.q += coef[k] * e;
                    p.qd -= coef[k] * (rates[k] * e);
                    p.qdd += coef[k] * (rates[k] * rates[k] * e);
                }
                p
            }
            Reference::Cartesian { arm, helix, elbow } => {
                let (x, xd, xdd) = helix.at(t);
                match arm.joint_path_branch(&x, &xd, &xdd, *elbow) {
                    Some((q, qd, qdd)) => RefPoint {
                        q: Vector::<N>::from_fn(|i, _| q[i]),
                        qd: Vector::<N>::from_fn(|i, _| qd[i]),
                        qdd: Vector::<N>::from_fn(|i, _| qdd[i]),
                    },
                    None => RefPoint::undefined(),
                }
            }
            Reference::CartesianChain(path) => match path.at(t) {
                Some((q, qd, qdd)) => RefPoint { q, qd, qdd },
                None => RefPoint::undefined(),
            },
            Reference::Polynomial { coef, n } => {
                let mut p = RefPoint { q: Vector::zeros(), qd: Vector::zeros(), qdd: Vector::zeros() };
                let mut tp = 1.0; // t^i
                for i in 0..*n {
                    p.q += coef[i] * tp;
                    if i >= 1 {
                        p.qd += coef[i] * (i as f64 * t.powi(i as i32 - 1));
                    }
                    if i >= 2 {
                        p.qdd += coef[i] * ((i * (i - 1)) as f64 * t.powi(i as i32 - 2));
                    }
                    tp *= t;
                }
                p
            }
            Reference::Constant { q } => RefPoint { q: *q, qd: Vector::zeros(), qdd: Vector::zeros() },
        }
    }
}

impl<const N: usize> Reference<N> {
    /// The first time on the grid `0, step, 2·step, … ≤ end` (s) at which a
    /// Cartesian path is out of the robot's reach, with the point `x_d`
    /// there; `None` for a joint-space reference or a path in reach.
    pub fn leaves_workspace(&self, step: f64, end: f64) -> Option<(f64, plant::Vec3)> {
        let n = (end / step).floor() as usize;
        let times = (0..=n).map(|k| k as f64 * step);
        match self {
            Reference::Cartesian { arm, helix, elbow } => times
                .map(|t| (t, helix.at(t)))
                .find(|(_, (x, xd, xdd))| arm.joint_path_branch(x, xd, xdd, *elbow).is_none())
                .map(|(t, (x, _, _))| (t, x)),
            Reference::CartesianChain(path) => path.leaves(times),
            _ => None,
        }
    }
}
