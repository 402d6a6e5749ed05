//! docs/scenario.md: the scenario reference, generated from the JSON Schema
//! of [`supervisor::scenario::json_schema`] (so from the scenario types and
//! their doc comments): every table and key with its type, unit, default,
//! allowed values, whether it is required, and its meaning.

use serde_json::Value;

/// The command that regenerates docs/scenario.md.
pub const REGENERATE: &str = "cargo run --release -- schema --markdown > docs/scenario.md";

/// The scenario reference in Markdown.
pub fn markdown(root: &Value) -> String {
    let mut out = String::new();
    out.push_str("# Scenario reference\n\n");
    out.push_str(&format!(
        "<!-- Generated from the scenario types by `cosim schema --markdown`; do not edit.\n     Regenerate with: {REGENERATE} -->\n\n"
    ));
    out.push_str(
        "A scenario is a TOML file; unknown keys are rejected. The tables marked\n\
         **required** must be present, and inside a table the keys marked **required**\n\
         must be given; every other key has the default shown. `cosim init` writes a\n\
         complete scenario to start from; `cosim schema` prints the JSON Schema this\n\
         page is generated from (for editors, see docs/guide/scenarios.md).\n\n\
         **Per-joint keys** (type *per joint*) take a number, the same on every joint,\n\
         or a list with one value per joint (`kp = 100` or `kp = [100, 80, 60]`); a\n\
         list must have as many values as the robot has joints. Every other number is\n\
         a scalar. **Durations** (type *duration*) are seconds as a number or a string\n\
         with a unit: `0.001`, `\"1ms\"`, `\"250us\"`, `\"10ns\"`, `\"2min\"`.\n\n",
    );
    let top = resolve(root, root);
    let mut tables = props(top);
    // In the order of a scenario file (the schema's maps are sorted).
    let order = crate::scenario_init::TABLES;
    tables.sort_by_key(|(k, _)| order.iter().position(|o| o == k).unwrap_or(order.len()));
    for (name, prop) in tables {
        let required = is_required(top, name);
        section(root, &mut out, name, prop, required, 2, None);
    }
    out
}

/// Follows `$ref` and single-entry `allOf` to the schema itself.
pub(crate) fn resolve<'a>(root: &'a Value, mut s: &'a Value) -> &'a Value {
    loop {
        if let Some(r) = s.get("$ref").and_then(Value::as_str) {
            s = &root["definitions"][r.trim_start_matches("#/definitions/")];
        } else if let Some([one]) = s.get("allOf").and_then(Value::as_array).map(Vec::as_slice) {
            s = one;
        } else {
            return s;
        }
    }
}

/// The name of the definition `s` refers to, if any.
pub(crate) fn ref_name(s: &Value) -> Option<&str> {
    let r = s.get("$ref").or_else(|| s.get("allOf")?.get(0)?.get("$ref"))?;
    r.as_str().map(|r| r.trim_start_matches("#/definitions/"))
}

pub(crate) fn props(s: &Value) -> Vec<(&str, &Value)> {
    s.get("properties").and_then(Value::as_object).map(|m| m.iter().map(|(k, v)| (k.as_str(), v)).collect()).unwrap_or_default()
}

pub(crate) fn is_required(s: &Value, key: &str) -> bool {
    s.get("required").and_then(Value::as_array).is_some_and(|r| r.iter().any(|k| k == key))
}

/// The first sentence or line of a doc comment, on one line.
pub(crate) fn one_line(d: &str) -> String {
    let first = d.split("\n\n").next().unwrap_or(d);
    // A rustdoc link [`x`] reads as `x`.
    first.split_whitespace().collect::<Vec<_>>().join(" ").replace("[`", "`").replace("`]", "`").replace('|', "\\|")
}

pub(crate) fn description<'a>(prop: &'a Value, target: &'a Value) -> &'a str {
    prop.get("description").or_else(|| target.get("description")).and_then(Value::as_str).unwrap_or("")
}

