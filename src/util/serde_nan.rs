//! JSON has no NaN: `serde_json` writes a non-finite `f64` as `null` and refuses `null` when it
//! reads an `f64` back. A field that may legitimately be NaN (an estimate without data, such as
//! a drift over an empty intact window) is read with [`prim@f64`] here, which takes `null` back as
//! NaN, so that a stored result reads back as what was written (and a sweep does not take a
//! stored result it cannot read for a missing one).

use serde::{Deserialize, Deserializer};

/// Deserialize an `f64` written by `serde_json`: a number, or `null` for NaN. Use with
/// `#[serde(deserialize_with = "crate::util::serde_nan::f64")]`.
pub fn f64<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

#[cfg(test)]
mod tests {
    #[derive(serde::Serialize, serde::Deserialize, Debug)]
    struct S {
        #[serde(deserialize_with = "super::f64")]
        x: f64,
    }

    #[test]
    fn nan_round_trips_through_null() {
        let t = serde_json::to_string(&S { x: f64::NAN }).unwrap();
        assert_eq!(t, r#"{"x":null}"#);
        let back: S = serde_json::from_str(&t).unwrap();
        assert!(back.x.is_nan());
        let back: S = serde_json::from_str(r#"{"x":1.5}"#).unwrap();
        assert_eq!(back.x, 1.5);
    }
}
