//! Selecting the serial chain of a URDF tree between a base and a tip link,
//! and lumping every link into the body of the moving joint that carries it.
//!
//! The chain's moving joints are the revolute, continuous and prismatic
//! joints on the path from `base_link` to `tip_link` that are not locked.
//! Every other link below the base is rigidly attached to one body through
//! fixed and locked joints and is merged into it (mass, centre of mass,
//! rotated and parallel-axis-shifted inertia), including links beyond the
//! tip and side branches. A moving joint off the path is refused when it
//! hangs off a moving body (its motion would couple with the chain: lock
//! it) and left out when it hangs off the base (it does not couple).
//!
//! Without `tip_link` the chain is the unique one from the base to the
//! single leaf: at each body, at most one moving joint may leave it (fixed
//! leaves such as UR's `tool0` are merged and do not count); otherwise the
//! error lists the tree's leaf links.
//!
//! The `<inertial>` of every link of a moving body is checked
//! ([`inertia::check`]); the base's links never move and are not.

use std::collections::{BTreeMap, HashMap};

use urdf_rs::{Joint, JointType, Robot};

use super::error::UrdfError;
use super::inertia::{self, BodyInertia};
use super::joint::{JointKind, JointLimits, type_name};
use super::transform::Transform;
use crate::Vec3;

/// One moving joint of the chain and the body it moves.
#[derive(Clone, Debug, PartialEq)]
pub struct ChainJoint {
    /// The joint's name.
    pub name: String,
    /// Revolute, continuous or prismatic.
    pub kind: JointKind,
    /// The URDF parent link.
    pub parent_link: String,
    /// The URDF child link (its frame is the joint frame).
    pub child_link: String,
    /// The joint frame at `q = 0` in the previous body's frame: the child
    /// link frame of the previous moving joint, or `base_link`'s frame.
    /// Fixed and locked joints in between are composed into it.
    pub placement: Transform,
    /// Unit axis in the joint frame (`<axis>`, normalised; default `x`).
    pub axis: Vec3,
    /// Position, velocity and effort limits.
    pub limits: JointLimits,
    /// `<dynamics damping>` (N·m·s/rad or N·s/m; 0 when absent, ≥ 0). Not
    /// part of the rigid-body model: the plant applies it as viscous
    /// friction ([`super::UrdfSpec::friction`]).
    pub damping: f64,
    /// `<dynamics friction>` (N·m or N; 0 when absent, ≥ 0): Coulomb
    /// friction, likewise.
    pub friction: f64,
    /// Mass properties of the body the joint moves (its child link and
    /// everything rigidly attached to it) in the child link frame.
    pub body: BodyInertia,
    /// The links of that body, the child link first.
    pub links: Vec<String>,
}

/// A serial chain read from a URDF.
#[derive(Clone, Debug, PartialEq)]
pub struct UrdfChain {
    /// `<robot name>`.
    pub robot: String,
    /// The base link: its frame is the chain's base frame.
    pub base_link: String,
    /// The tip link (given, or the child link of the last moving joint).
    pub tip_link: String,
    /// The moving joints from the base outwards.
    pub joints: Vec<ChainJoint>,
    /// The tip link's frame in the last moving joint's child link frame
    /// (fixed joints in between composed; the identity without `tip_link`).
    pub tip_placement: Transform,
    /// Links rigidly attached to the base (they never move).
    pub base_links: Vec<String>,
    /// Moving joints hanging off the base body, not on the chain: they do
    /// not couple with it and are left out.
    pub ignored_joints: Vec<String>,
    /// The locked joints that are part of the model, with their positions.
    pub locked: Vec<(String, f64)>,
}

impl UrdfChain {
    /// Number of moving joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The moving joints' names, base outwards.
    pub fn joint_names(&self) -> Vec<&str> {
        self.joints.iter().map(|j| j.name.as_str()).collect()
    }

    /// The moving joints' limits, base outwards.
    pub fn limits(&self) -> Vec<JointLimits> {
        self.joints.iter().map(|j| j.limits).collect()
    }

    /// Index of the moving joint `name`.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }
}

/// How a joint enters the model.
#[derive(Clone, Copy)]
enum Role {
    /// Fixed, or locked at a position: its child is part of its parent's body.
    Rigid(Transform),
    /// A one-DOF joint that moves.
    Moving(JointKind),
    /// Floating, planar or spherical.
    Unsupported,
}

struct Tree<'a> {
    robot: &'a Robot,
    link_index: HashMap<&'a str, usize>,
    parent_joint: Vec<Option<usize>>,
    child_joints: Vec<Vec<usize>>,
    parent_of: Vec<usize>,
    child_of: Vec<usize>,
}

