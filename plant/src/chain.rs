//! The generic serial chain: any revolute robot from its DH table.
//!
//! Kinematics are computed in the base frame. `G(q)` and `C(q,q̇)q̇` come from
//! the recursive Newton–Euler algorithm, `M(q)` from the composite-rigid-body
//! algorithm. Joints may be locked at a fixed angle (a PUMA560 with its wrist
//! locked is a 6-link chain with 3 active joints).

use serde::{Deserialize, Serialize};

use crate::{Dynamics, Mat3, Matrix, Terms, Vec3, Vector};

/// Largest number of links (active or locked) in a chain: the 12 joints of
/// `bus::MAX_DOF` and 4 locked ones.
pub const MAX_LINKS: usize = 16;

/// Denavit–Hartenberg convention of a table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "lowercase")]
pub enum Convention {
    /// Standard DH: `A_i = Rz(θ_i) Tz(d_i) Tx(a_i) Rx(α_i)`; link `i`'s frame
    /// sits at its distal joint.
    #[default]
    Standard,
    /// Modified (Craig) DH: `A_i = Rx(α_{i−1}) Tx(a_{i−1}) Rz(θ_i) Tz(d_i)`;
    /// the row of link `i` holds `a_{i−1}`, `α_{i−1}`.
    Modified,
}

/// One row of a DH table with the link's inertial parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct LinkSpec {
    /// Link length `a` (m).
    #[serde(default)]
    pub a: f64,
    /// Link twist `α` (rad).
    #[serde(default)]
    pub alpha: f64,
    /// Link offset `d` (m).
    #[serde(default)]
    pub d: f64,
    /// Joint angle offset: `θ = q + offset` (rad).
    #[serde(default)]
    pub offset: f64,
    /// Mass (kg).
    #[serde(default)]
    pub mass: f64,
    /// Centre of mass in the link frame (m).
    #[serde(default, deserialize_with = "exactly")]
    pub com: [f64; 3],
    /// Inertia about the centre of mass in the link frame:
    /// `[Ixx, Iyy, Izz, Ixy, Iyz, Ixz]` (kg·m²).
    #[serde(default, deserialize_with = "exactly")]
    pub inertia: [f64; 6],
    /// Reflected rotor inertia added to the diagonal of `M` (kg·m²).
    #[serde(default)]
    pub armature: f64,
    /// Lock the joint at this angle `q` (rad); it then has no state.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub locked: Option<f64>,
}

impl LinkSpec {
    /// A link with kinematic parameters only.
    pub fn dh(a: f64, alpha: f64, d: f64, offset: f64) -> Self {
        LinkSpec { a, alpha, d, offset, mass: 0.0, com: [0.0; 3], inertia: [0.0; 6], armature: 0.0, locked: None }
    }
    /// Sets the mass, centre of mass and diagonal inertia.
    pub fn body(mut self, mass: f64, com: [f64; 3], diag: [f64; 3]) -> Self {
        self.mass = mass;
        self.com = com;
        self.inertia = [diag[0], diag[1], diag[2], 0.0, 0.0, 0.0];
        self
    }
    /// Sets the armature inertia.
    pub fn armature(mut self, ia: f64) -> Self {
        self.armature = ia;
        self
    }
    /// Locks the joint at `q`.
    pub fn locked_at(mut self, q: f64) -> Self {
        self.locked = Some(q);
        self
    }
}

/// A DH table, the gravity vector and the links.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct ChainSpec {
    /// DH convention of the table.
    #[serde(default)]
    pub convention: Convention,
    /// Gravity acceleration in the base frame (m/s²).
    #[serde(default = "default_gravity", deserialize_with = "exactly")]
    pub gravity: [f64; 3],
    /// The links from the base outwards.
    pub link: Vec<LinkSpec>,
}

/// A fixed-length array that rejects a list of any other length (serde's
/// arrays stop reading after `N` values and drop the rest).
fn exactly<'de, D: serde::Deserializer<'de>, const N: usize>(d: D) -> Result<[f64; N], D::Error> {
    let v = Vec::<f64>::deserialize(d)?;
    let n = v.len();
    v.try_into().map_err(|_| serde::de::Error::custom(format!("expected {N} values, got {n}")))
}

fn default_gravity() -> [f64; 3] {
    [0.0, 0.0, -9.81]
}

