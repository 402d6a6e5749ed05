//! What a URDF chain became: which URDF joint is q1 … qN, which links were
//! merged into which body, which moving joints were left out, which were
//! locked, and the joint friction applied. `cosim check` prints it and
//! `summary.json` records it (`urdf`).

use serde::{Deserialize, Serialize};

use super::chain::UrdfChain;

/// One state variable of the chain.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StateJoint {
    /// `q1`, `q2`, … (base outwards).
    pub q: String,
    /// The URDF joint.
    pub joint: String,
    /// `revolute`, `continuous` or `prismatic`.
    pub kind: String,
    /// The links its body carries, its child link first (the others are
    /// merged into it through fixed or locked joints).
    pub links: Vec<String>,
    /// `<dynamics damping>` (0 when absent).
    pub damping: f64,
    /// `<dynamics friction>` (0 when absent).
    pub friction: f64,
}

/// The chain as the model sees it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ChainReport {
    /// The URDF file.
    pub file: String,
    /// The chain's base link.
    pub base_link: String,
    /// The chain's tip link.
    pub tip_link: String,
    /// The moving joints, q1 first.
    pub joints: Vec<StateJoint>,
    /// Links rigidly attached to the base (the base link first): they never move.
    pub base_links: Vec<String>,
    /// Joints held at a position (rad or m), merged like fixed joints.
    pub locked: Vec<(String, f64)>,
    /// Moving joints hanging off the base that are not on the chain: they
    /// and every link below them are left out (they do not couple with it).
    pub left_out: Vec<String>,
    /// What of the joints' `<dynamics>` the plant applies as friction:
    /// `viscous` and/or `coulomb` from the URDF, or why not.
    pub joint_dynamics: String,
}

impl ChainReport {
    /// The report of `chain` read from `file`; `joint_dynamics` says what
    /// of its `<dynamics>` is applied.
    pub fn new(file: &str, chain: &UrdfChain, joint_dynamics: String) -> Self {
        let joints = chain
            .joints
            .iter()
            .enumerate()
            .map(|(i, j)| StateJoint {
                q: format!("q{}", i + 1),
                joint: j.name.clone(),
                kind: j.kind.name().into(),
                links: j.links.clone(),
                damping: j.damping,
                friction: j.friction,
            })
            .collect();
        ChainReport {
            file: file.to_string(),
            base_link: chain.base_link.clone(),
            tip_link: chain.tip_link.clone(),
            joints,
            base_links: chain.base_links.clone(),
            locked: chain.locked.clone(),
            left_out: chain.ignored_joints.clone(),
            joint_dynamics,
        }
    }

    /// The report as indented lines for a terminal.
    pub fn lines(&self) -> Vec<String> {
        let mut out = vec![format!("URDF {}: chain {} → {}", self.file, self.base_link, self.tip_link)];
        for j in &self.joints {
            let merged = if j.links.len() > 1 { format!(", merged: {}", j.links[1..].join(", ")) } else { String::new() };
            out.push(format!("  {} = {} ({}, moves {}{merged})", j.q, j.joint, j.kind, j.links[0]));
        }
        if self.base_links.len() > 1 {
            out.push(format!("  fixed to the base {}: {}", self.base_links[0], self.base_links[1..].join(", ")));
        }
        if !self.locked.is_empty() {
            let locked: Vec<String> = self.locked.iter().map(|(j, q)| format!("{j} = {q}")).collect();
            out.push(format!("  locked: {}", locked.join(", ")));
        }
        if !self.left_out.is_empty() {
            out.push(format!("  left out (moving joints off the base, with everything below them): {}", self.left_out.join(", ")));
        }
        out.push(format!("  joint friction: {}", self.joint_dynamics));
        out
    }
}
