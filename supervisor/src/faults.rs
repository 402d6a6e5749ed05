//! Faults at the drive/control-PC boundary (docs/ARCHITECTURE.md).
//!
//! An actuator fault on joint i follows docs/papers/003.md §3:
//! `τa = τ + β(t)·[(ρ − 1)·τ + f(t)]` with remaining effectiveness
//! `ρ = 1 − loss` (`loss` is the lost fraction), bias
//! `f(t) = bias + bias_amplitude·sin(bias_omega·t)` and onset profile
//! `β(t) = 1 − exp(−κ(t − start))` (`ramp = κ`) or a step. The ramp scales
//! the magnitude kinds only (loss, bias, sensor bias and noise); the kinds
//! without a magnitude (saturation, stuck, total, quantisation, dropout)
//! act in full whenever the fault is active.
//!
//! Every actuator fault active on a joint composes in one physical order,
//! whatever their order in the scenario ([`Composition`]): the losses act on
//! the command (`τ·Π(1 − β_i·loss_i)`), the saturations clip what the drive
//! delivers (to the smallest limit), the biases add to it (`+ Σ β_i·f_i(t)`),
//! and a stuck or total fault replaces the result (`stuck`, or 0). Sensor
//! faults add a bias, seeded Gaussian noise, quantisation, or drop samples
//! (the last one is held). Link faults add latency or drop commands (the
//! plant holds the last torque).

use serde::{Deserialize, Serialize};

use plant::FieldError;

use crate::units::Secs;

/// Where a fault acts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum Target {
    /// Torque from the controller to the plant.
    Actuator,
    /// Measurement from the plant to the observer.
    Sensor,
    /// The link between control PC and drive.
    Link,
}

/// One `[[fault]]` entry.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FaultSpec {
    /// Actuator, sensor or link.
    pub target: Target,
    /// Joint (1-based); every joint if absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joint: Option<usize>,
    /// Onset (s).
    #[serde(default)]
    pub start: f64,
    /// End (s); never if absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub end: Option<f64>,
    /// Exponential onset rate κ (1/s); a step if absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ramp: Option<f64>,
    /// Actuator: lost fraction of effectiveness, in [0, 1].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub loss: Option<f64>,
    /// Actuator (N·m) or sensor (rad): additive bias.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bias: Option<f64>,
    /// Actuator: amplitude of a sinusoidal bias term (N·m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bias_amplitude: Option<f64>,
    /// Actuator: angular frequency of that term (rad/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bias_omega: Option<f64>,
    /// Actuator: torque stuck at this value (N·m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stuck: Option<f64>,
    /// Actuator: symmetric saturation limit (N·m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub saturation: Option<f64>,
    /// Actuator: total loss (zero torque).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub total: bool,
    /// Sensor: Gaussian noise standard deviation (rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_std: Option<f64>,
    /// Sensor: probability that a sample is dropped (held), in [0, 1].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dropout: Option<f64>,
    /// Sensor: encoder resolution (rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quantization: Option<f64>,
    /// Link: extra input–output latency.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub latency: Option<Secs>,
    /// Link: extra latency drawn uniformly in [0, jitter) each step (seeded).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub jitter: Option<Secs>,
    /// Link: probability that a command is dropped, in [0, 1].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drop: Option<f64>,
}

/// Largest link latency or jitter a fault may add (s): far beyond any
/// control period, small enough that a delay line stays meaningful.
pub const MAX_LINK_DELAY_S: f64 = 10.0;

impl FaultSpec {
    /// An empty fault on `target`.
    pub fn new(target: Target) -> Self {
        FaultSpec {
            target,
            joint: None,
            start: 0.0,
            end: None,
            ramp: None,
            loss: None,
            bias: None,
            bias_amplitude: None,
            bias_omega: None,
            stuck: None,
            saturation: None,
            total: false,
            noise_std: None,
            dropout: None,
            quantization: None,
            latency: None,
            jitter: None,
            drop: None,
        }
    }

    /// Whether the fault acts on joint `j` (0-based).
    pub fn on_joint(&self, j: usize) -> bool {
        self.joint.is_none_or(|k| k == j + 1)
    }

    /// Onset profile β(t) ∈ [0, 1].
    pub fn profile(&self, t: f64) -> f64 {
        if t < self.start || self.end.is_some_and(|e| t >= e) {
            return 0.0;
        }
        match self.ramp {
            Some(k) => 1.0 - (-k * (t - self.start)).exp(),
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
            Some(k) => 1.0 - (-k * (bus::secs(t) - self.start).max(0.0)).exp(),
            None => 1.0,
        }
    }