impl<'a> Tree<'a> {
    fn new(robot: &'a Robot) -> Result<Self, UrdfError> {
        let mut link_index = HashMap::new();
        for (i, l) in robot.links.iter().enumerate() {
            if link_index.insert(l.name.as_str(), i).is_some() {
                return Err(UrdfError::DuplicateLink(l.name.clone()));
            }
        }
        let mut names = HashMap::new();
        let n = robot.links.len();
        let (mut parent_joint, mut child_joints) = (vec![None; n], vec![Vec::new(); n]);
        let (mut parent_of, mut child_of) = (Vec::new(), Vec::new());
        for (j, joint) in robot.joints.iter().enumerate() {
            if names.insert(joint.name.as_str(), j).is_some() {
                return Err(UrdfError::DuplicateJoint(joint.name.clone()));
            }
            let find = |role, link: &str| {
                link_index.get(link).copied().ok_or_else(|| UrdfError::MissingLink {
                    joint: joint.name.clone(),
                    role,
                    link: link.to_string(),
                })
            };
            let (p, c) = (find("parent", &joint.parent.link)?, find("child", &joint.child.link)?);
            if let Some(first) = parent_joint[c].replace(j) {
                return Err(UrdfError::TwoParents {
                    link: joint.child.link.clone(),
                    first: robot.joints[first].name.clone(),
                    second: joint.name.clone(),
                });
            }
            child_joints[p].push(j);
            parent_of.push(p);
            child_of.push(c);
        }
        Ok(Tree { robot, link_index, parent_joint, child_joints, parent_of, child_of })
    }

    fn link(&self, role: &'static str, name: &str) -> Result<usize, UrdfError> {
        self.link_index.get(name).copied().ok_or_else(|| UrdfError::UnknownLink { role, link: name.to_string() })
    }

    fn name(&self, link: usize) -> &'a str {
        &self.robot.links[link].name
    }

    fn joint(&self, j: usize) -> &'a Joint {
        &self.robot.joints[j]
    }

    /// The links below `base` (itself included), depth first in file
    /// order; a loop is an error.
    fn subtree(&self, base: usize) -> Result<Vec<usize>, UrdfError> {
        let mut seen = vec![false; self.robot.links.len()];
        let (mut out, mut stack) = (Vec::new(), vec![base]);
        while let Some(l) = stack.pop() {
            if std::mem::replace(&mut seen[l], true) {
                return Err(UrdfError::Cycle(self.name(l).to_string()));
            }
            out.push(l);
            stack.extend(self.child_joints[l].iter().rev().map(|&j| self.child_of[j]));
        }
        Ok(out)
    }
}

/// The tree with the locked joints: how each joint enters the model.
struct Selection<'a> {
    tree: Tree<'a>,
    lock_at: Vec<Option<f64>>,
}

/// Where each link below the base goes.
struct Bodies {
    /// 0 for the base body, `k + 1` for the body moved by moving joint `k`,
    /// `usize::MAX` for links left out.
    body_of: Vec<usize>,
    /// Each link's frame in its body's frame.
    frame: Vec<Transform>,
    /// Each moving joint's frame (at 0) in the previous body's frame.
    placement: Vec<Transform>,
    ignored: Vec<String>,
    used_locks: Vec<(String, f64)>,
}

impl<'a> Selection<'a> {
    fn new(robot: &'a Robot, locked: &BTreeMap<String, f64>) -> Result<Self, UrdfError> {
        let tree = Tree::new(robot)?;
        let mut lock_at = vec![None; robot.joints.len()];
        for (name, &q) in locked {
            let j = robot
                .joints
                .iter()
                .position(|j| j.name == *name)
                .ok_or_else(|| UrdfError::UnknownJoint { role: "locked", joint: name.clone() })?;
            let joint = &robot.joints[j];
            if joint.joint_type == JointType::Fixed {
                return Err(UrdfError::CannotLock { joint: name.clone(), kind: "fixed".into() });
            }
            if JointKind::of(&joint.joint_type).is_none() {
                return Err(unsupported(joint));
            }
            if !q.is_finite() {
                return Err(UrdfError::BadValue { what: format!("locked `{name}`"), value: q, expected: "finite" });
            }
            lock_at[j] = Some(q);
        }
        Ok(Selection { tree, lock_at })
    }

    fn name(&self, link: usize) -> String {
        self.tree.name(link).to_string()
    }

    /// The joint's unit axis.
    fn axis(&self, j: usize) -> Result<Vec3, UrdfError> {
        let joint = self.tree.joint(j);
        let a = Vec3::from(joint.axis.xyz.0);
        let bad = |problem| UrdfError::BadAxis { joint: joint.name.clone(), x: a.x, y: a.y, z: a.z, problem };
        if !a.iter().all(|v| v.is_finite()) {
            return Err(bad("not finite"));
        }
        let n = a.norm();
        if n < 1e-12 {
            return Err(bad("zero"));
        }
        Ok(a / n)
    }

