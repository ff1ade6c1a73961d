//! Typed arrays as the page reads them: little-endian bytes in base64, which a script turns
//! back into a `Float32Array` (or `Float64Array`, `Uint32Array`, `Uint8Array`) without
//! parsing a number.

use base64::Engine;
use serde_json::{json, Value};

/// Numbers that have a little-endian byte form.
pub trait LittleEndian: Copy {
    const TYPE: &'static str;
    fn extend_bytes(self, out: &mut Vec<u8>);
}

macro_rules! little_endian {
    ($t:ty, $name:literal) => {
        impl LittleEndian for $t {
            const TYPE: &'static str = $name;
            fn extend_bytes(self, out: &mut Vec<u8>) {
                out.extend_from_slice(&self.to_le_bytes());
            }
        }
    };
}

little_endian!(f32, "f32");
little_endian!(f64, "f64");
little_endian!(u32, "u32");
little_endian!(u8, "u8");

/// `{"type": "f32", "b64": "…"}`.
pub fn array<T: LittleEndian>(values: &[T]) -> Value {
    let mut bytes = Vec::with_capacity(std::mem::size_of_val(values));
    for &v in values {
        v.extend_bytes(&mut bytes);
    }
    json!({
        "type": T::TYPE,
        "b64": base64::engine::general_purpose::STANDARD.encode(&bytes),
    })
}

/// A finite number, or `null` (JSON has no infinity: a continuous joint's limits).
pub fn finite(v: f64) -> Value {
    match v.is_finite() {
        true => json!(v),
        false => Value::Null,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bytes decode to the same numbers (read back independently of the encoder).
    #[test]
    fn arrays_round_trip_through_their_bytes() {
        let values = [1.5f32, -0.0, f32::MAX, 3.25e-7];
        let v = array(&values);
        assert_eq!(v["type"], "f32");
        let bytes = base64::engine::general_purpose::STANDARD
            .decode(v["b64"].as_str().unwrap())
            .unwrap();
        let back: Vec<f32> = bytes
            .chunks(4)
            .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
            .collect();
        assert_eq!(back, values);
        assert_eq!(finite(f64::INFINITY), Value::Null);
    }
}
