//! Durations: the parser accepts exactly the strings the JSON Schema's
//! pattern matches (the pattern compiled with the `regex` crate, checked on
//! generated strings), and the value is the number times its unit.

use proptest::prelude::*;
use regex::Regex;
use supervisor::units::parse_secs;

/// The duration string pattern of `cosim schema`, compiled once.
fn schema_pattern() -> &'static Regex {
    static RE: std::sync::OnceLock<Regex> = std::sync::OnceLock::new();
    RE.get_or_init(|| {
        let root = supervisor::scenario::json_schema();
        let any = root["definitions"]["Secs"]["anyOf"].as_array().expect("Secs is a number or a string");
        let pattern = any.iter().find_map(|s| s["pattern"].as_str()).expect("the string branch has a pattern");
        Regex::new(pattern).unwrap()
    })
}

/// The number and the unit of a duration string, split by a regex of our own.
fn parts() -> &'static Regex {
    static RE: std::sync::OnceLock<Regex> = std::sync::OnceLock::new();
    RE.get_or_init(|| Regex::new(r"^[ \t]*([-+0-9.eE]+)[ \t]*([^ \t]*)[ \t]*$").unwrap())
}

/// Seconds per unit, written out here (not taken from the parser).
fn seconds_per(unit: &str) -> f64 {
    match unit {
        "" | "s" => 1.0,
        "ms" => 1e-3,
        "us" | "µs" | "μs" => 1e-6,
        "ns" => 1e-9,
        "min" => 60.0,
        u => panic!("the schema accepted unit {u:?}"),
    }
}

/// Pieces a duration string is made of, and some it must not have.
const PIECES: [&str; 34] = [
    "", " ", "\t", "\n", "+", "-", "0", "1", "7", "25", ".", "..", "e", "E", "e-", "E+", "e3", "s", "ms", "us", "µs", "μs", "ns", "min",
    "m", "mn", "h", "x", "inf", "nan", "NaN", "1_0", "0x1", "١",
];

fn agree(s: &str, re: &Regex) -> Result<(), TestCaseError> {
    let parsed = parse_secs(s);
    prop_assert_eq!(parsed.is_ok(), re.is_match(s), "{:?}: parser {:?}, schema {}", s, parsed, re.is_match(s));
    if let Ok(v) = parsed {
        // The value: the number before the unit (Rust's own f64 parser)
        // times the unit, both split off by a regex of our own.
        let c = parts().captures(s).unwrap();
        let expected = c[1].parse::<f64>().unwrap() * seconds_per(&c[2]);
        prop_assert!(v == expected || (v.is_nan() && expected.is_nan()), "{:?}: {} ≠ {}", s, v, expected);
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 5_000, failure_persistence: None, ..ProptestConfig::default() })]

    /// Strings made of duration pieces: many valid, many nearly so.
    #[test]
    fn parser_accepts_what_the_schema_accepts(pieces in prop::collection::vec(prop::sample::select(&PIECES[..]), 0..7)) {
        agree(&pieces.concat(), schema_pattern())?;
    }

    /// Strings the pattern itself generates: all must parse.
    #[test]
    fn every_string_of_the_pattern_parses(s in r"[ \t]{0,2}[-+]?([0-9]{1,4}(\.[0-9]{0,3})?|\.[0-9]{1,3})([eE][-+]?[0-9]{1,3})?[ \t]{0,2}(s|ms|us|µs|μs|ns|min)?[ \t]{0,2}") {
        prop_assert!(parse_secs(&s).is_ok(), "{:?}: {:?}", s, parse_secs(&s));
        agree(&s, schema_pattern())?;
    }
}

#[test]
fn scientific_notation_and_every_unit() {
    let cases = [
        ("1e-3s", 1e-3),
        ("5e-4", 5e-4),
        ("1E3us", 1e-3),
        ("2.5e1 ms", 0.025),
        (" .5min ", 30.0),
        ("250µs", 250e-6),
        ("250μs", 250e-6),
        ("10ns", 10e-9),
        ("+1.", 1.0),
        ("-2e-3", -2e-3),
    ];
    for (s, v) in cases {
        let got = parse_secs(s).unwrap_or_else(|e| panic!("{s:?}: {e}"));
        assert!((got - v).abs() <= 1e-15 * v.abs(), "{s:?}: {got} ≠ {v}");
    }
    for bad in ["1e", "e3", "1ee3", "inf", "NaN", "1.2.3", "1 e3", "ms", "", "1h"] {
        assert!(parse_secs(bad).is_err(), "{bad:?} accepted");
    }
}

#[test]
fn the_error_lists_every_unit() {
    let e = parse_secs("3 h").unwrap_err();
    assert!(e.contains("\"h\""), "{e}");
    let e2 = parse_secs("fast").unwrap_err();
    for u in ["s", "ms", "us", "µs", "ns", "min"] {
        for msg in [&e, &e2] {
            assert!(msg.split([',', '(', ')', ' ']).any(|w| w == u), "no unit {u} in {msg}");
        }
    }
}

#[test]
fn a_scenario_takes_durations_in_scientific_notation() {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../configs/examples/planar2-ctc.toml")).unwrap();
    let l = supervisor::scenario::load("planar2-ctc.toml", &text, &["timing.period=\"1e-3s\"".into(), "run.duration=\"5e-1\"".into()])
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(l.scenario.timing.period.0, 1e-3);
    assert_eq!(l.scenario.run.duration.0, 0.5);
}
