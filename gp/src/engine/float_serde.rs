//! Serde helpers for `f64` fields that may hold +∞ (an invalid individual's
//! J).
//!
//! serde_json writes non-finite floats as `null` and then refuses to read
//! `null` back as a float. Readable records (individuals, statistics) accept
//! `null` as +∞; checkpoints store floats as their bit patterns instead,
//! because JSON's decimal form is not guaranteed to parse back to the same
//! bits and a resumed run must continue bit-identically.

use serde::{Deserialize, Deserializer};

/// Reads a float, `null` meaning +∞ (how serde_json writes any non-finite
/// value; the engine never stores NaN or −∞).
pub(crate) fn null_as_infinity<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::INFINITY))
}

/// A float as its IEEE-754 bit pattern, exact in every format.
pub(crate) fn to_bits(x: f64) -> u64 {
    x.to_bits()
}

/// The float of a bit pattern written by [`to_bits`].
pub(crate) fn from_bits(bits: u64) -> f64 {
    f64::from_bits(bits)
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
        let x = 0.1 + 0.2;
        assert_eq!(from_bits(to_bits(x)).to_bits(), x.to_bits());
    }
}
