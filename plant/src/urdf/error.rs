//! Why a URDF could not be turned into a chain or a model.
//!
//! Every message names the element (link or joint) and, where there is one,
//! the attribute at fault.

/// The one error type of [`crate::urdf`].
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum UrdfError {
    /// The file could not be read.
    #[error("{path}: {message}")]
    Io {
        /// The path as given.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// The file's content is not the one whose hash the scenario gives.
    #[error("{path} changed: its SHA-256 is {found}, not {expected}")]
    Changed {
        /// The path as given.
        path: String,
        /// The hash the scenario gives.
        expected: String,
        /// The hash of the file now.
        found: String,
    },
    /// Elements nested deeper than [`super::read::MAX_DEPTH`] (refused
    /// before parsing).
    #[error("invalid URDF: elements nested more than {max} deep (line {line})")]
    TooDeep {
        /// The line of the first element too deep.
        line: usize,
        /// The deepest nesting read.
        max: usize,
    },
    /// A joint's `<limit>` value that is no limit: NaN, a negative effort
    /// or velocity, a lower position above the upper.
    #[error("joint `{joint}`: <limit {attribute}>: {problem}")]
    BadLimit {
        /// The joint.
        joint: String,
        /// The attribute(s) at fault (`effort`, `lower upper`).
        attribute: &'static str,
        /// What is wrong.
        problem: String,
    },
    /// urdf-rs refused the document (broken XML, a missing element, a value
    /// that is not a number, …), with its message.
    #[error("invalid URDF: {message}")]
    Xml {
        /// urdf-rs's message.
        message: String,
    },
    /// A `<joint type="…">` that URDF does not define.
    #[error(
        "joint `{joint}`: type `{kind}` is not a URDF joint type \
         (revolute, continuous, prismatic, fixed, floating, planar, spherical)"
    )]
    UnknownJointType {
        /// The joint.
        joint: String,
        /// The type as written.
        kind: String,
    },
    /// A numeric attribute that does not parse.
    #[error("{element}: <{tag} {attribute}=\"{value}\">: not {expected}")]
    BadNumber {
        /// `link \`name\`` or `joint \`name\``.
        element: String,
        /// The XML tag holding the attribute.
        tag: String,
        /// The attribute.
        attribute: String,
        /// The text found.
        value: String,
        /// What was expected ("a number", "three numbers").
        expected: String,
    },
    /// Two `<link>`s with one name.
    #[error("link `{0}` is defined twice")]
    DuplicateLink(String),
    /// Two `<joint>`s with one name.
    #[error("joint `{0}` is defined twice")]
    DuplicateJoint(String),
    /// A joint's `<parent link>` or `<child link>` names no link.
    #[error("joint `{joint}`: {role} link `{link}` is not defined")]
    MissingLink {
        /// The joint.
        joint: String,
        /// `parent` or `child`.
        role: &'static str,
        /// The name given.
        link: String,
    },
    /// A link that is the child of two joints.
    #[error("link `{link}` is the child of two joints, `{first}` and `{second}`")]
    TwoParents {
        /// The link.
        link: String,
        /// One joint.
        first: String,
        /// The other.
        second: String,
    },
    /// Joints that form a loop.
    #[error("link `{0}`: the joints form a loop through it; URDF is a tree")]
    Cycle(String),
    /// No `base_link` given and the tree has several roots.
    #[error("the URDF has several root links ({}): give base_link", .0.join(", "))]
    SeveralRoots(Vec<String>),
    /// `base_link` or `tip_link` names no link.
    #[error("{role} `{link}`: no such link")]
    UnknownLink {
        /// `base_link` or `tip_link`.
        role: &'static str,
        /// The name given.
        link: String,
    },
    /// A joint named in `locked` that does not exist.
    #[error("{role} `{joint}`: no such joint")]
    UnknownJoint {
        /// `locked`.
        role: &'static str,
        /// The name given.
        joint: String,
    },
    /// A joint named in `armature` that is not a moving joint of the chain.
    #[error("armature `{0}`: not a moving joint of the chain")]
    NotInChain(String),
    /// `tip_link` is not in the subtree of `base_link`.
    #[error("tip_link `{tip}` is not below base_link `{base}`")]
    NotBelow {
        /// The base.
        base: String,
        /// The tip.
        tip: String,
    },
    /// No `tip_link` given and the tree below the base branches.
    #[error(
        "the tree below `{base}` branches into more than one moving chain; \
         its leaf links are {}: give tip_link", .leaves.join(", ")
    )]
    SeveralLeaves {
        /// The base.
        base: String,
        /// The leaf links of its subtree.
        leaves: Vec<String>,
    },
    /// A chain without moving joints.
    #[error("no moving joint below `{base}`{}", .tip.as_ref().map(|t| format!(" up to `{t}`")).unwrap_or_default())]
    NoMovingJoint {
        /// The base.
        base: String,
        /// The tip, when given.
        tip: Option<String>,
    },
    /// A floating, planar or spherical joint where the chain needs it.
    #[error("joint `{joint}`: {kind} joints are not supported (revolute, continuous, prismatic or fixed only)")]
    UnsupportedJoint {
        /// The joint.
        joint: String,
        /// Its type.
        kind: String,
    },
    /// A moving `<mimic>` joint.
    #[error("joint `{joint}`: <mimic joint=\"{of}\">: mimic joints are not supported; lock it")]
    Mimic {
        /// The joint.
        joint: String,
        /// The joint it mimics.
        of: String,
    },
    /// A moving joint that hangs off the chain from a moving link.
    #[error(
        "joint `{joint}` moves link `{link}`, which hangs off the chain at `{at}`: \
         lock it, or choose a tip_link beyond it"
    )]
    OffChain {
        /// The joint.
        joint: String,
        /// Its child link.
        link: String,
        /// The chain link it hangs off.
        at: String,
    },
    /// A fixed joint named in `locked`.
    #[error("locked `{joint}`: a {kind} joint cannot be locked (revolute, continuous or prismatic only)")]
    CannotLock {
        /// The joint.
        joint: String,
        /// Its type.
        kind: String,
    },
    /// A non-finite lock position, armature or gravity, or a negative armature.
    #[error("{what}: {value} is not {expected}")]
    BadValue {
        /// Which setting (`locked \`j\``, `armature \`j\``, `gravity`).
        what: String,
        /// The value.
        value: f64,
        /// What it must be.
        expected: &'static str,
    },
    /// A joint origin with a non-finite entry.
    #[error("joint `{joint}`: <origin>: non-finite xyz or rpy")]
    BadOrigin {
        /// The joint.
        joint: String,
    },
    /// A joint axis that is zero or not finite.
    #[error("joint `{joint}`: <axis xyz=\"{x} {y} {z}\">: {problem}")]
    BadAxis {
        /// The joint.
        joint: String,
        /// x.
        x: f64,
        /// y.
        y: f64,
        /// z.
        z: f64,
        /// Zero or not finite.
        problem: &'static str,
    },
    /// Non-physical mass properties of a link.
    #[error("link `{link}`: <inertial> {attribute}: {problem}")]
    Inertial {
        /// The link.
        link: String,
        /// `mass value`, `inertia` or `origin`.
        attribute: &'static str,
        /// What is wrong.
        problem: String,
    },
    /// The chain has another number of moving joints than the model's `N`.
    #[error("the chain from `{base}` to `{tip}` has {found} moving joints, {expected} expected")]
    Dof {
        /// The base.
        base: String,
        /// The tip.
        tip: String,
        /// The model's `N`.
        expected: usize,
        /// Moving joints of the chain.
        found: usize,
    },
    /// `M` is singular at the probe state.
    #[error(
        "joint `{joint}`: the mass matrix is singular (pivot {pivot:e} at the probe state): \
         nothing with mass or inertia moves with this joint that the joints before it do not \
         already move; add an <inertial> beyond it, an armature, or lock it"
    )]
    SingularMass {
        /// The first joint whose Cholesky pivot vanishes.
        joint: String,
        /// That pivot.
        pivot: f64,
    },
}
