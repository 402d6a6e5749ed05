//! The JSON Schema of a scenario against the scenarios of configs/: every
//! key any of them uses is a property the schema knows (walked by hand
//! through `$ref`, `allOf` and the `kind`-tagged `oneOf`), and the
//! required tables are the ones a scenario cannot leave out.

use serde_json::Value;

fn resolve<'a>(root: &'a Value, mut s: &'a Value) -> &'a Value {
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

/// The object schema `table` matches: the `oneOf` branch with its `kind`.
fn branch<'a>(root: &'a Value, s: &'a Value, table: &toml::Table) -> Option<&'a Value> {
    let s = resolve(root, s);
    match s.get("oneOf").and_then(Value::as_array) {
        None => Some(s),
        Some(branches) => {
            let kind = table.get("kind")?.as_str()?;
            branches.iter().map(|b| resolve(root, b)).find(|b| b["properties"]["kind"]["const"] == kind)
        }
    }
}

fn walk(root: &Value, s: &Value, table: &toml::Table, path: &str, out: &mut Vec<String>) {
    let Some(s) = branch(root, s, table) else {
        out.push(format!("{path}: no schema branch for kind {:?}", table.get("kind")));
        return;
    };
    for (k, v) in table {
        let p = format!("{path}.{k}");
        // A map (e.g. `locked = { joint = position }`) takes any key.
        let map = s.get("properties").is_none() && s.get("additionalProperties").is_some_and(|a| a.is_object() || a == true);
        if map {
            continue;
        }
        let Some(prop) = s["properties"].get(k) else {
            out.push(p);
            continue;
        };
        let prop = resolve(root, prop);
        match v {
            toml::Value::Table(t) => walk(root, prop, t, &p, out),
            toml::Value::Array(a) if a.iter().all(|x| x.is_table()) && !a.is_empty() => {
                for x in a {
                    walk(root, &prop["items"], x.as_table().unwrap(), &p, out);
                }
            }
            _ => {}
        }
    }
}

fn configs(dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            configs(&p, out);
        } else if p.extension().is_some_and(|x| x == "toml") {
            out.push(p);
        }
    }
}

#[test]
fn every_key_of_every_config_is_in_the_schema() {
    let root = supervisor::scenario::json_schema();
    let mut files = Vec::new();
    configs(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs"), &mut files);
    assert!(files.len() > 20, "configs/ has {} scenarios", files.len());
    let mut unknown = Vec::new();
    for f in &files {
        let t: toml::Table = toml::from_str(&std::fs::read_to_string(f).unwrap()).unwrap();
        walk(&root, &root, &t, &f.display().to_string(), &mut unknown);
    }
    assert!(unknown.is_empty(), "keys the schema does not know: {unknown:#?}");
    // A made-up key is caught by the same walk.
    let t: toml::Table = toml::from_str("[timing]\nperiod = 0.001\nperiodd = 1").unwrap();
    let mut out = Vec::new();
    walk(&root, &root, &t, "x", &mut out);
    assert_eq!(out, ["x.timing.periodd"]);
}

#[test]
fn required_tables_and_tagged_laws() {
    let root = supervisor::scenario::json_schema();
    let mut req: Vec<&str> = root["required"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
    req.sort();
    assert_eq!(req, ["controller", "reference", "robot", "run", "timing"]);
    let laws = resolve(&root, &root["definitions"]["ControllerSpec"])["oneOf"].as_array().unwrap().len();
    assert_eq!(laws, 20, "one schema branch per controller kind");
    // Durations take a number or a string with a unit.
    let secs = &root["definitions"]["Secs"]["anyOf"];
    assert_eq!(secs[0]["type"], "number");
    assert_eq!(secs[1]["type"], "string");
    // Options are absent keys, not nulls (TOML has no null).
    assert!(!root.to_string().contains("\"null\""));
}
