//! Faults at the drive/control-PC boundary (docs/ARCHITECTURE.md): the one
//! fault type, [`FaultSpec`], that a scenario's `[[fault]]`, `--set
//! fault.N.*`, `cosim fault`'s flags and the live command on the wire all
//! are. Its effects are declared once, in [`fault_spec!`]: a field, its
//! targets and its range; what it does is in [`Composition`] (actuator),
//! [`crate::boundary::Boundary::sensor`] or [`crate::boundary::Boundary::link`].
//!
//! An actuator fault on joint i follows docs/papers/003.md §3:
//! `τa = τ + β(t)·[(ρ − 1)·τ + f(t)]` with remaining effectiveness
//! `ρ = 1 − loss` (`loss` is the lost fraction), bias
//! `f(t) = bias + bias_amplitude·sin(bias_omega·t)` and onset profile
//! `β(t) = 1 − exp(−κ(t − start))` (`ramp = κ`) or a step. The ramp scales
//! the magnitude kinds only (loss, bias, sensor bias and noise); the kinds
//! without a magnitude (deadband, saturation, stuck, total, quantisation,
//! dropout) act in full whenever the fault is active.
//!
//! Every actuator fault active on a joint composes in one physical order,
//! whatever their order in the scenario ([`Composition`]): a deadband zeroes
//! a small command (`|τ| < d → 0`, the widest band), the losses act on the
//! command (`τ·Π(1 − β_i·loss_i)`), the saturations clip what the drive
//! delivers (to the smallest limit), the biases add to it (`+ Σ β_i·f_i(t)`),
//! and a stuck or total fault replaces the result (`stuck`, or 0). Sensor
//! faults add a bias, seeded Gaussian noise, quantisation, or drop samples
//! (the last one is held). Link faults add latency or drop commands (the
//! plant holds the last torque).

use bincode::{Decode, Encode};
use serde::{Deserialize, Serialize};

use plant::FieldError;

use crate::units::Secs;

/// Where a fault acts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, Encode, Decode, schemars::JsonSchema, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Target {
    /// Torque from the controller to the plant.
    #[default]
    Actuator,
    /// Measurement from the plant to the observer.
    Sensor,
    /// The link between control PC and drive.
    Link,
    /// The drive's motor and current loop (`[drive]`), in the plant.
    Drive,
}

impl Target {
    /// Its name in a scenario (`actuator`, `sensor`, `link`).
    pub fn name(self) -> &'static str {
        match self {
            Target::Actuator => "actuator",
            Target::Sensor => "sensor",
            Target::Link => "link",
            Target::Drive => "drive",
        }
    }
}

/// What values an effect takes (besides being finite).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Range {
    /// Any finite number.
    Any,
    /// In [0, 1]: a fraction or a probability.
    Unit,
    /// Greater than 0.
    Positive,
    /// At least 0.
    NonNegative,
    /// A delay in [0, [`MAX_LINK_DELAY_S`]] s.
    Delay,
}

/// One effect a fault can have: a field of [`FaultSpec`] ([`EFFECTS`]).
#[derive(Clone, Copy, Debug)]
pub struct Effect {
    /// Its key: the scenario's, `--set fault.N.<key>`, and `cosim fault
    /// --<key>` with `-` for `_`.
    pub key: &'static str,
    /// The targets it acts on.
    pub targets: &'static [Target],
    /// Its values.
    pub range: Range,
    /// A parameter of the effect before it (`bias_omega` of
    /// `bias_amplitude`), not an effect of its own.
    pub parameter: bool,
}

/// A field's value as an effect's number (a flag that is set: 1) and as
/// [`FaultSpec::describe`] shows it.
trait EffectValue {
    fn number(&self) -> Option<f64>;
    fn shown(&self) -> Option<String>;
}

impl EffectValue for Option<f64> {
    fn number(&self) -> Option<f64> {
        *self
    }
    fn shown(&self) -> Option<String> {
        self.map(|v| v.to_string())
    }
}

impl EffectValue for Option<Secs> {
    fn number(&self) -> Option<f64> {
        self.map(|s| s.0)
    }
    fn shown(&self) -> Option<String> {
        self.map(|s| format!("{}s", s.0))
    }
}

