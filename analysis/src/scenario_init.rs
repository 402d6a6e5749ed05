//! `cosim init`: a complete, commented scenario written from a resolved
//! scenario and the JSON Schema of [`supervisor::scenario::json_schema`].
//! Every key of every table is either set (to the scenario's value, the
//! default when the caller did not choose one) or commented out with its
//! default, each under its one-line meaning from the schema.

use serde_json::Value;

use crate::scenario_doc::{allowed, description, is_table, one_line, props, resolve, table_items, toml_like, type_name};

/// The order of the tables in a scenario file.
pub const TABLES: [&str; 14] = [
    "run",
    "timing",
    "robot",
    "initial",
    "uncertainty",
    "friction",
    "disturbance",
    "reference",
    "observer",
    "controller",
    "fault",
    "recording",
    "metrics",
    "safety",
];

/// What a key the scenario leaves out amounts to, by dotted path, where
/// the schema has no default: `Some(value)` is written commented out (so
/// that uncommenting it changes nothing), `None` leaves the key out (an
/// alternative to a key that is written).
pub type Absent = std::collections::BTreeMap<String, Option<toml::Value>>;

/// The commented scenario text of `scenario` under the schema `root`,
/// opened by the comment lines `header`; `absent` gives the effective
/// values of keys without a schema default.
pub fn template(root: &Value, scenario: &supervisor::scenario::Scenario, absent: &Absent, header: &[String]) -> String {
    let model = scenario.robot.model;
    let scenario = toml::Value::try_from(scenario).unwrap_or_else(|_| toml::Value::Table(toml::Table::new()));
    let mut out = String::new();
    for h in header {
        out.push_str(&format!("# {h}\n"));
    }
    let top = resolve(root, root);
    for name in TABLES {
        let Some(prop) = top["properties"].get(name) else { continue };
        let w = Writer { root, model, absent, commented: false };
        w.section(&mut out, name, prop, scenario.get(name), prop.get("default"));
    }
    out
}

struct Writer<'a> {
    root: &'a Value,
    /// The robot's model: `[robot]` keys of other models are left out.
    model: plant::config::ModelName,
    absent: &'a Absent,
    commented: bool,
}

