//! Floats that may be +∞ (an invalid controller's J) in JSON.
//!
//! JSON has no infinities: serde_json writes a non-finite float as `null`
//! and then refuses to read `null` back as a float. Every readable record
//! (outcomes, individuals, statistics, summaries) writes +∞ as `null` and
//! reads `null` back as +∞, with the helpers here. Checkpoints store floats
//! as their bit patterns instead, because JSON's decimal form is not
//! guaranteed to parse back to the same bits and a resumed run must continue
//! bit-identically.

use serde::{Deserialize, Deserializer, Serializer};

/// Writes a finite float as itself and any other (+∞, −∞, NaN) as `null`
/// (for `#[serde(serialize_with)]`).
pub fn finite_or_null<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
    if x.is_finite() {
        s.serialize_some(x)
    } else {
        s.serialize_none()
    }
}

/// Reads a float, `null` meaning +∞ (for `#[serde(deserialize_with)]`).
pub fn null_as_infinity<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::INFINITY))
}

/// A float as a JSON value: a number if finite, else `null`.
pub fn number_or_null(x: f64) -> serde_json::Value {
    serde_json::Number::from_f64(x).map_or(serde_json::Value::Null, serde_json::Value::Number)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, serde::Deserialize)]
    struct Holder {
        #[serde(deserialize_with = "null_as_infinity")]
        j: f64,
    }

    #[test]
    fn null_reads_as_infinity_and_numbers_as_themselves() {
        let h: Holder = serde_json::from_str(r#"{"j": null}"#).unwrap();
        assert_eq!(h.j, f64::INFINITY);
        let h: Holder = serde_json::from_str(r#"{"j": 1.5e-7}"#).unwrap();
        assert_eq!(h.j, 1.5e-7);
        let x: f64 = 0.1 + 0.2;
        assert_eq!(f64::from_bits(x.to_bits()).to_bits(), x.to_bits());
        assert_eq!(number_or_null(f64::INFINITY), serde_json::Value::Null);
        assert_eq!(number_or_null(f64::NAN), serde_json::Value::Null);
        assert_eq!(number_or_null(1.5e-7), serde_json::json!(1.5e-7));
    }
}