impl ChainSpec {
    /// Number of active (not locked) joints.
    pub fn dof(&self) -> usize {
        self.link.iter().filter(|l| l.locked.is_none()).count()
    }

    /// Physical validity of a user's table: per link mass ≥ 0, armature ≥ 0,
    /// an inertia tensor that is positive semi-definite and satisfies the
    /// triangle inequality (as for a URDF `<inertial>`). The built-in
    /// models' tables are not checked (exo3's spec gives each link one
    /// moment only).
    pub fn check_physical(&self) -> Result<(), ChainError> {
        for (i, l) in self.link.iter().enumerate() {
            let bad = |key, what| Err(ChainError::Bad { link: i + 1, key, what });
            if !(l.mass.is_finite() && l.mass >= 0.0) {
                return bad("mass", format!("mass {} must be ≥ 0", l.mass));
            }
            if !l.inertia.iter().all(|v| v.is_finite()) {
                return bad("inertia", "non-finite entry".into());
            }
            let [xx, yy, zz, xy, yz, xz] = l.inertia;
            if let Err(what) = crate::urdf::inertia::physical_tensor(&Mat3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)) {
                return bad("inertia", format!("[Ixx, Iyy, Izz, Ixy, Iyz, Ixz] = {:?}: {what}", l.inertia));
            }
        }
        Ok(())
    }

    /// The same chain with every link mass and inertia tensor scaled by `k`
    /// (armature unchanged): `M_links`, `C` and `G` scale by `k`.
    pub fn scale_links(&self, k: f64) -> ChainSpec {
        let mut c = self.clone();
        for l in &mut c.link {
            l.mass *= k;
            for v in &mut l.inertia {
                *v *= k;
            }
        }
        c
    }
}

/// Why a chain could not be built.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ChainError {
    /// More links than [`MAX_LINKS`].
    #[error("a chain has at most {MAX_LINKS} links, this one has {0}")]
    TooManyLinks(usize),
    /// Active joint count differs from the model's `N`.
    #[error("the chain has {found} active joints, {expected} expected")]
    Dof {
        /// The model's joint count.
        expected: usize,
        /// The chain's active joints.
        found: usize,
    },
    /// A negative mass, a non-physical inertia or a non-finite parameter.
    #[error("link {link}: {what}")]
    Bad {
        /// Link index (1-based).
        link: usize,
        /// The key of `[[robot.chain.link]]` at fault (`mass`, `inertia`, …).
        key: &'static str,
        /// What is wrong.
        what: String,
    },
}

#[derive(Clone, Copy, Debug)]
struct Link {
    a: f64,
    ca: f64,
    sa: f64,
    d: f64,
    offset: f64,
    mass: f64,
    com: Vec3,
    inertia: Mat3,
    locked: Option<f64>,
}

/// A revolute serial chain with `N` active joints.
#[derive(Clone, Debug)]
pub struct SerialChain<const N: usize> {
    convention: Convention,
    gravity: Vec3,
    links: [Link; MAX_LINKS],
    n_links: usize,
    /// Link index of active joint `j`.
    active: [usize; N],
    armature: [f64; N],
}

/// Base-frame kinematics of every link at one configuration.
#[derive(Clone, Copy)]
struct Frames {
    /// Joint axis of link `i` (unit vector, base frame).
    axis: [Vec3; MAX_LINKS],
    /// A point on that axis.
    pivot: [Vec3; MAX_LINKS],
    /// Centre of mass of link `i`.
    com: [Vec3; MAX_LINKS],
    /// Inertia of link `i` about its centre of mass, base frame.
    inertia: [Mat3; MAX_LINKS],
    /// Origin of the last link's frame (the flange).
    flange: Vec3,
}

