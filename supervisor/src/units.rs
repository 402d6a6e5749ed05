//! Durations written as seconds (`0.001`, `5e-4`) or with a unit (`"1ms"`,
//! `"250us"`, `"1e-3s"`). One grammar, written twice: [`parse_secs`] and the
//! JSON Schema's [`PATTERN`], so an editor and `cosim check` agree.

use serde::de::{self, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// A duration in seconds.
#[derive(Clone, Copy, Debug, PartialEq, PartialOrd, Default, bincode::Encode, bincode::Decode)]
pub struct Secs(pub f64);

impl std::str::FromStr for Secs {
    type Err = String;

    /// [`parse_secs`].
    fn from_str(s: &str) -> Result<Secs, String> {
        parse_secs(s).map(Secs)
    }
}

impl Secs {
    /// The duration in integer nanoseconds.
    pub fn ns(self) -> i64 {
        bus::from_secs(self.0)
    }
}

/// The time units and their length in seconds (`µs` with the micro sign
/// U+00B5 or the Greek mu U+03BC).
pub const UNITS: [(&str, f64); 7] = [("s", 1.0), ("ms", 1e-3), ("us", 1e-6), ("µs", 1e-6), ("μs", 1e-6), ("ns", 1e-9), ("min", 60.0)];

/// The JSON Schema pattern of a duration string: blanks (space, tab), a
/// decimal number as Rust and TOML write it (`1`, `1.`, `.5`, `1e-3`,
/// `-2.5E+3`; no `inf` or `nan`), blanks, an optional unit of [`UNITS`],
/// blanks.
pub const PATTERN: &str = "^[ \\t]*[-+]?([0-9]+(\\.[0-9]*)?|\\.[0-9]+)([eE][-+]?[0-9]+)?[ \\t]*(s|ms|us|µs|μs|ns|min)?[ \\t]*$";

/// The units, for messages: `s, ms, us, µs, μs, ns, min`.
fn unit_list() -> String {
    UNITS.iter().map(|(u, _)| *u).collect::<Vec<_>>().join(", ")
}

/// Whether `num` is a decimal number of [`PATTERN`]: digits with at most
/// one `.` (at least one digit), then an optional exponent.
fn is_decimal(num: &str) -> bool {
    let digits = |s: &str| s.bytes().all(|b| b.is_ascii_digit());
    let num = num.strip_prefix(['+', '-']).unwrap_or(num);
    let (mantissa, exp) = match num.find(['e', 'E']) {
        Some(i) => (&num[..i], Some(&num[i + 1..])),
        None => (num, None),
    };
    let (int, frac) = mantissa.split_once('.').unwrap_or((mantissa, ""));
    let mantissa_ok = digits(int) && digits(frac) && !(int.is_empty() && frac.is_empty());
    let exp_ok = exp.is_none_or(|e| {
        let e = e.strip_prefix(['+', '-']).unwrap_or(e);
        !e.is_empty() && digits(e)
    });
    mantissa_ok && exp_ok
}

/// Parses `"1.5ms"`, `"20 s"`, `"250us"`, `"1e-3s"`, `"2min"` or a bare
/// number of seconds (`"5e-4"`): exactly the strings [`PATTERN`] matches.
pub fn parse_secs(s: &str) -> Result<f64, String> {
    let blank = |c: char| c == ' ' || c == '\t';
    let text = s.trim_matches(blank);
    // The longest unit the text ends with ("ms" before "s"); the number
    // before it may itself end in a letter-free exponent ("1e-3s").
    let unit = UNITS.iter().filter(|(u, _)| text.ends_with(u)).max_by_key(|(u, _)| u.len());
    let (num, k) = match unit {
        Some((u, k)) => (text[..text.len() - u.len()].trim_end_matches(blank), *k),
        None => (text, 1.0),
    };
    if !is_decimal(num) {
        let letters = text.trim_start_matches(|c: char| c.is_ascii_digit() || "+-.eE \t".contains(c));
        return Err(if unit.is_none() && !letters.is_empty() && is_decimal(text[..text.len() - letters.len()].trim_end_matches(blank)) {
            format!("unknown time unit {letters:?} in {s:?} (units: {})", unit_list())
        } else {
            format!(
                "{s:?} is not a duration: a number of seconds (0.001, 5e-4) or a number with a unit ({}), e.g. \"1ms\", \"1e-3s\"",
                unit_list()
            )
        });
    }
    let v: f64 = num.parse().map_err(|_| format!("{s:?} is not a duration"))?;
    Ok(v * k)
}

impl Serialize for Secs {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_f64(self.0)
    }
}

impl<'de> Deserialize<'de> for Secs {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Secs;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a duration: seconds as a number, or a string such as \"1ms\"")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Secs, E> {
                Ok(Secs(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Secs, E> {
                Ok(Secs(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Secs, E> {
                Ok(Secs(v as f64))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Secs, E> {
                parse_secs(v).map(Secs).map_err(E::custom)
            }
        }
        d.deserialize_any(V)
    }
}

impl schemars::JsonSchema for Secs {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "Secs".into()
    }

    fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
        schemars::json_schema!({
            "description": "A duration: a number of seconds, or a string with a unit like \"1ms\" or \"1e-3s\" (s, ms, us, µs, ns, min).",
            "anyOf": [
                { "type": "number" },
                { "type": "string", "pattern": PATTERN }
            ]
        })
    }
}