    fn origin(&self, j: usize) -> Result<Transform, UrdfError> {
        let joint = self.tree.joint(j);
        let t = Transform::from_xyz_rpy(joint.origin.xyz.0, joint.origin.rpy.0);
        if !t.is_finite() {
            return Err(UrdfError::BadOrigin { joint: joint.name.clone() });
        }
        Ok(t)
    }

    fn role(&self, j: usize) -> Result<Role, UrdfError> {
        let joint = self.tree.joint(j);
        Ok(match (JointKind::of(&joint.joint_type), self.lock_at[j]) {
            _ if joint.joint_type == JointType::Fixed => Role::Rigid(Transform::identity()),
            (Some(kind), Some(q)) => Role::Rigid(kind.motion(&self.axis(j)?, q)),
            (Some(kind), None) => Role::Moving(kind),
            (None, _) => Role::Unsupported,
        })
    }

    /// The kind of a joint the chain is to move: not a mimic, not
    /// floating, planar or spherical.
    fn usable(&self, j: usize) -> Result<JointKind, UrdfError> {
        let joint = self.tree.joint(j);
        match (self.role(j)?, &joint.mimic) {
            (Role::Moving(_), Some(m)) => Err(UrdfError::Mimic { joint: joint.name.clone(), of: m.joint.clone() }),
            (Role::Moving(kind), None) => Ok(kind),
            _ => Err(unsupported(joint)),
        }
    }

    /// `base_link`, or the tree's only root.
    fn base(&self, base_link: Option<&str>) -> Result<usize, UrdfError> {
        if let Some(name) = base_link {
            return self.tree.link("base_link", name);
        }
        let links = &self.tree.robot.links;
        let roots: Vec<usize> = (0..links.len()).filter(|&l| self.tree.parent_joint[l].is_none()).collect();
        match roots.as_slice() {
            [one] => Ok(*one),
            [] => Err(UrdfError::Cycle(links.first().map(|l| l.name.clone()).unwrap_or_default())),
            many => Err(UrdfError::SeveralRoots(many.iter().map(|&l| self.name(l)).collect())),
        }
    }

    /// The moving joints from `base` up to the link `tip`, base outwards.
    fn path_to(&self, base: usize, tip: &str) -> Result<(usize, Vec<usize>), UrdfError> {
        let tip_index = self.tree.link("tip_link", tip)?;
        let (mut chain, mut l) = (Vec::new(), tip_index);
        for steps in 0.. {
            if l == base {
                break;
            }
            if steps > self.tree.robot.joints.len() {
                return Err(UrdfError::Cycle(tip.into()));
            }
            let Some(j) = self.tree.parent_joint[l] else {
                return Err(UrdfError::NotBelow { base: self.name(base), tip: tip.into() });
            };
            if !matches!(self.role(j)?, Role::Rigid(_)) {
                self.usable(j)?;
                chain.push(j);
            }
            l = self.tree.parent_of[j];
        }
        chain.reverse();
        Ok((tip_index, chain))
    }

    /// The only moving chain below `base`: at most one moving joint may
    /// leave each body. The tip is the last moving joint's child.
    fn single_chain(&self, base: usize, subtree: &[usize]) -> Result<(usize, Vec<usize>), UrdfError> {
        let (mut chain, mut root) = (Vec::new(), base);
        loop {
            // The links rigidly attached to `root`, and the joints leaving them.
            let (mut group, mut leaving) = (vec![root], Vec::new());
            let mut k = 0;
            while k < group.len() {
                for &j in &self.tree.child_joints[group[k]] {
                    match self.role(j)? {
                        Role::Rigid(_) => group.push(self.tree.child_of[j]),
                        _ => leaving.push(j),
                    }
                }
                k += 1;
            }
            match leaving.as_slice() {
                [] => return Ok((root, chain)),
                [j] => {
                    self.usable(*j)?;
                    chain.push(*j);
                    root = self.tree.child_of[*j];
                }
                _ => {
                    let leaves = subtree.iter().filter(|&&l| self.tree.child_joints[l].is_empty()).map(|&l| self.name(l));
                    return Err(UrdfError::SeveralLeaves { base: self.name(base), leaves: leaves.collect() });
                }
            }
        }
    }