impl<const N: usize> SerialChain<N> {
    /// Builds the chain; the table must have exactly `N` active joints.
    pub fn new(spec: &ChainSpec) -> Result<Self, ChainError> {
        let n_links = spec.link.len();
        if n_links > MAX_LINKS {
            return Err(ChainError::TooManyLinks(n_links));
        }
        let found = spec.dof();
        if found != N {
            return Err(ChainError::Dof { expected: N, found });
        }
        let blank =
            Link { a: 0.0, ca: 1.0, sa: 0.0, d: 0.0, offset: 0.0, mass: 0.0, com: Vec3::zeros(), inertia: Mat3::zeros(), locked: None };
        let mut links = [blank; MAX_LINKS];
        let mut active = [0usize; N];
        let mut armature = [0.0; N];
        let mut j = 0;
        for (i, l) in spec.link.iter().enumerate() {
            let finite =
                [l.a, l.alpha, l.d, l.offset, l.mass, l.armature].iter().chain(l.com.iter()).chain(l.inertia.iter()).all(|v| v.is_finite());
            if !finite {
                return Err(ChainError::Bad { link: i + 1, key: "", what: "non-finite parameter".into() });
            }
            if l.mass < 0.0 {
                return Err(ChainError::Bad { link: i + 1, key: "mass", what: format!("mass {} is negative", l.mass) });
            }
            if l.armature < 0.0 {
                return Err(ChainError::Bad { link: i + 1, key: "armature", what: format!("armature {} is negative", l.armature) });
            }
            let [xx, yy, zz, xy, yz, xz] = l.inertia;
            links[i] = Link {
                a: l.a,
                ca: l.alpha.cos(),
                sa: l.alpha.sin(),
                d: l.d,
                offset: l.offset,
                mass: l.mass,
                com: Vec3::from(l.com),
                inertia: Mat3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz),
                locked: l.locked,
            };
            if l.locked.is_none() {
                active[j] = i;
                armature[j] = l.armature;
                j += 1;
            }
        }
        Ok(SerialChain { convention: spec.convention, gravity: Vec3::from(spec.gravity), links, n_links, active, armature })
    }

    fn frames(&self, q: &Vector<N>) -> Frames {
        let mut f = Frames {
            axis: [Vec3::zeros(); MAX_LINKS],
            pivot: [Vec3::zeros(); MAX_LINKS],
            com: [Vec3::zeros(); MAX_LINKS],
            inertia: [Mat3::zeros(); MAX_LINKS],
            flange: Vec3::zeros(),
        };
        let mut rot = Mat3::identity();
        let mut org = Vec3::zeros();
        let mut j = 0;
        for i in 0..self.n_links {
            let l = &self.links[i];
            let qi = match l.locked {
                Some(v) => v,
                None => {
                    j += 1;
                    q[j - 1]
                }
            };
            let (st, ct) = (qi + l.offset).sin_cos();
            let rz = Mat3::new(ct, -st, 0.0, st, ct, 0.0, 0.0, 0.0, 1.0);
            let rx = Mat3::new(1.0, 0.0, 0.0, 0.0, l.ca, -l.sa, 0.0, l.sa, l.ca);
            match self.convention {
                Convention::Standard => {
                    f.axis[i] = rot.column(2).into_owned();
                    f.pivot[i] = org;
                    let r_z = rot * rz;
                    org += r_z * Vec3::new(l.a, 0.0, l.d);
                    rot = r_z * rx;
                }
                Convention::Modified => {
                    let r_x = rot * rx;
                    org += rot * Vec3::new(l.a, 0.0, 0.0);
                    rot = r_x * rz;
                    org += rot * Vec3::new(0.0, 0.0, l.d);
                    f.axis[i] = rot.column(2).into_owned();
                    f.pivot[i] = org;
                }
            }
            f.com[i] = org + rot * l.com;
            f.inertia[i] = rot * l.inertia * rot.transpose();
        }
        f.flange = org;
        f
    }

    fn joint_rates(&self, v: &Vector<N>) -> [f64; MAX_LINKS] {
        let mut out = [0.0; MAX_LINKS];
        for (j, &i) in self.active.iter().enumerate() {
            out[i] = v[j];
        }
        out
    }

    /// Recursive Newton–Euler: the joint torques for `(q̇, q̈)` with the base
    /// accelerating at `-g_scale·gravity` (armature excluded).
    fn rnea(&self, f: &Frames, qd: &Vector<N>, qdd: &Vector<N>, g_scale: f64) -> Vector<N> {
        let qd = self.joint_rates(qd);
        let qdd = self.joint_rates(qdd);
        let mut force = [Vec3::zeros(); MAX_LINKS];
        let mut moment = [Vec3::zeros(); MAX_LINKS]; // about the link's centre of mass
        let mut w = Vec3::zeros();
        let mut wd = Vec3::zeros();
        let mut acc = -self.gravity * g_scale; // acceleration of the previous pivot
        let mut prev_pivot = Vec3::zeros();
        for i in 0..self.n_links {
            let z = f.axis[i];
            let p = f.pivot[i];
            let dp = p - prev_pivot;
            acc += wd.cross(&dp) + w.cross(&w.cross(&dp));
            let w_prev = w;
            w = w_prev + z * qd[i];
            wd += z * qdd[i] + w_prev.cross(&z) * qd[i];
            let rc = f.com[i] - p;
            let ac = acc + wd.cross(&rc) + w.cross(&w.cross(&rc));
            let l = &self.links[i];
            force[i] = ac * l.mass;
            moment[i] = f.inertia[i] * wd + w.cross(&(f.inertia[i] * w));
            prev_pivot = p;
        }
        let mut tau = [0.0; MAX_LINKS];
        let mut f_out = Vec3::zeros(); // force exerted by link i on link i+1
        let mut n_out = Vec3::zeros(); // moment about pivot i+1
        let mut p_next = Vec3::zeros();
        for i in (0..self.n_links).rev() {
            let p = f.pivot[i];
            let f_i = force[i] + f_out;
            let mut n_i = moment[i] + (f.com[i] - p).cross(&force[i]) + n_out;
            if i + 1 < self.n_links {
                n_i += (p_next - p).cross(&f_out);
            }
            tau[i] = f.axis[i].dot(&n_i);
            f_out = f_i;
            n_out = n_i;
            p_next = p;
        }
        Vector::<N>::from_fn(|j, _| tau[self.active[j]])
    }

    /// Composite-rigid-body inertia matrix (armature included).
    fn crba(&self, f: &Frames) -> Matrix<N> {
        let mut m = Matrix::<N>::zeros();
        // Composite of links k.. : mass, first moment, inertia about the base origin.
        let mut mass = 0.0;
        let mut first = Vec3::zeros();
        let mut io = Mat3::zeros();
        let mut col = N;
        for k in (0..self.n_links).rev() {
            let l = &self.links[k];
            let c = f.com[k];
            mass += l.mass;
            first += c * l.mass;
            io += f.inertia[k] + (Mat3::identity() * c.norm_squared() - c * c.transpose()) * l.mass;
            if l.locked.is_some() {
                continue;
            }
            col -= 1;
            let (cc, ic) = if mass > 0.0 {
                let cc = first / mass;
                (cc, io - (Mat3::identity() * cc.norm_squared() - cc * cc.transpose()) * mass)
            } else {
                (Vec3::zeros(), io)
            };
            let a = f.axis[k];
            let force = a.cross(&(cc - f.pivot[k])) * mass;
            let moment = ic * a;
            for row in 0..=col {
                let i = self.active[row];
                let v = f.axis[i].dot(&(moment + (cc - f.pivot[i]).cross(&force)));
                m[(row, col)] = v;
                m[(col, row)] = v;
            }
            m[(col, col)] += self.armature[col];
        }
        m
    }

    /// Potential energy `−Σ m_i gᵀ c_i(q)` (J), zero at the base origin.
    pub fn potential(&self, q: &Vector<N>) -> f64 {
        let f = self.frames(q);
        (0..self.n_links).map(|i| -self.links[i].mass * self.gravity.dot(&f.com[i])).sum()
    }

    /// Base-frame position of the last link's frame origin (the flange).
    pub fn flange(&self, q: &Vector<N>) -> Vec3 {
        self.frames(q).flange
    }
}

impl<const N: usize> Dynamics<N> for SerialChain<N> {
    fn mass_matrix(&self, q: &Vector<N>) -> Matrix<N> {
        self.crba(&self.frames(q))
    }
    fn coriolis(&self, q: &Vector<N>, qd: &Vector<N>) -> Vector<N> {
        self.rnea(&self.frames(q), qd, &Vector::zeros(), 0.0)
    }
    fn gravity(&self, q: &Vector<N>) -> Vector<N> {
        self.rnea(&self.frames(q), &Vector::zeros(), &Vector::zeros(), 1.0)
    }
    fn terms(&self, q: &Vector<N>, qd: &Vector<N>) -> Terms<N> {
        let f = self.frames(q);
        Terms { m: self.crba(&f), cqd: self.rnea(&f, qd, &Vector::zeros(), 0.0), g: self.rnea(&f, &Vector::zeros(), &Vector::zeros(), 1.0) }
    }
}
