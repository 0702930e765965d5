//! Finds the first non-finite number in a value before it is written as JSON. serde_json writes NaN and ±∞
//! as `null` (which then cannot be read back into an `f64`), and does so before any formatter sees the
//! number, so the check walks the value with its own serializer that only visits fields and records paths.

use serde::ser::{self, Serialize};
use std::fmt;

/// The path and value of the first NaN or infinite float in `value`, as `speeds[0].metrics.draft_total_n is
/// NaN`; `None` when every float is finite (or `value` cannot be serialized at all, which the writer reports).
pub fn non_finite_field<T: Serialize + ?Sized>(value: &T) -> Option<String> {
    let mut w = Walker { path: Vec::new() };
    match value.serialize(&mut w) {
        Err(Stop::Found(s)) => Some(s),
        Ok(()) | Err(Stop::Other) => None,
    }
}

enum Seg {
    Field(String),
    Index(usize),
}

struct Walker {
    path: Vec<Seg>,
}

impl Walker {
    fn path(&self) -> String {
        let mut s = String::new();
        for seg in &self.path {
            match seg {
                Seg::Field(f) if s.is_empty() => s.push_str(f),
                Seg::Field(f) => {
                    s.push('.');
                    s.push_str(f);
                }
                Seg::Index(i) => s.push_str(&format!("[{i}]")),
            }
        }
        if s.is_empty() {
            s.push_str("the value");
        }
        s
    }

    fn within<T: Serialize + ?Sized>(&mut self, seg: Seg, v: &T) -> Result<(), Stop> {
        self.path.push(seg);
        let r = v.serialize(&mut *self);
        self.path.pop();
        r
    }

    fn float(&self, v: f64) -> Result<(), Stop> {
        if v.is_finite() {
            Ok(())
        } else {
            Err(Stop::Found(format!("{} is {v}", self.path())))
        }
    }
}

/// Why the walk stopped: a non-finite float was found, or the value's own serialization failed.
#[derive(Debug)]
enum Stop {
    Found(String),
    Other,
}

impl fmt::Display for Stop {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Stop::Found(s) => f.write_str(s),
            Stop::Other => f.write_str("not serializable"),
        }
    }
}

impl std::error::Error for Stop {}

impl ser::Error for Stop {
    fn custom<T: fmt::Display>(_: T) -> Self {
        Stop::Other
    }
}

/// A map key as the text serde_json writes for it.
fn key_text<T: Serialize + ?Sized>(key: &T) -> String {
    match serde_json::to_value(key) {
        Ok(serde_json::Value::String(s)) => s,
        Ok(v) => v.to_string(),
        Err(_) => "?".into(),
    }
}

/// Sequences, tuples, maps and structs: the walker plus the position inside the compound.
struct Compound<'a> {
    w: &'a mut Walker,
    next: usize,
    key: Option<String>,
    /// Segments pushed by an enum variant, popped at the end.
    variant: bool,
}

impl Compound<'_> {
    fn element<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), Stop> {
        let i = self.next;
        self.next += 1;
        self.w.within(Seg::Index(i), v)
    }

    fn end(self) -> Result<(), Stop> {
        if self.variant {
            self.w.path.pop();
        }
        Ok(())
    }
}

macro_rules! ignore {
    ($($f:ident: $t:ty),*) => {
        $(fn $f(self, _: $t) -> Result<(), Stop> { Ok(()) })*
    };
}

impl<'a> ser::Serializer for &'a mut Walker {
    type Ok = ();
    type Error = Stop;
    type SerializeSeq = Compound<'a>;
    type SerializeTuple = Compound<'a>;
    type SerializeTupleStruct = Compound<'a>;
    type SerializeTupleVariant = Compound<'a>;
    type SerializeMap = Compound<'a>;
    type SerializeStruct = Compound<'a>;
    type SerializeStructVariant = Compound<'a>;

    ignore!(serialize_bool: bool, serialize_i8: i8, serialize_i16: i16, serialize_i32: i32,
        serialize_i64: i64, serialize_i128: i128, serialize_u8: u8, serialize_u16: u16,
        serialize_u32: u32, serialize_u64: u64, serialize_u128: u128, serialize_char: char,
        serialize_str: &str, serialize_bytes: &[u8], serialize_unit_struct: &'static str);

    fn serialize_f32(self, v: f32) -> Result<(), Stop> {
        self.float(v.into())
    }
    fn serialize_f64(self, v: f64) -> Result<(), Stop> {
        self.float(v)
    }
    fn serialize_none(self) -> Result<(), Stop> {
        Ok(())
    }
    fn serialize_some<T: Serialize + ?Sized>(self, v: &T) -> Result<(), Stop> {
        v.serialize(self)
    }
    fn serialize_unit(self) -> Result<(), Stop> {
        Ok(())
    }
    fn serialize_unit_variant(self, _: &'static str, _: u32, _: &'static str) -> Result<(), Stop> {
        Ok(())
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        v: &T,
    ) -> Result<(), Stop> {
        v.serialize(self)
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        v: &T,
    ) -> Result<(), Stop> {
        self.within(Seg::Field(variant.into()), v)
    }
    fn serialize_seq(self, _: Option<usize>) -> Result<Compound<'a>, Stop> {
        Ok(self.compound(None))
    }
    fn serialize_tuple(self, _: usize) -> Result<Compound<'a>, Stop> {
        Ok(self.compound(None))
    }
    fn serialize_tuple_struct(self, _: &'static str, _: usize) -> Result<Compound<'a>, Stop> {
        Ok(self.compound(None))
    }
    fn serialize_tuple_variant(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        _: usize,
    ) -> Result<Compound<'a>, Stop> {
        Ok(self.compound(Some(variant)))
    }
    fn serialize_map(self, _: Option<usize>) -> Result<Compound<'a>, Stop> {
        Ok(self.compound(None))
    }
    fn serialize_struct(self, _: &'static str, _: usize) -> Result<Compound<'a>, Stop> {
        Ok(self.compound(None))
    }
    fn serialize_struct_variant(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        _: usize,
    ) -> Result<Compound<'a>, Stop> {
        Ok(self.compound(Some(variant)))
    }
}

