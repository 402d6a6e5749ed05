//! Faults at the drive/control-PC boundary (docs/ARCHITECTURE.md).
//!
//! An actuator fault on joint i follows docs/papers/003.md §3:
//! `τa = τ + β(t)·[(ρ − 1)·τ + f(t)]` with remaining effectiveness
//! `ρ = 1 − loss`, bias `f(t) = bias + bias_amplitude·sin(bias_omega·t)` and
//! onset profile `β(t) = 1 − exp(−κ(t − start))` (`ramp = κ`) or a step.
//! `stuck` drives the torque to a constant, `total` removes it, `saturation`
//! clips it. Sensor faults add a bias, seeded Gaussian noise, quantisation,
//! or drop samples (the last one is held). Link faults add latency or drop
//! commands (the plant holds the last torque).

use serde::{Deserialize, Serialize};

use plant::FieldError;

use crate::units::Secs;

/// Where a fault acts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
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
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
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

    /// Whether the fault is active at `t`.
    pub fn active(&self, t: f64) -> bool {
        t >= self.start && self.end.is_none_or(|e| t < e)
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
        let finite = |v: Option<f64>| v.is_none_or(f64::is_finite);
        let all = [
            self.loss,
            self.bias,
            self.bias_amplitude,
            self.bias_omega,
            self.stuck,
            self.saturation,
            self.noise_std,
            self.dropout,
            self.quantization,
            self.drop,
            self.ramp,
            self.end,
            self.latency.map(|s| s.0),
            self.jitter.map(|s| s.0),
        ];
        if !self.start.is_finite() || !all.iter().all(|v| finite(*v)) {
            return e("start", "every fault value must be a finite number".into());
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
        for (f, v) in [("latency", self.latency), ("jitter", self.jitter)] {
            if let Some(l) = v
                && l.0 < 0.0
            {
                return e(f, format!("must be ≥ 0, got {}", l.0));
            }
        }
        Ok(())
    }

    /// Applies this actuator fault to torque `tau` of joint `j` at `t`.
    pub fn actuate(&self, t: f64, tau: f64) -> f64 {
        let b = self.profile(t);
        if b == 0.0 {
            return tau;
        }
        let mut out = tau;
        if self.total {
            out *= 1.0 - b;
        } else if let Some(s) = self.stuck {
            out += b * (s - out);
        } else {
            let rho = 1.0 - self.loss.unwrap_or(0.0);
            let f = self.bias.unwrap_or(0.0) + self.bias_amplitude.unwrap_or(0.0) * (self.bias_omega.unwrap_or(0.0) * t).sin();
            out += b * ((rho - 1.0) * out + f);
        }
        if let Some(lim) = self.saturation {
            out = out.clamp(-lim, lim);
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