    /// Whether the fault is active at instant `t` (ns), its `start` and
    /// `end` taken to the nearest nanosecond.
    pub fn active_at(&self, t: bus::Time) -> bool {
        t >= bus::from_secs(self.start) && self.end.is_none_or(|e| t < bus::from_secs(e))
    }

    /// Whether the fault is active at `t`.
    pub fn active(&self, t: f64) -> bool {
        t >= self.start && self.end.is_none_or(|e| t < e)
    }

    /// The effects it has, joined by `+` (e.g. `loss`, `bias+bias_amplitude`,
    /// `latency+jitter`): the `kind` column of `faults.csv`.
    pub fn kind(&self) -> String {
        let set = [
            ("loss", self.loss.is_some()),
            ("bias", self.bias.is_some()),
            ("bias_amplitude", self.bias_amplitude.is_some()),
            ("stuck", self.stuck.is_some()),
            ("saturation", self.saturation.is_some()),
            ("total", self.total),
            ("noise_std", self.noise_std.is_some()),
            ("dropout", self.dropout.is_some()),
            ("quantization", self.quantization.is_some()),
            ("latency", self.latency.is_some()),
            ("jitter", self.jitter.is_some()),
            ("drop", self.drop.is_some()),
        ];
        let v: Vec<&str> = set.iter().filter(|(_, on)| *on).map(|(k, _)| *k).collect();
        if v.is_empty() { "none".into() } else { v.join("+") }
    }

    /// A short description for the summary.
    pub fn describe(&self) -> String {
        let mut parts = Vec::new();
        let mut add = |k: &str, v: Option<String>| {
            if let Some(v) = v {
                parts.push(format!("{k}={v}"));
            }
        };
        add("loss", self.loss.map(|v| v.to_string()));
        add("bias", self.bias.map(|v| v.to_string()));
        add("bias_amplitude", self.bias_amplitude.map(|v| v.to_string()));
        add("bias_omega", self.bias_omega.map(|v| v.to_string()));
        add("stuck", self.stuck.map(|v| v.to_string()));
        add("saturation", self.saturation.map(|v| v.to_string()));
        add("total", self.total.then(|| "true".into()));
        add("noise_std", self.noise_std.map(|v| v.to_string()));
        add("dropout", self.dropout.map(|v| v.to_string()));
        add("quantization", self.quantization.map(|v| v.to_string()));
        add("latency", self.latency.map(|v| format!("{}s", v.0)));
        add("jitter", self.jitter.map(|v| format!("{}s", v.0)));
        add("drop", self.drop.map(|v| v.to_string()));
        add("ramp", self.ramp.map(|v| v.to_string()));
        let joint = self.joint.map_or("all joints".to_string(), |j| format!("joint {j}"));
        format!("{:?} {} {}", self.target, joint, parts.join(" ")).to_lowercase()
    }

