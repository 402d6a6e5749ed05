//! Per-joint values (gains, limits, friction, initial state, …) written as
//! a scalar (the same on every joint) or a list with one value per joint.

use crate::FieldError;
use serde::de::{self, SeqAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::Vector;

/// A gain per joint; a scalar applies to every joint.
#[derive(Clone, Debug, PartialEq)]
pub enum PerJoint {
    /// Same value on every joint.
    All(f64),
    /// One value per joint.
    Each(Vec<f64>),
    /// A law's default from its paper, one value per joint of the paper's
    /// robot: on a robot with more joints the last value repeats, with
    /// fewer the first ones apply. Never read from a scenario (a list given
    /// there must have one value per joint); [`PerJoint::fit`] turns it
    /// into [`PerJoint::Each`] once the joint count is known.
    Paper(Vec<f64>),
}

impl PerJoint {
    /// The gains as a vector of `N` joints (a list must have `N` entries;
    /// [`PerJoint::check`] reports a mismatch beforehand).
    pub fn vec<const N: usize>(&self) -> Vector<N> {
        match self {
            PerJoint::All(v) => Vector::<N>::repeat(*v),
            PerJoint::Each(v) => Vector::<N>::from_fn(|i, _| v[i]),
            PerJoint::Paper(v) => Vector::<N>::from_fn(|i, _| v[i.min(v.len() - 1)]),
        }
    }

    /// A paper default as one value per joint of `dof` joints (the others unchanged).
    pub fn fit(&mut self, dof: usize) {
        if let PerJoint::Paper(v) = self {
            *self = PerJoint::Each((0..dof).map(|i| v[i.min(v.len() - 1)]).collect());
        }
    }

    /// The value of joint `i` (0-based): the scalar, or the list's entry
    /// (`None` past the end of a list, e.g. an empty one); a paper
    /// default's last value past its end.
    pub fn get(&self, i: usize) -> Option<f64> {
        match self {
            PerJoint::All(v) => Some(*v),
            PerJoint::Each(v) => v.get(i).copied(),
            PerJoint::Paper(v) => v.get(i).or(v.last()).copied(),
        }
    }

    /// An empty list: "not given" for keys where that means none.
    pub fn is_empty(&self) -> bool {
        matches!(self, PerJoint::Each(v) if v.is_empty())
    }

    /// The values of `n` joints (a scalar repeated; a list as it is).
    pub fn expand(&self, n: usize) -> Vec<f64> {
        match self {
            PerJoint::All(v) => vec![*v; n],
            PerJoint::Each(v) => v.clone(),
            PerJoint::Paper(v) => (0..n).map(|i| v[i.min(v.len() - 1)]).collect(),
        }
    }

    /// Every value.
    pub fn values(&self) -> &[f64] {
        match self {
            PerJoint::All(v) => std::slice::from_ref(v),
            PerJoint::Each(v) | PerJoint::Paper(v) => v,
        }
    }

    /// Checks the length against `dof` and every value with `ok`.
    pub fn check(&self, field: &str, dof: usize, ok: impl Fn(f64) -> bool, what: &str) -> Result<(), FieldError> {
        if let PerJoint::Each(v) = self
            && v.len() != dof
        {
            return Err(FieldError::new(
                field,
                format!("has {} values but the robot has {dof} joints: give one number (the same on every joint) or {dof} values", v.len()),
            ));
        }
        for &v in self.values() {
            if !v.is_finite() || !ok(v) {
                return Err(FieldError::new(field, format!("{v} is out of range: {what}")));
            }
        }
        Ok(())
    }
}

impl Default for PerJoint {
    /// An empty list.
    fn default() -> Self {
        PerJoint::Each(Vec::new())
    }
}

impl From<Vec<f64>> for PerJoint {
    fn from(v: Vec<f64>) -> Self {
        PerJoint::Each(v)
    }
}

impl From<f64> for PerJoint {
    fn from(v: f64) -> Self {
        PerJoint::All(v)
    }
}

impl<const K: usize> From<[f64; K]> for PerJoint {
    fn from(v: [f64; K]) -> Self {
        PerJoint::Each(v.to_vec())
    }
}

impl Serialize for PerJoint {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            PerJoint::All(v) => s.serialize_f64(*v),
            PerJoint::Each(v) | PerJoint::Paper(v) => v.serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for PerJoint {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = PerJoint;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number or a list of numbers, one per joint")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<PerJoint, E> {
                Ok(PerJoint::All(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<PerJoint, E> {
                Ok(PerJoint::All(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<PerJoint, E> {
                Ok(PerJoint::All(v as f64))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut a: A) -> Result<PerJoint, A::Error> {
                let mut out = Vec::new();
                while let Some(x) = a.next_element::<f64>()? {
                    out.push(x);
                }
                Ok(PerJoint::Each(out))
            }
        }
        d.deserialize_any(V)
    }
}

#[cfg(feature = "schema")]
impl schemars::JsonSchema for PerJoint {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "PerJoint".into()
    }

    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        schemars::json_schema!({
            "description": "Per joint: a number (the same on every joint) or a list of numbers, one per joint.",
            "anyOf": [{ "type": "number" }, { "type": "array", "items": { "type": "number" } }]
        })
    }
}
