//! Reading the server's typed wire (`mlemp_api` jobs, run results, diagnostics) back from JSON.
//!
//! serde_json writes a non-finite `f64` (a NaN steady residual, a diverged kinetic energy) as
//! `null`, and the derived `Deserialize` of an `f64` refuses `null`. [`from_value`] and
//! [`from_str`] read through [`NullAsNan`], a deserializer over a `serde_json::Value` that
//! gives NaN where an `f64` is asked for and `null` is found; everything else (`Option`s,
//! strings, enums) reads as serde_json reads it, so `null` in an `Option<f64>` stays `None`.
//!
//! Must not depend on: HTTP, the commands.

use serde::de::value::StringDeserializer;
use serde::de::{self, DeserializeOwned, DeserializeSeed, IntoDeserializer, Visitor};
use serde::forward_to_deserialize_any;
use serde_json::Value;

/// Deserialize `T` from a JSON value, reading `null` as NaN where `T` has an `f64`.
///
/// # Errors
/// A type mismatch other than null-for-a-number.
pub fn from_value<T: DeserializeOwned>(v: Value) -> Result<T, serde_json::Error> {
    T::deserialize(NullAsNan(v))
}

/// [`from_value`] of JSON text.
///
/// # Errors
/// Invalid JSON, or as [`from_value`].
pub fn from_str<T: DeserializeOwned>(text: &str) -> Result<T, serde_json::Error> {
    from_value(serde_json::from_str(text)?)
}

/// A JSON value as a deserializer that reads `null` as NaN for `f64` and `f32`.
pub struct NullAsNan(pub Value);

struct Seq(std::vec::IntoIter<Value>);

struct Map {
    iter: serde_json::map::IntoIter,
    value: Option<Value>,
}

impl<'de> de::SeqAccess<'de> for Seq {
    type Error = serde_json::Error;

    fn next_element_seed<S: DeserializeSeed<'de>>(
        &mut self,
        seed: S,
    ) -> Result<Option<S::Value>, Self::Error> {
        self.0
            .next()
            .map(|v| seed.deserialize(NullAsNan(v)))
            .transpose()
    }

    fn size_hint(&self) -> Option<usize> {
        Some(self.0.len())
    }
}

impl<'de> de::MapAccess<'de> for Map {
    type Error = serde_json::Error;

    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, Self::Error> {
        match self.iter.next() {
            Some((k, v)) => {
                self.value = Some(v);
                let key: StringDeserializer<serde_json::Error> = k.into_deserializer();
                seed.deserialize(key).map(Some)
            }
            None => Ok(None),
        }
    }

    fn next_value_seed<S: DeserializeSeed<'de>>(
        &mut self,
        seed: S,
    ) -> Result<S::Value, Self::Error> {
        let v = self.value.take().unwrap_or(Value::Null);
        seed.deserialize(NullAsNan(v))
    }
}

impl<'de> de::Deserializer<'de> for NullAsNan {
    type Error = serde_json::Error;

    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Self::Error> {
        match self.0 {
            Value::Array(a) => visitor.visit_seq(Seq(a.into_iter())),
            Value::Object(m) => visitor.visit_map(Map {
                iter: m.into_iter(),
                value: None,
            }),
            other => de::Deserializer::deserialize_any(other, visitor),
        }
    }

    fn deserialize_f64<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Self::Error> {
        match self.0 {
            Value::Null => visitor.visit_f64(f64::NAN),
            other => de::Deserializer::deserialize_f64(other, visitor),
        }
    }

    fn deserialize_f32<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Self::Error> {
        match self.0 {
            Value::Null => visitor.visit_f32(f32::NAN),
            other => de::Deserializer::deserialize_f32(other, visitor),
        }
    }

    fn deserialize_option<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Self::Error> {
        match self.0 {
            Value::Null => visitor.visit_none(),
            other => visitor.visit_some(NullAsNan(other)),
        }
    }

    fn deserialize_newtype_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        visitor: V,
    ) -> Result<V::Value, Self::Error> {
        visitor.visit_newtype_struct(self)
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        name: &'static str,
        variants: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, Self::Error> {
        // the wire's enums are unit variants (snake_case strings): serde_json's own reading
        de::Deserializer::deserialize_enum(self.0, name, variants, visitor)
    }

    forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 char str string bytes byte_buf unit
        unit_struct seq tuple tuple_struct map struct identifier ignored_any
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mlemp_api::{Diagnostics, Job, RunResult};
    use serde_json::json;

    #[test]
    fn null_numbers_read_as_nan_and_null_options_as_none() {
        let mut rec = serde_json::to_value(Diagnostics {
            step: 7,
            kinetic_energy: f64::NAN,
            eps_fallback_fraction: None,
            ..Diagnostics::default()
        })
        .expect("serialize");
        assert_eq!(rec["kinetic_energy"], Value::Null);
        // serde_json's own reading refuses it
        assert!(serde_json::from_value::<Diagnostics>(rec.clone()).is_err());
        let d: Diagnostics = from_value(rec.clone()).expect("read");
        assert_eq!(d.step, 7);
        assert!(d.kinetic_energy.is_nan());
        assert_eq!(d.eps_fallback_fraction, None);
        rec["eps_fallback_fraction"] = json!(0.25);
        let d: Diagnostics = from_value(rec).expect("read");
        assert_eq!(d.eps_fallback_fraction, Some(0.25));
    }

    #[test]
    fn a_run_result_with_null_metrics_and_a_null_record_reads() {
        let text = r#"{"status":"failed","reason":"diverged","stopped_by":null,"message":"diverged",
            "steps":3,"t":0.01,"wall_s":0.5,"cpu_s":null,"version":"0.1.0",
            "last":{"step":3,"t":0.01,"dt":0.001,"kinetic_energy":null,"div_grid_max":null,
              "div_particle_max":null,"steady_residual":null,"cfl":null,"particles":10,
              "empty_cells":0,"eps_fallback_fraction":null,"ms_viscous":0,"ms_p2g":0,
              "ms_pressure":0,"ms_g2p":0,"ms_particles":0},
            "probes":{},"metrics":{"a_max_abs":null,"b":1.5}}"#;
        let r: RunResult = from_str(text).expect("read");
        assert_eq!(r.steps, 3);
        assert!(r.metrics["a_max_abs"].is_nan());
        assert_eq!(r.metrics["b"], 1.5);
        let last = r.last.expect("record");
        assert!(last.kinetic_energy.is_nan() && last.cfl.is_nan());
        assert_eq!(last.particles, 10);
        // a type error is still an error, with serde's message
        let bad = text.replace("\"steps\":3", "\"steps\":\"three\"");
        assert!(from_str::<RunResult>(&bad).is_err());
        assert!(from_str::<Job>("{}").is_err());
    }
}