/// The unit a doc comment states as a trailing `(unit)`.
fn unit(d: &str) -> String {
    let d = d.trim_end().trim_end_matches('.');
    if let Some(open) = d.rfind('(')
        && d.ends_with(')')
    {
        let u = &d[open + 1..d.len() - 1];
        let known = ["s", "rad", "rad/s", "rad/s²", "m", "kg", "kg·m²", "N·m", "Hz", "1/s", "m/s²", "N·m·s/rad", "N·m/rad", "1/s²"];
        if known.contains(&u) || (u.len() <= 12 && !u.contains(' ') && u.contains(['/', '·', '²'])) {
            return u.to_string();
        }
    }
    String::new()
}

/// Allowed values of a string enum: `(value, doc)` pairs.
pub(crate) fn allowed(s: &Value) -> Option<Vec<(String, String)>> {
    if let Some(e) = s.get("enum").and_then(Value::as_array) {
        return Some(e.iter().map(|v| (v.as_str().unwrap_or_default().to_string(), String::new())).collect());
    }
    let alts = s.get("oneOf").and_then(Value::as_array)?;
    alts.iter()
        .map(|a| {
            let c = a.get("const").and_then(Value::as_str).or_else(|| a.get("enum")?.get(0)?.as_str())?;
            Some((c.to_string(), a.get("description").and_then(Value::as_str).map(one_line).unwrap_or_default()))
        })
        .collect()
}

pub(crate) fn type_name(root: &Value, prop: &Value) -> String {
    match ref_name(prop) {
        Some("PerJoint") => return "per joint".into(),
        Some("Secs") => return "duration".into(),
        _ => {}
    }
    let s = resolve(root, prop);
    if let Some(vals) = allowed(s) {
        return vals.iter().map(|(v, _)| format!("`\"{v}\"`")).collect::<Vec<_>>().join(" \\| ");
    }
    match s.get("type").and_then(Value::as_str) {
        Some("number") => "number".into(),
        Some("integer") => "integer".into(),
        Some("string") => "string".into(),
        Some("boolean") => "boolean".into(),
        Some("object") => "table".into(),
        Some("array") => {
            let items = &s["items"];
            let inner = resolve(root, items);
            if inner.get("type").and_then(Value::as_str) == Some("object") || inner.get("oneOf").is_some() {
                return "array of tables".into();
            }
            let it = type_name(root, items);
            // A list of lists, e.g. `[[lo, hi], …]`: "list of (2 numbers)".
            let it = if it.ends_with('s') { format!("({it})") } else { format!("{it}s") };
            match (s.get("minItems"), s.get("maxItems")) {
                (Some(a), Some(b)) if a == b => format!("{a} {it}"),
                _ => format!("list of {it}"),
            }
        }
        _ if s.get("oneOf").is_some() => "table (by `kind`)".into(),
        _ => "value".into(),
    }
}

pub(crate) fn is_table(root: &Value, prop: &Value) -> bool {
    let s = resolve(root, prop);
    s.get("type").and_then(Value::as_str) == Some("object") || (s.get("oneOf").is_some() && allowed(s).is_none())
}

pub(crate) fn table_items<'a>(root: &'a Value, prop: &'a Value) -> Option<&'a Value> {
    let s = resolve(root, prop);
    if s.get("type").and_then(Value::as_str) != Some("array") {
        return None;
    }
    is_table(root, &s["items"]).then(|| &s["items"])
}

fn default_text(v: &Value) -> String {
    match v {
        Value::Object(m) if m.is_empty() => "empty".into(),
        Value::Array(a) if a.is_empty() => "`[]`".into(),
        Value::Object(_) => "see below".into(),
        v => {
            let t = toml_like(v);
            if t.len() > 60 { "see the spec".into() } else { format!("`{t}`") }
        }
    }
}

/// A JSON value written as TOML would write it.
pub fn toml_like(v: &Value) -> String {
    match v {
        Value::String(s) => format!("{s:?}"),
        Value::Number(n) => {
            let f = n.as_f64().unwrap_or_default();
            if n.is_f64() && f.fract() == 0.0 && f.abs() < 1e15 { format!("{f:.1}") } else { n.to_string() }
        }
        Value::Array(a) => format!("[{}]", a.iter().map(toml_like).collect::<Vec<_>>().join(", ")),
        Value::Bool(b) => b.to_string(),
        Value::Object(m) => {
            format!("{{ {} }}", m.iter().map(|(k, v)| format!("{k} = {}", toml_like(v))).collect::<Vec<_>>().join(", "))
        }
        Value::Null => String::new(),
    }
}