    /// Checks ranges and kinds for a robot of `dof` joints; errors name the field.
    pub fn validate(&self, dof: usize) -> Result<(), FieldError> {
        let e = |f: &str, m: String| Err(FieldError::new(f, m));
        if let Some(j) = self.joint
            && (j == 0 || j > dof)
        {
            return e("joint", format!("joint {j} does not exist (the robot has joints 1..={dof})"));
        }
        let all = [
            ("start", Some(self.start)),
            ("loss", self.loss),
            ("bias", self.bias),
            ("bias_amplitude", self.bias_amplitude),
            ("bias_omega", self.bias_omega),
            ("stuck", self.stuck),
            ("saturation", self.saturation),
            ("noise_std", self.noise_std),
            ("dropout", self.dropout),
            ("quantization", self.quantization),
            ("drop", self.drop),
            ("ramp", self.ramp),
            ("end", self.end),
            ("latency", self.latency.map(|s| s.0)),
            ("jitter", self.jitter.map(|s| s.0)),
        ];
        if let Some((f, Some(v))) = all.iter().find(|(_, v)| v.is_some_and(|x| !x.is_finite())) {
            return e(f, format!("must be a finite number, got {v}"));
        }
        for (f, v) in [("latency", self.latency), ("jitter", self.jitter)] {
            if let Some(Secs(x)) = v
                && !(0.0..=MAX_LINK_DELAY_S).contains(&x)
            {
                return e(f, format!("must be in [0, {MAX_LINK_DELAY_S}] s, got {x} s"));
            }
        }
        if self.start < 0.0 {
            return e("start", format!("must be ≥ 0, got {}", self.start));
        }
        if let Some(end) = self.end
            && end <= self.start
        {
            return e("end", format!("must be after start ({} ≤ {})", end, self.start));
        }
        if let Some(k) = self.ramp
            && k <= 0.0
        {
            return e("ramp", format!("κ must be > 0, got {k}"));
        }
        let unit = |f: &str, v: Option<f64>| match v {
            Some(x) if !(0.0..=1.0).contains(&x) => e(f, format!("must be in [0, 1], got {x}")),
            _ => Ok(()),
        };
        unit("loss", self.loss)?;
        unit("dropout", self.dropout)?;
        unit("drop", self.drop)?;
        for (f, v) in [("saturation", self.saturation), ("noise_std", self.noise_std), ("quantization", self.quantization)] {
            if let Some(x) = v
                && (x <= 0.0 && f != "noise_std" || x < 0.0)
            {
                return e(f, format!("must be > 0, got {x}"));
            }
        }
        let actuator =
            self.loss.is_some() || self.bias_amplitude.is_some() || self.stuck.is_some() || self.saturation.is_some() || self.total;
        let sensor = self.noise_std.is_some() || self.dropout.is_some() || self.quantization.is_some();
        let link = self.latency.is_some() || self.jitter.is_some() || self.drop.is_some();
        let (ok, name) = match self.target {
            Target::Actuator => (!sensor && !link, "actuator faults take loss, bias, bias_amplitude, bias_omega, stuck, saturation, total"),
            Target::Sensor => (!actuator && !link, "sensor faults take bias, noise_std, dropout, quantization"),
            Target::Link => (
                !actuator && !sensor && self.bias.is_none() && self.joint.is_none(),
                "link faults take latency, jitter and drop, on no joint",
            ),
        };
        if !ok {
            return e("target", name.into());
        }
        if !(actuator || sensor || link || self.bias.is_some()) {
            return e("target", "the fault has no effect: give at least one of its values".into());
        }
        if self.stuck.is_some() && self.total {
            return e("stuck", "stuck and total contradict each other".into());
        }
        if self.stuck.is_some() || self.total {
            let fixer = if self.total { "total" } else { "stuck" };
            for (f, given) in [
                ("loss", self.loss.is_some()),
                ("bias", self.bias.is_some()),
                ("bias_amplitude", self.bias_amplitude.is_some()),
                ("bias_omega", self.bias_omega.is_some()),
                ("saturation", self.saturation.is_some()),
            ] {
                if given {
                    return e(f, format!("{fixer} fixes the torque, so {f} would have no effect (give it in a fault of its own)"));
                }
            }
        }
        for (f, v) in [("latency", self.latency), ("jitter", self.jitter)] {
            if let Some(l) = v
                && l.0 < 0.0
            {
                return e(f, format!("must be ≥ 0, got {}", l.0));
            }
        }
        Ok(())
    }

    /// The bias term `f(t)` of an actuator fault (N·m).
    pub fn bias_at(&self, t: f64) -> f64 {
        self.bias.unwrap_or(0.0) + self.bias_amplitude.unwrap_or(0.0) * (self.bias_omega.unwrap_or(0.0) * t).sin()
    }
}

/// The actuator faults acting on one joint at one instant, composed in the
/// physical order of the module docs whatever their order in the scenario:
/// `τa = fixed` if a stuck or total fault is active, else
/// `clamp(τ·Π(1 − β_i·loss_i), ±min saturation) + Σ β_i·f_i(t)`.
/// Products and sums are accumulated pairwise-symmetrically, so two faults
/// give the same bits in either order.
#[derive(Clone, Copy, Debug)]
pub struct Composition {
    /// `Π(1 − β_i·loss_i) − 1`.
    gain_minus_one: f64,
    loss: bool,
    limit: f64,
    add: f64,
    bias: bool,
    fixed: Option<f64>,
}

impl Default for Composition {
    fn default() -> Self {
        Composition { gain_minus_one: 0.0, loss: false, limit: f64::INFINITY, add: 0.0, bias: false, fixed: None }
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
        let mut out = tau;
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
    let fixes = |f: &FaultSpec| f.target == Target::Actuator && (f.stuck.is_some() || f.total);
    if !(fixes(a) && fixes(b)) {
        return false;
    }
    let same_joint = a.joint.is_none() || b.joint.is_none() || a.joint == b.joint;
    let overlap = a.start < b.end.unwrap_or(f64::INFINITY) && b.start < a.end.unwrap_or(f64::INFINITY);
    same_joint && overlap && (a.stuck != b.stuck || a.total != b.total)
}