impl Walker {
    fn compound(&mut self, variant: Option<&'static str>) -> Compound<'_> {
        if let Some(v) = variant {
            self.path.push(Seg::Field(v.into()));
        }
        Compound {
            w: self,
            next: 0,
            key: None,
            variant: variant.is_some(),
        }
    }
}

macro_rules! elements {
    ($($tr:ident :: $f:ident),*) => {
        $(impl ser::$tr for Compound<'_> {
            type Ok = ();
            type Error = Stop;
            fn $f<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), Stop> {
                self.element(v)
            }
            fn end(self) -> Result<(), Stop> {
                Compound::end(self)
            }
        })*
    };
}

elements!(
    SerializeSeq::serialize_element,
    SerializeTuple::serialize_element,
    SerializeTupleStruct::serialize_field,
    SerializeTupleVariant::serialize_field
);

impl ser::SerializeMap for Compound<'_> {
    type Ok = ();
    type Error = Stop;
    fn serialize_key<T: Serialize + ?Sized>(&mut self, k: &T) -> Result<(), Stop> {
        self.key = Some(key_text(k));
        Ok(())
    }
    fn serialize_value<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), Stop> {
        let k = self.key.take().unwrap_or_default();
        self.w.within(Seg::Field(k), v)
    }
    fn end(self) -> Result<(), Stop> {
        Compound::end(self)
    }
}

macro_rules! fields {
    ($($tr:ident),*) => {
        $(impl ser::$tr for Compound<'_> {
            type Ok = ();
            type Error = Stop;
            fn serialize_field<T: Serialize + ?Sized>(
                &mut self,
                name: &'static str,
                v: &T,
            ) -> Result<(), Stop> {
                self.w.within(Seg::Field(name.into()), v)
            }
            fn end(self) -> Result<(), Stop> {
                Compound::end(self)
            }
        })*
    };
}

fields!(SerializeStruct, SerializeStructVariant);

#[cfg(test)]
mod tests {
    use super::non_finite_field;
    use serde::Serialize;
    use std::collections::BTreeMap;

    #[derive(Serialize)]
    enum Shape {
        Point,
        Circle { r: f64 },
        Pair(f64, f64),
        Wrapped(f64),
    }

    #[derive(Serialize)]
    struct Doc {
        name: String,
        peak: Option<f64>,
        shapes: Vec<Shape>,
        table: BTreeMap<String, [f32; 2]>,
        #[serde(flatten)]
        extra: BTreeMap<String, f64>,
    }

    fn doc() -> Doc {
        Doc {
            name: "x".into(),
            peak: None,
            shapes: vec![
                Shape::Point,
                Shape::Circle { r: 1.0 },
                Shape::Pair(1.0, 2.0),
                Shape::Wrapped(3.0),
            ],
            table: BTreeMap::from([("a".to_string(), [1.0, 2.0])]),
            extra: BTreeMap::from([("z".to_string(), 0.0)]),
        }
    }

    #[test]
    fn finite_values_pass_and_each_non_finite_float_is_named_by_its_path() {
        assert_eq!(non_finite_field(&doc()), None);
        assert_eq!(non_finite_field(&1.0), None);
        type Spoil = fn(&mut Doc);
        let cases: [(Spoil, &str); 7] = [
            (|d| d.peak = Some(f64::NAN), "peak is NaN"),
            (
                |d| d.shapes[1] = Shape::Circle { r: f64::INFINITY },
                "shapes[1].Circle.r is inf",
            ),
            (
                |d| d.shapes[2] = Shape::Pair(0.0, f64::NEG_INFINITY),
                "shapes[2].Pair[1] is -inf",
            ),
            (
                |d| d.shapes[3] = Shape::Wrapped(f64::NAN),
                "shapes[3].Wrapped is NaN",
            ),
            (
                |d| {
                    d.table.insert("b".into(), [0.0, f32::NAN]);
                },
                "table.b[1] is NaN",
            ),
            (
                |d| {
                    d.extra.insert("w".into(), f64::NAN);
                },
                "w is NaN",
            ),
            (
                |d| d.shapes.push(Shape::Pair(f64::NAN, f64::NAN)),
                "shapes[4].Pair[0] is NaN",
            ),
        ];
        for (spoil, want) in cases {
            let mut d = doc();
            spoil(&mut d);
            assert_eq!(non_finite_field(&d).as_deref(), Some(want));
        }
        assert_eq!(
            non_finite_field(&f64::NAN).as_deref(),
            Some("the value is NaN")
        );
    }
}
