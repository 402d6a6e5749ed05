//! An FMU opened for one part of the graph (`[plant.fmu]`, `[drive.fmu]`,
//! `[controller] kind = "fmu"`):
//! its variables looked up by name, joint by joint, with their causality
//! and (where the FMU declares one) their unit checked, and its parameters
//! set before initialisation. Errors name the scenario key and the file.

use std::collections::BTreeMap;
use std::path::Path;

use plant::FieldError;
use plant::fmu_interface::FmuInterface;

/// One variable per joint, under the key `key` of the FMU's table.
pub struct Group<'a> {
    /// The key naming the variables (`inputs`, `torques`, …).
    pub key: &'static str,
    /// The names the scenario gives; empty: `prefix1` … `prefixN`.
    pub given: &'a [String],
    /// The default names' prefix.
    pub prefix: &'static str,
    /// The unit the variables must have, if they declare one; empty: any.
    pub unit: &'static str,
    /// Input or output.
    pub causality: fmi::Causality,
    /// Default names the FMU lacks leave the group out, instead of an error.
    pub optional: bool,
}

impl<'a> Group<'a> {
    /// A group the FMU must have.
    pub fn required(key: &'static str, given: &'a [String], prefix: &'static str, unit: &'static str, causality: fmi::Causality) -> Self {
        Group { key, given, prefix, unit, causality, optional: false }
    }

    /// A group the FMU may lack (unless the scenario names its variables).
    pub fn optional(key: &'static str, given: &'a [String], prefix: &'static str, unit: &'static str, causality: fmi::Causality) -> Self {
        Group { optional: true, ..Group::required(key, given, prefix, unit, causality) }
    }
}

/// The value references of a group's variables, joint by joint; `None`: an
/// optional group the FMU does not have.
pub type References<const N: usize> = Option<[u32; N]>;

/// Loads the FMU at `path` with the `interface` the scenario names (none:
/// co-simulation if the FMU offers it, else model exchange), finds each
/// group's variables for `N` joints, sets `parameters` and initialises it
/// at t = 0. `table` is the key of the FMU's table in the scenario
/// (`plant.fmu`, `drive.fmu`, `controller`); an interface the scenario
/// asks for and the FMU lacks is an error of `table.interface`.
pub fn open<const N: usize>(
    table: &str,
    path: &Path,
    interface: Option<FmuInterface>,
    parameters: &BTreeMap<String, f64>,
    groups: &[Group],
) -> Result<(fmi::Fmu, Vec<References<N>>), FieldError> {
    let field = |k: &str| format!("{table}.{k}");
    let file = path.display();
    let asked = interface.is_some();
    let interface = interface.map(|i| match i {
        FmuInterface::CoSimulation => fmi::Interface::CoSimulation,
        FmuInterface::ModelExchange => fmi::Interface::ModelExchange,
    });
    let mut fmu = fmi::Fmu::load_with(path, interface).map_err(|e| {
        let asked = asked && matches!(e.kind, fmi::FmuErrorKind::NoModelExchange | fmi::FmuErrorKind::NoCoSimulation);
        FieldError::new(field(if asked { "interface" } else { "path" }), e.to_string())
    })?;
    let mut found = Vec::with_capacity(groups.len());
    for g in groups {
        let names: Vec<String> = if g.given.is_empty() { (1..=N).map(|j| format!("{}{j}", g.prefix)).collect() } else { g.given.to_vec() };
        if names.len() != N {
            return Err(FieldError::new(field(g.key), format!("{} names for a robot of {N} joints", names.len())));
        }
        if g.optional && g.given.is_empty() && names.iter().any(|n| fmu.description().variable(n).is_none()) {
            found.push(None);
            continue;
        }
        let mut refs = [0u32; N];
        for (j, name) in names.iter().enumerate() {
            let v = fmu
                .description()
                .variable(name)
                .ok_or_else(|| FieldError::new(field(g.key), format!("{file}: no Float64 variable {name}")))?;
            if v.causality != g.causality {
                let what = if g.causality == fmi::Causality::Input { "an input" } else { "an output" };
                return Err(FieldError::new(field(g.key), format!("{file}: {name} is not {what} of the FMU")));
            }
            if let Some(unit) = v.unit.as_deref().filter(|u| !g.unit.is_empty() && *u != g.unit) {
                return Err(FieldError::new(field(g.key), format!("{file}: {name} is in {unit}, not {}", g.unit)));
            }
            refs[j] = v.reference;
        }
        found.push(Some(refs));
    }
    for (name, value) in parameters {
        let key = field(&format!("parameters.{name}"));
        let v = fmu.description().variable(name).ok_or_else(|| FieldError::new(&key, format!("{file}: no Float64 variable {name}")))?;
        if v.causality != fmi::Causality::Parameter {
            return Err(FieldError::new(&key, format!("{file}: {name} is not a parameter of the FMU")));
        }
        let r = v.reference;
        fmu.set(&[r], &[*value]).map_err(|e| FieldError::new(&key, e.to_string()))?;
    }
    fmu.initialize(0.0).map_err(|e| FieldError::new(field("path"), e.to_string()))?;
    Ok((fmu, found))
}
