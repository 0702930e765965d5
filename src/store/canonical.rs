//! Canonical JSON and SHA-256 keys.
//!
//! The canonical form of a value: converted to a `serde_json::Value`, written with object keys sorted (byte
//! order) and no whitespace; floats in serde_json's shortest round-trip form (ryu), so two inputs share a
//! key exactly when their f64 fields are bit-identical (0.0 and −0.0 differ). Non-finite floats have no
//! JSON form (serde_json turns them into `null`) and are refused before conversion.

use serde::Serialize;
use serde_json::Value;
use sha2::{Digest, Sha256};
use thiserror::Error;

/// Why an input has no canonical form.
#[derive(Debug, Error)]
pub enum CanonicalError {
    #[error("cannot be serialised: {0}")]
    Serialise(String),
    #[error("{field}: only finite numbers have a canonical form")]
    NonFinite { field: String },
}

/// A SHA-256 key as 64 lowercase hex digits.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, serde::Deserialize)]
pub struct Key(pub String);

fn write_canonical(v: &Value, out: &mut String) {
    match v {
        Value::Object(m) => {
            let mut keys: Vec<&String> = m.keys().collect();
            keys.sort();
            out.push('{');
            for (i, k) in keys.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                out.push_str(&Value::String((*k).clone()).to_string());
                out.push(':');
                write_canonical(&m[*k], out);
            }
            out.push('}');
        }
        Value::Array(a) => {
            out.push('[');
            for (i, x) in a.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                write_canonical(x, out);
            }
            out.push(']');
        }
        other => out.push_str(&other.to_string()),
    }
}

/// Canonical JSON text of `input` (sorted keys, no whitespace, exact floats).
pub fn canonical_json<T: Serialize>(input: &T) -> Result<String, CanonicalError> {
    if let Some(field) = crate::io::finite::non_finite_field(input) {
        return Err(CanonicalError::NonFinite { field });
    }
    let v = serde_json::to_value(input).map_err(|e| CanonicalError::Serialise(e.to_string()))?;
    let mut s = String::new();
    write_canonical(&v, &mut s);
    Ok(s)
}

/// SHA-256 of a text as hex.
pub fn sha256_hex(text: &str) -> String {
    Sha256::digest(text.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// SHA-256 key of the canonical serialisation of `input`.
pub fn key_of<T: Serialize>(input: &T) -> Result<Key, CanonicalError> {
    Ok(Key(sha256_hex(&canonical_json(input)?)))
}

/// The request key of an evaluation request: SHA-256 of its canonical JSON (engine and backend apart).
pub fn request_key(req: &crate::pipeline::EvalRequest) -> Result<Key, CanonicalError> {
    key_of(req)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Serialize, Clone)]
    struct Req {
        speed_m_s: f64,
        seed: u64,
        fidelity: String,
        design: Vec<f64>,
    }

    fn base() -> Req {
        Req {
            speed_m_s: 1.5,
            seed: 7,
            fidelity: "screening".into(),
            design: vec![0.1, 0.2],
        }
    }

    #[test]
    fn key_is_stable_and_changes_with_every_field() {
        let k0 = key_of(&base()).unwrap();
        assert_eq!(k0, key_of(&base()).unwrap());
        assert_eq!(k0.0.len(), 64);
        let mut variants = Vec::new();
        let mut r = base();
        r.speed_m_s = f64::from_bits(1.5f64.to_bits() + 1); // one ulp
        variants.push(r);
        let mut r = base();
        r.seed = 8;
        variants.push(r);
        let mut r = base();
        r.fidelity = "standard".into();
        variants.push(r);
        let mut r = base();
        r.design[1] = f64::from_bits(0.2f64.to_bits() + 1);
        variants.push(r);
        let mut r = base();
        r.design.push(0.0);
        variants.push(r);
        for (i, v) in variants.iter().enumerate() {
            assert_ne!(key_of(v).unwrap(), k0, "variant {i}");
        }
        // 0.0 and −0.0 are different bit patterns.
        let z = key_of(&(0.0f64,)).unwrap();
        assert_ne!(z, key_of(&(-0.0f64,)).unwrap());
    }

    #[test]
    fn canonical_form_sorts_keys_whatever_the_order() {
        let a: Value = serde_json::from_str(r#"{"b":1,"a":{"d":2.5,"c":[1,2]}}"#).unwrap();
        let b: Value = serde_json::from_str(r#"{"a":{"c":[1,2],"d":2.5},"b":1}"#).unwrap();
        assert_eq!(
            canonical_json(&a).unwrap(),
            r#"{"a":{"c":[1,2],"d":2.5},"b":1}"#
        );
        assert_eq!(key_of(&a).unwrap(), key_of(&b).unwrap());
    }

    #[test]
    fn non_finite_inputs_have_no_key() {
        let mut r = base();
        r.design[1] = f64::NAN;
        assert!(matches!(
            key_of(&r),
            Err(CanonicalError::NonFinite { ref field }) if field == "design[1] is NaN"
        ));
    }
}