/// One table (`[name]`, or `[[name]]` for an array of tables) and the tables below it.
fn section(root: &Value, out: &mut String, path: &str, prop: &Value, required: bool, level: usize, inherited: Option<&Value>) {
    let defaults = prop.get("default").or(inherited);
    let (target, array) = match table_items(root, prop) {
        Some(items) => (resolve(root, items), true),
        None if is_table(root, prop) => (resolve(root, prop), false),
        None => return,
    };
    let hashes = "#".repeat(level.min(6));
    let head = if array { format!("[[{path}]]") } else { format!("[{path}]") };
    let need = if required { " — required" } else { "" };
    out.push_str(&format!("{hashes} `{head}`{need}\n\n"));
    let d = description(prop, target);
    if !d.is_empty() {
        out.push_str(&format!("{}\n\n", d.trim()));
    }
    if array {
        out.push_str("An array of tables: repeat the header once per entry (none by default).\n\n");
    }
    match target.get("oneOf").and_then(Value::as_array) {
        Some(kinds) => {
            let names: Vec<String> = kinds
                .iter()
                .filter_map(|k| resolve(root, k)["properties"]["kind"]["const"].as_str().map(|c| format!("`\"{c}\"`")))
                .collect();
            let default_kind = prop.get("default").and_then(|d| d.get("kind")).and_then(Value::as_str);
            out.push_str(&format!(
                "Selected by `kind` = {}{}; each kind has its own keys.\n\n",
                names.join(" \\| "),
                default_kind.map(|k| format!(" (default `\"{k}\"`)")).unwrap_or_else(|| " (required)".into())
            ));
            for k in kinds {
                let k = resolve(root, k);
                let Some(c) = k["properties"]["kind"]["const"].as_str() else { continue };
                out.push_str(&format!("{hashes}# `kind = \"{c}\"`\n\n"));
                if let Some(d) = k.get("description").and_then(Value::as_str) {
                    out.push_str(&format!("{}\n\n", d.trim()));
                }
                keys(root, out, path, k, level + 1, None);
            }
        }
        None => keys(root, out, path, target, level, defaults.filter(|_| !array)),
    }
}

/// The key table of one object schema, then its sub-tables.
fn keys(root: &Value, out: &mut String, path: &str, s: &Value, level: usize, defaults: Option<&Value>) {
    let ps: Vec<_> = props(s).into_iter().filter(|(k, _)| *k != "kind").collect();
    let (subs, plain): (Vec<_>, Vec<_>) = ps.into_iter().partition(|(_, p)| is_table(root, p) || table_items(root, p).is_some());
    if !plain.is_empty() {
        out.push_str("| key | type | unit | default | meaning |\n| --- | --- | --- | --- | --- |\n");
        for (k, p) in &plain {
            let target = resolve(root, p);
            let d = description(p, target);
            let default = if is_required(s, k) {
                "**required**".to_string()
            } else {
                match p.get("x-default-text").and_then(Value::as_str) {
                    Some(text) => text.to_string(),
                    None => p.get("default").or_else(|| defaults?.get(k)).map(default_text).unwrap_or_else(|| "absent".into()),
                }
            };
            let mut meaning = one_line(d);
            if let Some(vals) = allowed(target).filter(|v| v.iter().any(|(_, d)| !d.is_empty())) {
                let list: Vec<String> = vals.iter().map(|(v, d)| format!("`{v}`: {}", d.trim_end_matches('.'))).collect();
                meaning = format!("{meaning} {}.", list.join("; ").replace('|', "\\|"));
            }
            let ty = type_name(root, p);
            let u = if ty == "duration" && unit(d).is_empty() { "s".to_string() } else { unit(d) };
            out.push_str(&format!("| `{k}` | {ty} | {u} | {default} | {meaning} |\n"));
        }
        out.push('\n');
    }
    for (k, p) in subs {
        section(root, out, &format!("{path}.{k}"), p, is_required(s, k), level + 1, defaults.and_then(|d| d.get(k)));
    }
}
