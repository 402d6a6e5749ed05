//! What a scenario error says: a missing required table is named with the
//! keys it needs, and an error in a `--set` names the override, not a line.

use supervisor::scenario::load;

const GOOD: &str = include_str!("../../configs/examples/puma560-ctc.toml");

fn without_table(text: &str, table: &str) -> String {
    let mut out = String::new();
    let mut skip = false;
    for line in text.lines() {
        if line.starts_with('[') {
            skip = line.trim() == format!("[{table}]");
        }
        if !skip {
            out.push_str(line);
            out.push('\n');
        }
    }
    out
}

#[test]
fn a_missing_table_is_named_with_its_required_keys() {
    assert!(load("s.toml", GOOD, &[]).is_ok());
    let e = load("s.toml", &without_table(GOOD, "timing"), &[]).unwrap_err().to_string();
    assert!(e.contains("missing table [timing] (required: period)"), "{e}");
    let e = load("s.toml", &without_table(GOOD, "run"), &[]).unwrap_err().to_string();
    assert!(e.contains("missing table [run] (required: name, duration)"), "{e}");
}

#[test]
fn an_error_in_a_set_names_the_set() {
    let e = load("s.toml", GOOD, &["controller.kp=[1,2]".into()]).unwrap_err();
    assert_eq!(e.error.line, None, "{e}");
    assert!(e.to_string().contains("--set controller.kp=[1,2]: "), "{e}");
    let e = load("s.toml", GOOD, &["timing.period=\"fast\"".into()]).unwrap_err();
    assert!(e.to_string().contains("--set timing.period=\"fast\": "), "{e}");
    assert_eq!(e.error.line, None);
    // The same mistake in the file points at its line.
    let text = GOOD.replacen("period = \"1ms\"", "period = \"fast\"", 1);
    let e = load("s.toml", &text, &[]).unwrap_err();
    assert!(e.error.line.is_some() && !e.to_string().contains("--set"), "{e}");
}
