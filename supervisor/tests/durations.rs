//! Durations as scenario files and run directories carry them: a number
//! (integer or float, TOML or JSON) or a string with a unit, refused with a
//! message saying what a duration is; written back as seconds; rounded to
//! the nanosecond; an unknown unit named, a bad number not taken for one.

use supervisor::units::{Secs, parse_secs};

#[test]
fn a_duration_is_a_number_of_seconds_or_a_string_in_toml_and_json() {
    #[derive(serde::Deserialize)]
    struct D {
        d: Secs,
    }
    let toml = |v: &str| toml::from_str::<D>(&format!("d = {v}")).map(|d| d.d.0).map_err(|e| e.to_string());
    // TOML: an integer (i64), a float, a string with a unit.
    assert_eq!(toml("2"), Ok(2.0));
    assert_eq!(toml("-3"), Ok(-3.0));
    assert_eq!(toml("0.25"), Ok(0.25));
    assert_eq!(toml("\"250ms\""), Ok(0.25));
    // JSON: a non-negative integer is a u64 to serde, a negative one an i64.
    let json = |v: &str| serde_json::from_str::<Secs>(v).map(|s| s.0).map_err(|e| e.to_string());
    assert_eq!(json("7"), Ok(7.0));
    assert_eq!(json("-7"), Ok(-7.0));
    assert_eq!(json("1.5e-3"), Ok(1.5e-3));
    assert_eq!(json("\"2min\""), Ok(120.0));
    // Anything else is refused saying what a duration is.
    for bad in ["true", "[1]"] {
        let e = json(bad).unwrap_err();
        assert!(e.contains("a duration: seconds as a number, or a string"), "{bad}: {e}");
    }
    let e = json("\"3 h\"").unwrap_err();
    assert!(e.contains("unknown time unit \"h\""), "{e}");
    // Written back as the number of seconds.
    assert_eq!(serde_json::to_string(&Secs(0.25)).unwrap(), "0.25");
    assert_eq!(serde_json::to_string(&Secs(-60.0)).unwrap(), "-60.0");
}

#[test]
fn nanoseconds_round_to_the_nearest() {
    for (s, ns) in
        [(0.0, 0), (1.0, 1_000_000_000), (1.5e-3, 1_500_000), (2.4e-9, 2), (2.6e-9, 3), (-1e-3, -1_000_000), (60.0, 60_000_000_000)]
    {
        assert_eq!(Secs(s).ns(), ns, "{s} s");
    }
}

#[test]
fn an_unknown_unit_is_named_and_a_bad_number_is_not_a_duration() {
    // A number then letters that are no unit: the letters are named.
    for (s, unit) in [("3 h", "h"), ("2hr", "hr"), ("1.5e-3 sec", "sec"), ("+7 x", "x")] {
        let e = parse_secs(s).unwrap_err();
        assert!(e.starts_with(&format!("unknown time unit {unit:?} in {s:?}")), "{s:?}: {e}");
    }
    // No number before the letters, or a bad number before a unit: not a
    // duration at all.
    for s in ["fast", "ms", "1.2.3ms", "..5s", "e3", "1e", "--1", " "] {
        let e = parse_secs(s).unwrap_err();
        assert!(e.starts_with(&format!("{s:?} is not a duration")), "{s:?}: {e}");
    }
}

/// `str::parse` (what `--set`-style callers use) is `parse_secs`: units,
/// bare seconds and the same refusals.
#[test]
fn a_duration_parses_from_a_string_as_parse_secs_does() {
    for (text, secs) in [("1ms", 1e-3), ("250us", 250e-6), (" 2.5 ", 2.5), ("1min", 60.0)] {
        assert_eq!(text.parse::<Secs>(), Ok(Secs(secs)), "{text}");
    }
    for bad in ["1 parsec", "", "ms"] {
        let e = bad.parse::<Secs>().unwrap_err();
        assert_eq!(e, parse_secs(bad).unwrap_err(), "{bad}");
    }
}