impl Writer<'_> {
    fn line(&self, out: &mut String, text: &str) {
        if self.commented {
            out.push_str("# ");
        }
        out.push_str(text);
        out.push('\n');
    }

    /// `[path]` (or `[[path]]`) with its keys and the tables below it.
    fn section(&self, out: &mut String, path: &str, prop: &Value, val: Option<&toml::Value>, defaults: Option<&Value>) {
        let root = self.root;
        if let Some(items) = table_items(root, prop) {
            let target = resolve(root, items);
            let entries = val.and_then(toml::Value::as_array).map(Vec::as_slice).unwrap_or_default();
            let w = Writer { commented: self.commented || entries.is_empty(), ..*self };
            out.push('\n');
            comment(out, description(prop, target));
            if entries.is_empty() {
                out.push_str("# (none by default; one such table per entry)\n");
                w.line(out, &format!("[[{path}]]"));
                w.keys(out, path, target, None, None);
            }
            for e in entries {
                w.line(out, &format!("[[{path}]]"));
                w.keys(out, path, target, Some(e), None);
            }
            return;
        }
        let target = resolve(root, prop);
        let present = val.is_some_and(toml::Value::is_table);
        let w = Writer { commented: self.commented || !present, ..*self };
        out.push('\n');
        comment(out, description(prop, target));
        w.line(out, &format!("[{path}]"));
        match target.get("oneOf").and_then(Value::as_array) {
            Some(kinds) => {
                let kind_of = |k: &Value| resolve(root, k)["properties"]["kind"]["const"].as_str().map(str::to_string);
                let names: Vec<String> = kinds.iter().filter_map(kind_of).collect();
                let chosen = val.and_then(|v| v.get("kind")).and_then(toml::Value::as_str).map(str::to_string);
                let chosen = chosen
                    .or_else(|| defaults.and_then(|d| d.get("kind")).and_then(Value::as_str).map(str::to_string))
                    .unwrap_or_else(|| names[0].clone());
                let Some(variant) = kinds.iter().find(|k| kind_of(k).as_deref() == Some(chosen.as_str())) else { return };
                let variant = resolve(root, variant);
                out.push_str(&format!("# kind: {}\n", names.join(" | ")));
                if let Some(d) = variant.get("description").and_then(Value::as_str) {
                    out.push_str(&format!("# {chosen}: {}\n", one_line(d)));
                }
                w.line(out, &format!("kind = {chosen:?}"));
                w.keys(out, path, variant, val, None);
            }
            None => w.keys(out, path, target, val, defaults),
        }
    }

    /// The plain keys of object schema `s`, then its sub-tables.
    fn keys(&self, out: &mut String, path: &str, s: &Value, val: Option<&toml::Value>, defaults: Option<&Value>) {
        let root = self.root;
        let ps: Vec<_> = props(s).into_iter().filter(|(k, _)| *k != "kind" && (path != "robot" || self.model.takes(k))).collect();
        let (subs, plain): (Vec<_>, Vec<_>) = ps.into_iter().partition(|(k, p)| {
            let as_value = val.and_then(|v| v.get(*k)).is_some_and(|v| !v.is_table() && !is_array_of_tables(v));
            // A map (e.g. joint name → value) is written inline.
            let t = resolve(root, p);
            let map = t.get("properties").is_none() && t.get("oneOf").is_none() && t.get("type").and_then(Value::as_str) == Some("object");
            (is_table(root, p) || table_items(root, p).is_some()) && !as_value && !map
        });
        for (k, p) in &plain {
            let d = one_line(description(p, resolve(root, p)));
            let d = d.replace("\\|", "|");
            let default = p.get("default").or_else(|| defaults?.get(*k));
            match val.and_then(|v| v.get(*k)) {
                Some(v) => {
                    comment(out, &d);
                    self.line(out, &format!("{k} = {}", inline(v)));
                }
                None => {
                    let (text, note) = match (default, self.absent.get(&format!("{path}.{k}"))) {
                        (_, Some(None)) => continue,
                        (_, Some(Some(v))) => (inline(v), ""),
                        (Some(v), None) => (toml_like(v), ""),
                        (None, None) => (placeholder(root, p), " (absent by default)"),
                    };
                    comment(out, &format!("{d}{note}"));
                    out.push_str(&format!("# {k} = {text}\n"));
                }
            }
        }
        for (k, p) in subs {
            let sub_val = val.and_then(|v| v.get(k));
            if sub_val.is_none() && matches!(self.absent.get(&format!("{path}.{k}")), Some(None)) {
                continue;
            }
            let sub_defaults = p.get("default").or_else(|| defaults?.get(k));
            self.section(out, &format!("{path}.{k}"), p, sub_val, sub_defaults);
        }
    }
}

fn is_array_of_tables(v: &toml::Value) -> bool {
    v.as_array().is_some_and(|a| !a.is_empty() && a.iter().all(toml::Value::is_table))
}

/// A TOML value on one line.
fn inline(v: &toml::Value) -> String {
    let mut doc = toml_edit::DocumentMut::new();
    let t = toml::Table::from_iter([("v".to_string(), v.clone())]);
    let text = toml::to_string(&t).unwrap_or_default();
    if let Ok(d) = text.parse::<toml_edit::DocumentMut>() {
        doc = d;
    }
    match doc.get("v").and_then(|i| i.clone().into_value().ok()) {
        Some(mut v) => {
            v.decor_mut().clear();
            v.to_string()
        }
        None => v.to_string(),
    }
}

/// An example value for a key without a default.
fn placeholder(root: &Value, p: &Value) -> String {
    let s = resolve(root, p);
    if let Some(vals) = allowed(s) {
        return vals.first().map(|(v, _)| format!("{v:?}")).unwrap_or_default();
    }
    match type_name(root, p).as_str() {
        "per joint" | "number" => "0.0".into(),
        "duration" => "\"0ms\"".into(),
        "integer" => "1".into(),
        "string" => "\"\"".into(),
        "boolean" => "false".into(),
        "table" => "{}".into(),
        _ => "[]".into(),
    }
}

/// `d` as comment lines (its first paragraph), rustdoc links
/// (`` [`Name`] ``) written as plain code.
fn comment(out: &mut String, d: &str) {
    let d = d.replace("[`", "`").replace("`]", "`");
    let first = d.split("\n\n").next().unwrap_or(&d).trim();
    if first.is_empty() {
        return;
    }
    let words: Vec<&str> = first.split_whitespace().collect();
    let mut line = String::from("#");
    for w in words {
        if line.len() + w.len() > 78 {
            out.push_str(&line);
            out.push('\n');
            line = String::from("#");
        }
        line.push(' ');
        line.push_str(w);
    }
    out.push_str(&line);
    out.push('\n');
}
