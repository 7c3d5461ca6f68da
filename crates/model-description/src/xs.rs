//! `xs:double` text: the shortest decimal that parses back to the same `f64`.

use serde::{Deserialize, Deserializer, Serializer, de, ser};

/// The `xs:double` text of a finite `v`: Rust's shortest round-trip representation
/// (`0.001`, `1.0`, `1e-7`, `1.5e300`), which is valid `xs:double` lexical form.
/// `None` for NaN and infinities, which this project never writes.
pub fn format_double(v: f64) -> Option<String> {
    v.is_finite().then(|| format!("{v:?}"))
}

/// Parse `xs:double` text (surrounding whitespace allowed, as the XSD's whitespace facet says).
pub fn parse_double(s: &str) -> Option<f64> {
    let t = s.trim();
    match t {
        "INF" | "+INF" => Some(f64::INFINITY),
        "-INF" => Some(f64::NEG_INFINITY),
        "NaN" => Some(f64::NAN),
        _ => t.parse().ok(),
    }
}

/// serde `with` module for `Option<f64>` attributes written as `xs:double`.
pub mod double_opt {
    use super::*;

    /// Serialize; a non-finite value is an error.
    pub fn serialize<S: Serializer>(v: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
        match v {
            None => s.serialize_none(),
            Some(x) => match format_double(*x) {
                Some(text) => s.serialize_str(&text),
                None => Err(ser::Error::custom(format!(
                    "non-finite value {x} cannot be written as xs:double"
                ))),
            },
        }
    }

    /// Deserialize from the attribute text.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
        let text = Option::<String>::deserialize(d)?;
        text.map(|t| {
            parse_double(&t).ok_or_else(|| de::Error::custom(format!("`{t}` is not an xs:double")))
        })
        .transpose()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn doubles_are_sane_and_round_trip() {
        let cases = [
            (1e-3, "0.001"),
            (1.0, "1.0"),
            (0.0, "0.0"),
            (-0.0, "-0.0"),
            (207.0, "207.0"),
            (1e-7, "1e-7"),
            (1e16, "1e16"),
            (1.5e300, "1.5e300"),
            (0.1 + 0.2, "0.30000000000000004"),
            (f64::MIN_POSITIVE, "2.2250738585072014e-308"),
            (5e-324, "5e-324"),
        ];
        for (v, text) in cases {
            assert_eq!(format_double(v).as_deref(), Some(text));
            assert_eq!(parse_double(text).unwrap().to_bits(), v.to_bits(), "{text}");
        }
        assert_eq!(format_double(f64::NAN), None);
        assert_eq!(format_double(f64::INFINITY), None);
        assert_eq!(parse_double(" 1E3 "), Some(1000.0));
        assert_eq!(parse_double("-INF"), Some(f64::NEG_INFINITY));
        assert_eq!(parse_double("abc"), None);
    }

    #[test]
    fn random_bits_round_trip() {
        // xorshift over the whole f64 range: the written text parses back bit-exactly.
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        for _ in 0..20_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let v = f64::from_bits(x);
            if let Some(text) = format_double(v) {
                assert_eq!(
                    parse_double(&text).unwrap().to_bits(),
                    v.to_bits(),
                    "{text}"
                );
                assert!(!text.contains("inf") && !text.contains("NaN"));
            }
        }
    }
}
