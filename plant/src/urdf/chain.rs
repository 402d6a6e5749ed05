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
    /// `<dynamics damping>` (N·m·s/rad or N·s/m; 0 when absent). Not part
    /// of the rigid-body model: friction is the plant's separate model.
    pub damping: f64,
    /// `<dynamics friction>` (N·m or N; 0 when absent). Likewise.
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
                link_index
                    .get(link)
                    .copied()
                    .ok_or_else(|| UrdfError::MissingLink {
                        joint: joint.name.clone(),
                        role,
                        link: link.to_string(),
                    })
            };
            let (p, c) = (
                find("parent", &joint.parent.link)?,
                find("child", &joint.child.link)?,
            );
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
        Ok(Tree {
            robot,
            link_index,
            parent_joint,
            child_joints,
            parent_of,
            child_of,
        })
    }

    fn link(&self, role: &'static str, name: &str) -> Result<usize, UrdfError> {
        self.link_index
            .get(name)
            .copied()
            .ok_or_else(|| UrdfError::UnknownLink {
                role,
                link: name.to_string(),
            })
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

/// Selects the chain of `robot` between `base_link` and `tip_link` (each
/// optional) with the joints of `locked` held at their positions.
pub fn select(
    robot: &Robot,
    base_link: Option<&str>,
    tip_link: Option<&str>,
    locked: &BTreeMap<String, f64>,
) -> Result<UrdfChain, UrdfError> {
    let tree = Tree::new(robot)?;
    let joint_index: HashMap<&str, usize> = robot
        .joints
        .iter()
        .enumerate()
        .map(|(i, j)| (j.name.as_str(), i))
        .collect();
    let mut lock_at = vec![None; robot.joints.len()];
    for (name, &q) in locked {
        let &j = joint_index
            .get(name.as_str())
            .ok_or_else(|| UrdfError::UnknownJoint {
                role: "locked",
                joint: name.clone(),
            })?;
        let joint = &robot.joints[j];
        if joint.joint_type == JointType::Fixed {
            return Err(UrdfError::CannotLock {
                joint: name.clone(),
                kind: "fixed".into(),
            });
        }
        if JointKind::of(&joint.joint_type).is_none() {
            return Err(UrdfError::UnsupportedJoint {
                joint: name.clone(),
                kind: type_name(&joint.joint_type).into(),
            });
        }
        if !q.is_finite() {
            return Err(UrdfError::BadValue {
                what: format!("locked `{name}`"),
                value: q,
                expected: "finite",
            });
        }
        lock_at[j] = Some(q);
    }
    let axis_of = |j: usize| -> Result<Vec3, UrdfError> {
        let joint = tree.joint(j);
        let a = Vec3::from(joint.axis.xyz.0);
        let bad = |problem| UrdfError::BadAxis {
            joint: joint.name.clone(),
            x: a.x,
            y: a.y,
            z: a.z,
            problem,
        };
        if !a.iter().all(|v| v.is_finite()) {
            return Err(bad("not finite"));
        }
        let n = a.norm();
        if n < 1e-12 {
            return Err(bad("zero"));
        }
        Ok(a / n)
    };
    let origin_of = |j: usize| -> Result<Transform, UrdfError> {
        let joint = tree.joint(j);
        let t = Transform::from_xyz_rpy(joint.origin.xyz.0, joint.origin.rpy.0);
        if !t.is_finite() {
            return Err(UrdfError::BadOrigin {
                joint: joint.name.clone(),
            });
        }
        Ok(t)
    };
    let role = |j: usize| -> Result<Role, UrdfError> {
        let joint = tree.joint(j);
        Ok(match (JointKind::of(&joint.joint_type), lock_at[j]) {
            _ if joint.joint_type == JointType::Fixed => Role::Rigid(Transform::identity()),
            (Some(kind), Some(q)) => Role::Rigid(kind.motion(&axis_of(j)?, q)),
            (Some(kind), None) => Role::Moving(kind),
            (None, _) => Role::Unsupported,
        })
    };
    // A moving joint the chain is to use: not a mimic, not floating or planar.
    let usable = |j: usize| -> Result<JointKind, UrdfError> {
        let joint = tree.joint(j);
        match role(j)? {
            Role::Moving(kind) => match &joint.mimic {
                Some(m) => Err(UrdfError::Mimic {
                    joint: joint.name.clone(),
                    of: m.joint.clone(),
                }),
                None => Ok(kind),
            },
            _ => Err(UrdfError::UnsupportedJoint {
                joint: joint.name.clone(),
                kind: type_name(&joint.joint_type).into(),
            }),
        }
    };

    let base = match base_link {
        Some(name) => tree.link("base_link", name)?,
        None => {
            let roots: Vec<usize> = (0..robot.links.len())
                .filter(|&l| tree.parent_joint[l].is_none())
                .collect();
            match roots.as_slice() {
                [one] => *one,
                [] => {
                    return Err(UrdfError::Cycle(
                        robot
                            .links
                            .first()
                            .map(|l| l.name.clone())
                            .unwrap_or_default(),
                    ));
                }
                many => {
                    return Err(UrdfError::SeveralRoots(
                        many.iter().map(|&l| tree.name(l).to_string()).collect(),
                    ));
                }
            }
        }
    };
    let subtree = tree.subtree(base)?;

    // The moving joints of the chain, base outwards.
    let mut chain: Vec<usize> = Vec::new();
    let tip = match tip_link {
        Some(name) => {
            let tip = tree.link("tip_link", name)?;
            let mut l = tip;
            for steps in 0.. {
                if l == base {
                    break;
                }
                if steps > robot.joints.len() {
                    return Err(UrdfError::Cycle(name.into()));
                }
                let Some(j) = tree.parent_joint[l] else {
                    return Err(UrdfError::NotBelow {
                        base: tree.name(base).into(),
                        tip: name.into(),
                    });
                };
                if !matches!(role(j)?, Role::Rigid(_)) {
                    usable(j)?;
                    chain.push(j);
                }
                l = tree.parent_of[j];
            }
            chain.reverse();
            tip
        }
        None => {
            let mut root = base;
            loop {
                // The links rigidly attached to `root`, and the moving joints leaving them.
                let (mut group, mut leaving) = (vec![root], Vec::new());
                let mut k = 0;
                while k < group.len() {
                    for &j in &tree.child_joints[group[k]] {
                        match role(j)? {
                            Role::Rigid(_) => group.push(tree.child_of[j]),
                            _ => leaving.push(j),
                        }
                    }
                    k += 1;
                }
                match leaving.as_slice() {
                    [] => break root,
                    [j] => {
                        usable(*j)?;
                        chain.push(*j);
                        root = tree.child_of[*j];
                    }
                    _ => {
                        let leaves = subtree
                            .iter()
                            .filter(|&&l| tree.child_joints[l].is_empty())
                            .map(|&l| tree.name(l).to_string());
                        return Err(UrdfError::SeveralLeaves {
                            base: tree.name(base).into(),
                            leaves: leaves.collect(),
                        });
                    }
                }
            }
        }
    };
    if chain.is_empty() {
        return Err(UrdfError::NoMovingJoint {
            base: tree.name(base).into(),
            tip: tip_link.map(Into::into),
        });
    }

    // Every link below the base: its body (0 = base, k = moved by chain[k-1])
    // and its frame in that body's frame.
    let position_in_chain: HashMap<usize, usize> =
        chain.iter().enumerate().map(|(k, &j)| (j, k)).collect();
    let mut body_of = vec![usize::MAX; robot.links.len()];
    let mut frame = vec![Transform::identity(); robot.links.len()];
    let mut placement = vec![Transform::identity(); chain.len()];
    let (mut ignored, mut used_locks) = (Vec::new(), Vec::new());
    body_of[base] = 0;
    for &l in &subtree {
        let b = body_of[l];
        if b == usize::MAX {
            continue; // below an ignored joint
        }
        for &j in &tree.child_joints[l] {
            let c = tree.child_of[j];
            if let Some(&k) = position_in_chain.get(&j) {
                placement[k] = frame[l].then(&origin_of(j)?);
                body_of[c] = k + 1;
                continue;
            }
            match role(j)? {
                Role::Rigid(motion) => {
                    frame[c] = frame[l].then(&origin_of(j)?).then(&motion);
                    body_of[c] = b;
                    if let Some(q) = lock_at[j] {
                        used_locks.push((tree.joint(j).name.clone(), q));
                    }
                }
                _ if b == 0 => ignored.push(tree.joint(j).name.clone()),
                Role::Moving(_) => {
                    return Err(UrdfError::OffChain {
                        joint: tree.joint(j).name.clone(),
                        link: tree.name(c).into(),
                        at: tree.name(l).into(),
                    });
                }
                Role::Unsupported => {
                    let joint = tree.joint(j);
                    return Err(UrdfError::UnsupportedJoint {
                        joint: joint.name.clone(),
                        kind: type_name(&joint.joint_type).into(),
                    });
                }
            }
        }
    }

    let mut joints: Vec<ChainJoint> = Vec::with_capacity(chain.len());
    for (k, &j) in chain.iter().enumerate() {
        let joint = tree.joint(j);
        let kind = usable(j)?;
        let child = tree.child_of[j];
        let mut body = BodyInertia::zero();
        let mut links = Vec::new();
        for &l in subtree.iter().filter(|&&l| body_of[l] == k + 1) {
            let link = &robot.links[l];
            inertia::check(&link.name, &link.inertial)?;
            body = body.merged(&BodyInertia::from_urdf(&link.inertial).transformed(&frame[l]));
            links.push(link.name.clone());
        }
        debug_assert_eq!(links.first().map(String::as_str), Some(tree.name(child)));
        let dynamics = joint.dynamics.clone().unwrap_or_default();
        joints.push(ChainJoint {
            name: joint.name.clone(),
            kind,
            parent_link: joint.parent.link.clone(),
            child_link: joint.child.link.clone(),
            placement: placement[k],
            axis: axis_of(j)?,
            limits: JointLimits::from_urdf(kind, &joint.limit),
            damping: dynamics.damping,
            friction: dynamics.friction,
            body,
            links,
        });
    }
    let base_links = subtree
        .iter()
        .filter(|&&l| body_of[l] == 0)
        .map(|&l| tree.name(l).to_string())
        .collect();
    Ok(UrdfChain {
        robot: robot.name.clone(),
        base_link: tree.name(base).into(),
        tip_link: tree.name(tip).into(),
        joints,
        base_links,
        ignored_joints: ignored,
        locked: used_locks,
    })
}