impl EffectValue for bool {
    fn number(&self) -> Option<f64> {
        self.then_some(1.0)
    }
    fn shown(&self) -> Option<String> {
        self.then(|| "true".into())
    }
}

/// Declares [`FaultSpec`]: its addressing fields (target, joint, timing),
/// then its effects, each `field: type => [targets] range` (`, parameter`
/// for a parameter of the effect before it). From the effects it makes
/// [`EFFECTS`] and [`FaultSpec::numbers`], so that a new effect is one
/// entry here plus what it does.
macro_rules! fault_spec {
    (
        $(#[$meta:meta])*
        pub struct FaultSpec {
            $( $(#[$fmeta:meta])* pub $field:ident: $fty:ty, )*
        }
        effects {
            $( $(#[$emeta:meta])* pub $effect:ident: $ety:ty => [$($target:ident),+] $range:ident $(, $param:ident)?; )*
        }
    ) => {
        $(#[$meta])*
        pub struct FaultSpec {
            $( $(#[$fmeta])* pub $field: $fty, )*
            $( $(#[$emeta])* pub $effect: $ety, )*
        }

        /// Every effect of a fault, in the order of [`FaultSpec`]'s fields.
        pub const EFFECTS: &[Effect] = &[
            $( Effect { key: stringify!($effect), targets: &[$(Target::$target),+], range: Range::$range, parameter: fault_spec!(@parameter $($param)?) }, )*
        ];

        impl FaultSpec {
            /// Each effect's value ([`EFFECTS`], same order): `None` if not given, 1 for a flag.
            pub fn numbers(&self) -> [Option<f64>; EFFECTS.len()] {
                [ $( EffectValue::number(&self.$effect), )* ]
            }

            /// Each effect's value as [`FaultSpec::describe`] shows it.
            fn shown(&self) -> [Option<String>; EFFECTS.len()] {
                [ $( EffectValue::shown(&self.$effect), )* ]
            }
        }
    };
    (@parameter) => { false };
    (@parameter parameter) => { true };
}

fault_spec! {
    /// One fault: a scenario's `[[fault]]` entry, `cosim fault`'s flags and
    /// the live command's payload.
    #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, Encode, Decode, schemars::JsonSchema, clap::Args)]
    #[serde(deny_unknown_fields)]
    pub struct FaultSpec {
        /// Where the fault acts.
        #[arg(long, value_enum, default_value_t = Target::Actuator)]
        pub target: Target,
        /// Joint (1-based); every joint if absent.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        #[arg(long)]
        pub joint: Option<usize>,
        /// Onset: t = 0 if absent in a scenario, the next step when injected
        /// into a running graph; `cosim fault --start` also takes a unit, e.g. 5s (s).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        #[arg(long, alias = "at", value_name = "T", value_parser = crate::units::parse_secs)]
        pub start: Option<f64>,
        /// End, never if absent; `cosim fault --end` also takes a unit, e.g. 8s (s).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        #[arg(long, alias = "until", value_name = "T", value_parser = crate::units::parse_secs)]
        pub end: Option<f64>,
        /// Exponential onset rate κ, β = 1 − exp(−κ(t − start)); a step if absent (1/s).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        #[arg(long)]
        pub ramp: Option<f64>,
    }
    effects {
        /// Actuator: lost fraction of effectiveness, in [0, 1] (the remaining effectiveness is ρ = 1 − loss).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        #[arg(long)]
        pub loss: Option<f64> => [Actuator] Unit;
        /// Actuator (N·m) or sensor (rad): additive bias.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        #[arg(long, allow_negative_numbers = true)]
        pub bias: Option<f64> => [Actuator, Sensor] Any;
        /// Actuator: amplitude A of a sinusoidal bias f = bias + A·sin(ω t) (N·m).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        #[arg(long, allow_negative_numbers = true)]
        pub bias_amplitude: Option<f64> => [Actuator] Any;
        /// Actuator: angular frequency ω of that bias (rad/s).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        #[arg(long, allow_negative_numbers = true)]
        pub bias_omega: Option<f64> => [Actuator] Any, parameter;
        /// Actuator: deadband width d; a command with |τ| < d delivers no torque (N·m).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        #[arg(long)]
        pub deadband: Option<f64> => [Actuator] Positive;
        /// Actuator: torque stuck at this value (N·m).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        #[arg(long, allow_negative_numbers = true)]
        pub stuck: Option<f64> => [Actuator] Any;
        /// Actuator: symmetric saturation limit (N·m).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        #[arg(long)]
        pub saturation: Option<f64> => [Actuator] Positive;
        /// Actuator: total loss (zero torque).
        #[serde(default, skip_serializing_if = "std::ops::Not::not")]
        #[arg(long)]
        pub total: bool => [Actuator] Any;
        /// Sensor: Gaussian noise standard deviation σ (rad).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        #[arg(long, alias = "noise")]
        pub noise_std: Option<f64> => [Sensor] NonNegative;
        /// Sensor: probability that a sample is dropped and the last one held, in [0, 1].
        #[serde(default, skip_serializing_if = "Option::is_none")]
        #[arg(long)]
        pub dropout: Option<f64> => [Sensor] Unit;
        /// Sensor: encoder resolution (rad).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        #[arg(long)]
        pub quantization: Option<f64> => [Sensor] Positive;
        /// Link: extra input–output latency (s).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        #[arg(long)]
        pub latency: Option<Secs> => [Link] Delay;
        /// Link: extra latency drawn uniformly in [0, jitter) each step, seeded (s).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        #[arg(long)]
        pub jitter: Option<Secs> => [Link] Delay;
        /// Link: probability that a command is dropped (the plant holds the last torque), in [0, 1].
        #[serde(default, skip_serializing_if = "Option::is_none")]
        #[arg(long)]
        pub drop: Option<f64> => [Link] Unit;
        /// Drive: current-sensor bias; the loop sees i + b (A).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        #[arg(long, allow_negative_numbers = true)]
        pub current_bias: Option<f64> => [Drive] Any;
        /// Drive: an open phase, as the lost fraction of the torque constant, in [0, 1].
        #[serde(default, skip_serializing_if = "Option::is_none")]
        #[arg(long)]
        pub open_phase: Option<f64> => [Drive] Unit;
        /// Drive: DC-bus sag, the lost fraction of the bus voltage, in [0, 1].
        #[serde(default, skip_serializing_if = "Option::is_none")]
        #[arg(long)]
        pub bus_sag: Option<f64> => [Drive] Unit;
        /// Drive: encoder counts lost at the onset; the measured position is that many counts short until the fault ends.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        #[arg(long)]
        pub encoder_loss: Option<f64> => [Drive] Positive;
    }
}

/// Largest link latency or jitter a fault may add (s): far beyond any
/// control period, small enough that a delay line stays meaningful.
pub const MAX_LINK_DELAY_S: f64 = 10.0;

impl FaultSpec {
    /// An empty fault on `target`.
    pub fn new(target: Target) -> Self {
        FaultSpec { target, ..Default::default() }
    }

    /// The onset (s): `start`, or 0 if absent.
    pub fn onset(&self) -> f64 {
        self.start.unwrap_or(0.0)
    }

    /// Whether the fault acts on joint `j` (0-based).
    pub fn on_joint(&self, j: usize) -> bool {
        self.joint.is_none_or(|k| k == j + 1)
    }

    /// Onset profile β(t) ∈ [0, 1].
    pub fn profile(&self, t: f64) -> f64 {
        if !self.active(t) {
            return 0.0;
        }
        match self.ramp {
            Some(k) => 1.0 - (-k * (t - self.onset())).exp(),
            None => 1.0,
        }
    }

    /// The onset profile at the drive at instant `t` (ns): as
    /// [`FaultSpec::profile`] with `start` and `end` taken to the nearest
    /// nanosecond ([`bus::from_secs`]), the instants at which the plant's
    /// torque switches.
    pub fn profile_at(&self, t: bus::Time) -> f64 {
        if !self.active_at(t) {
            return 0.0;
        }
        match self.ramp {
            Some(k) => 1.0 - (-k * (bus::secs(t) - self.onset()).max(0.0)).exp(),
            None => 1.0,
        }
    }

    /// Whether the fault is active at instant `t` (ns), its `start` and
    /// `end` taken to the nearest nanosecond.
    pub fn active_at(&self, t: bus::Time) -> bool {
        t >= bus::from_secs(self.onset()) && self.end.is_none_or(|e| t < bus::from_secs(e))
    }

    /// Whether the fault is active at `t`.
    pub fn active(&self, t: f64) -> bool {
        t >= self.onset() && self.end.is_none_or(|e| t < e)
    }

    /// The effects it has, joined by `+` (e.g. `loss`, `bias+bias_amplitude`,
    /// `latency+jitter`): the `kind` column of `faults.csv`.
    pub fn kind(&self) -> String {
        let v: Vec<&str> = EFFECTS.iter().zip(self.numbers()).filter(|(e, v)| v.is_some() && !e.parameter).map(|(e, _)| e.key).collect();
        if v.is_empty() { "none".into() } else { v.join("+") }
    }

    /// A short description for the summary.
    pub fn describe(&self) -> String {
        let mut parts: Vec<String> = EFFECTS.iter().zip(self.shown()).filter_map(|(e, v)| Some(format!("{}={}", e.key, v?))).collect();
        if let Some(k) = self.ramp {
            parts.push(format!("ramp={k}"));
        }
        let joint = self.joint.map_or("all joints".to_string(), |j| format!("joint {j}"));
        format!("{} {} {}", self.target.name(), joint, parts.join(" "))
    }

    /// Checks ranges and kinds for a robot of `dof` joints; errors name the field.
    pub fn validate(&self, dof: usize) -> Result<(), FieldError> {
        let e = |f: &str, m: String| Err(FieldError::new(f, m));
        if let Some(j) = self.joint
            && (j == 0 || j > dof)
        {
            return e("joint", format!("joint {j} does not exist (the robot has joints 1..={dof})"));
        }
        for (f, v) in [("start", self.start), ("ramp", self.ramp), ("end", self.end)] {
            if let Some(x) = v
                && !x.is_finite()
            {
                return e(f, format!("must be a finite number, got {x}"));
            }
        }
        let numbers = self.numbers();
        for (fx, v) in EFFECTS.iter().zip(numbers) {
            let Some(x) = v else { continue };
            let f = fx.key;
            if !x.is_finite() {
                return e(f, format!("must be a finite number, got {x}"));
            }
            match fx.range {
                Range::Any => {}
                Range::Unit if !(0.0..=1.0).contains(&x) => return e(f, format!("must be in [0, 1], got {x}")),
                Range::Positive if x <= 0.0 => return e(f, format!("must be > 0, got {x}")),
                Range::NonNegative if x < 0.0 => return e(f, format!("must be ≥ 0, got {x}")),
                Range::Delay if !(0.0..=MAX_LINK_DELAY_S).contains(&x) => {
                    return e(f, format!("must be in [0, {MAX_LINK_DELAY_S}] s, got {x} s"));
                }
                _ => {}
            }
        }
        if self.onset() < 0.0 {
            return e("start", format!("must be ≥ 0, got {}", self.onset()));
        }
        if let Some(end) = self.end
            && end <= self.onset()
        {
            return e("end", format!("must be after start ({} ≤ {})", end, self.onset()));
        }
        if let Some(k) = self.ramp
            && k <= 0.0
        {
            return e("ramp", format!("κ must be > 0, got {k}"));
        }
        let given = |key: &str| EFFECTS.iter().zip(numbers).any(|(fx, v)| fx.key == key && v.is_some());
        if EFFECTS.iter().zip(numbers).any(|(fx, v)| v.is_some() && !fx.targets.contains(&self.target))
            || (self.target == Target::Link && self.joint.is_some())
        {
            let takes: Vec<&str> = EFFECTS.iter().filter(|fx| fx.targets.contains(&self.target)).map(|fx| fx.key).collect();
            let on = if self.target == Target::Link { ", on no joint" } else { "" };
            return e("target", format!("{} faults take {}{on}", self.target.name(), takes.join(", ")));
        }
        if !EFFECTS.iter().zip(numbers).any(|(fx, v)| v.is_some() && !fx.parameter) {
            return e("target", "the fault has no effect: give at least one of its values".into());
        }
        if given("stuck") && self.total {
            return e("stuck", "stuck and total contradict each other".into());
        }
        if self.fixes_torque() {
            let fixer = if self.total { "total" } else { "stuck" };
            if let Some((fx, _)) = EFFECTS.iter().zip(numbers).find(|(fx, v)| v.is_some() && fx.key != "stuck" && fx.key != "total") {
                let f = fx.key;
                return e(f, format!("{fixer} fixes the torque, so {f} would have no effect (give it in a fault of its own)"));
            }
        }
        Ok(())
    }

    /// Whether it replaces the actuator's torque (stuck or total).
    fn fixes_torque(&self) -> bool {
        self.target == Target::Actuator && (self.stuck.is_some() || self.total)
    }

    /// The bias term `f(t)` of an actuator fault (N·m).
    pub fn bias_at(&self, t: f64) -> f64 {
        self.bias.unwrap_or(0.0) + self.bias_amplitude.unwrap_or(0.0) * (self.bias_omega.unwrap_or(0.0) * t).sin()
    }
}

/// The actuator faults acting on one joint at one instant, composed in the
/// physical order of the module docs whatever their order in the scenario:
/// `τa = fixed` if a stuck or total fault is active, else
/// `clamp(δ(τ)·Π(1 − β_i·loss_i), ±min saturation) + Σ β_i·f_i(t)`, with
/// the deadband `δ(τ) = 0` if `|τ| < max d_i`, else `τ`.
/// Products and sums are accumulated pairwise-symmetrically, so two faults
/// give the same bits in either order.
#[derive(Clone, Copy, Debug)]
pub struct Composition {
    /// `Π(1 − β_i·loss_i) − 1`.
    gain_minus_one: f64,
    loss: bool,
    limit: f64,
    /// The widest deadband (0: none).
    deadband: f64,
    add: f64,
    bias: bool,
    fixed: Option<f64>,
}

impl Default for Composition {
    fn default() -> Self {
        Composition { gain_minus_one: 0.0, loss: false, limit: f64::INFINITY, deadband: 0.0, add: 0.0, bias: false, fixed: None }
    }
}

impl Composition {
    /// Adds actuator fault `f`, active at `t`.
    pub fn add(&mut self, f: &FaultSpec, t: f64) {
        self.add_with(f, f.profile(t), t);
    }

    /// Adds actuator fault `f` at the drive at instant `t` (ns,
    /// [`FaultSpec::profile_at`]).
    pub fn add_at(&mut self, f: &FaultSpec, t: bus::Time) {
        self.add_with(f, f.profile_at(t), bus::secs(t));
    }

    fn add_with(&mut self, f: &FaultSpec, b: f64, t: f64) {
        if f.total {
            self.fixed = Some(0.0);
        } else if let Some(s) = f.stuck {
            self.fixed = Some(s);
        }
        if let Some(l) = f.loss {
            let rho = 1.0 - l;
            let x = b * (rho - 1.0);
            // (1 + m)(1 + x) − 1, exact for the first factor.
            let m = self.gain_minus_one;
            self.gain_minus_one = (m + x) + m * x;
            self.loss = true;
        }
        if let Some(s) = f.saturation {
            self.limit = self.limit.min(s);
        }
        if let Some(d) = f.deadband {
            self.deadband = self.deadband.max(d);
        }
        if f.bias.is_some() || f.bias_amplitude.is_some() {
            self.add += b * f.bias_at(t);
            self.bias = true;
        }
    }

    /// The torque delivered for the command `tau`.
    pub fn apply(&self, tau: f64) -> f64 {
        if let Some(v) = self.fixed {
            return v;
        }
        let mut out = if tau.abs() < self.deadband { 0.0 } else { tau };
        if self.loss {
            out += self.gain_minus_one * out;
        }
        if self.limit.is_finite() {
            out = out.clamp(-self.limit, self.limit);
        }
        if self.bias {
            out += self.add;
        }
        out
    }
}

/// Two faults contradict each other when both act on the same joint of
/// the actuator at overlapping times and each fixes the torque (stuck or
/// total loss) differently.
pub fn contradiction(a: &FaultSpec, b: &FaultSpec) -> bool {
    if !(a.fixes_torque() && b.fixes_torque()) {
        return false;
    }
    let same_joint = a.joint.is_none() || b.joint.is_none() || a.joint == b.joint;
    let overlap = a.onset() < b.end.unwrap_or(f64::INFINITY) && b.onset() < a.end.unwrap_or(f64::INFINITY);
    same_joint && overlap && (a.stuck != b.stuck || a.total != b.total)
}