    /// Assigns every link below `base` (`subtree`, parents first) to a body.
    fn bodies(&self, base: usize, subtree: &[usize], chain: &[usize]) -> Result<Bodies, UrdfError> {
        let n = self.tree.robot.links.len();
        let mut out = Bodies {
            body_of: vec![usize::MAX; n],
            frame: vec![Transform::identity(); n],
            placement: vec![Transform::identity(); chain.len()],
            ignored: Vec::new(),
            used_locks: Vec::new(),
        };
        out.body_of[base] = 0;
        for &l in subtree {
            let b = out.body_of[l];
            if b == usize::MAX {
                continue; // below a left-out joint
            }
            for &j in &self.tree.child_joints[l] {
                let c = self.tree.child_of[j];
                let joint = self.tree.joint(j);
                if let Some(k) = chain.iter().position(|&m| m == j) {
                    out.placement[k] = out.frame[l].then(&self.origin(j)?);
                    out.body_of[c] = k + 1;
                    continue;
                }
                match self.role(j)? {
                    Role::Rigid(motion) => {
                        out.frame[c] = out.frame[l].then(&self.origin(j)?).then(&motion);
                        out.body_of[c] = b;
                        if let Some(q) = self.lock_at[j] {
                            out.used_locks.push((joint.name.clone(), q));
                        }
                    }
                    _ if b == 0 => out.ignored.push(joint.name.clone()),
                    Role::Moving(_) => {
                        return Err(UrdfError::OffChain { joint: joint.name.clone(), link: self.name(c), at: self.name(l) });
                    }
                    Role::Unsupported => return Err(unsupported(joint)),
                }
            }
        }
        Ok(out)
    }

    /// Moving joint `k` (URDF joint `j`) with the mass properties of its body.
    fn chain_joint(&self, k: usize, j: usize, subtree: &[usize], bodies: &Bodies) -> Result<ChainJoint, UrdfError> {
        let joint = self.tree.joint(j);
        let kind = self.usable(j)?;
        let mut body = BodyInertia::zero();
        let mut links = Vec::new();
        for &l in subtree.iter().filter(|&&l| bodies.body_of[l] == k + 1) {
            let link = &self.tree.robot.links[l];
            inertia::check(&link.name, &link.inertial)?;
            body = body.merged(&BodyInertia::from_urdf(&link.inertial).transformed(&bodies.frame[l]));
            links.push(link.name.clone());
        }
        debug_assert_eq!(links.first(), Some(&joint.child.link));
        let dynamics = joint.dynamics.clone().unwrap_or_default();
        for (what, v) in [("damping", dynamics.damping), ("friction", dynamics.friction)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(UrdfError::BadValue {
                    what: format!("joint `{}` <dynamics {what}>", joint.name),
                    value: v,
                    expected: "finite and ≥ 0",
                });
            }
        }
        Ok(ChainJoint {
            name: joint.name.clone(),
            kind,
            parent_link: joint.parent.link.clone(),
            child_link: joint.child.link.clone(),
            placement: bodies.placement[k],
            axis: self.axis(j)?,
            limits: JointLimits::from_urdf(kind, &joint.limit),
            damping: dynamics.damping,
            friction: dynamics.friction,
            body,
            links,
        })
    }
}

fn unsupported(joint: &Joint) -> UrdfError {
    UrdfError::UnsupportedJoint { joint: joint.name.clone(), kind: type_name(&joint.joint_type).into() }
}

/// Selects the chain of `robot` between `base_link` and `tip_link` (each
/// optional) with the joints of `locked` held at their positions.
pub fn select(
    robot: &Robot,
    base_link: Option<&str>,
    tip_link: Option<&str>,
    locked: &BTreeMap<String, f64>,
) -> Result<UrdfChain, UrdfError> {
    let sel = Selection::new(robot, locked)?;
    let base = sel.base(base_link)?;
    let subtree = sel.tree.subtree(base)?;
    let (tip, chain) = match tip_link {
        Some(name) => sel.path_to(base, name)?,
        None => sel.single_chain(base, &subtree)?,
    };
    if chain.is_empty() {
        return Err(UrdfError::NoMovingJoint { base: sel.name(base), tip: tip_link.map(Into::into) });
    }
    let bodies = sel.bodies(base, &subtree, &chain)?;
    let joints = chain.iter().enumerate().map(|(k, &j)| sel.chain_joint(k, j, &subtree, &bodies)).collect::<Result<Vec<_>, _>>()?;
    Ok(UrdfChain {
        robot: robot.name.clone(),
        base_link: sel.name(base),
        tip_link: sel.name(tip),
        joints,
        tip_placement: bodies.frame[tip],
        base_links: subtree.iter().filter(|&&l| bodies.body_of[l] == 0).map(|&l| sel.name(l)).collect(),
        ignored_joints: bodies.ignored,
        locked: bodies.used_locks,
    })
}
