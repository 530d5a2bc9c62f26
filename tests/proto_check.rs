//! Strict protobuf validation of recorded messages against the schema stored in the file,
//! written independently of robosim's encoder and of the SDK's generated types: the
//! `FileDescriptorSet` is read with `prost-types`, and the message's wire format is walked
//! field by field. Every field must be declared, with the wire type its declaration implies,
//! a singular field may appear once, strings must be UTF-8, enum values must be declared,
//! and nested messages are checked the same way.

use prost::Message;
use prost_types::field_descriptor_proto::{Label, Type};
use prost_types::{DescriptorProto, FileDescriptorSet};
use std::collections::{BTreeMap, BTreeSet};

/// The message and enum types of a descriptor set, by full name (`.foxglove.Pose`).
pub struct Schemas {
    messages: BTreeMap<String, DescriptorProto>,
    enums: BTreeMap<String, BTreeSet<i32>>,
}

impl Schemas {
    pub fn new(data: &[u8]) -> Result<Schemas, String> {
        let set = FileDescriptorSet::decode(data).map_err(|e| format!("descriptor: {e}"))?;
        let mut s = Schemas {
            messages: BTreeMap::new(),
            enums: BTreeMap::new(),
        };
        for f in &set.file {
            let prefix = match f.package() {
                "" => String::new(),
                p => format!(".{p}"),
            };
            for e in &f.enum_type {
                s.add_enum(&prefix, e);
            }
            for m in &f.message_type {
                s.add(&prefix, m);
            }
        }
        Ok(s)
    }

    fn add_enum(&mut self, prefix: &str, e: &prost_types::EnumDescriptorProto) {
        self.enums.insert(
            format!("{prefix}.{}", e.name()),
            e.value.iter().map(|v| v.number()).collect(),
        );
    }

    fn add(&mut self, prefix: &str, m: &DescriptorProto) {
        let name = format!("{prefix}.{}", m.name());
        for e in &m.enum_type {
            self.add_enum(&name, e);
        }
        for n in &m.nested_type {
            self.add(&name, n);
        }
        self.messages.insert(name, m.clone());
    }

    /// Checks `data` as a message of type `name` (`foxglove.SceneUpdate`).
    pub fn validate(&self, name: &str, data: &[u8]) -> Result<(), String> {
        self.message(&format!(".{name}"), data, name)
    }

    fn message(&self, full: &str, mut data: &[u8], path: &str) -> Result<(), String> {
        let d = self
            .messages
            .get(full)
            .ok_or_else(|| format!("{path}: type {full} is not in the schema"))?;
        let mut seen = BTreeSet::new();
        while !data.is_empty() {
            let key = varint(&mut data).ok_or_else(|| format!("{path}: truncated key"))?;
            let (number, wire) = ((key >> 3) as i32, (key & 7) as u8);
            let f = d
                .field
                .iter()
                .find(|f| f.number() == number)
                .ok_or_else(|| format!("{path}: field number {number} is not in {full}"))?;
            let here = format!("{path}.{}", f.name());
            let repeated = f.label() == Label::Repeated;
            if !repeated && !seen.insert(number) {
                return Err(format!("{here}: a singular field appears twice"));
            }
            let ty = f.r#type();
            let packable = !matches!(ty, Type::String | Type::Bytes | Type::Message | Type::Group);
            match wire {
                0 => {
                    let v = varint(&mut data).ok_or_else(|| format!("{here}: bad varint"))?;
                    self.scalar_varint(ty, f.type_name(), v, &here)?;
                }
                1 => {
                    if !matches!(ty, Type::Double | Type::Fixed64 | Type::Sfixed64) {
                        return Err(format!("{here}: 64-bit value for a {ty:?} field"));
                    }
                    take(&mut data, 8).ok_or_else(|| format!("{here}: truncated"))?;
                }
                5 => {
                    if !matches!(ty, Type::Float | Type::Fixed32 | Type::Sfixed32) {
                        return Err(format!("{here}: 32-bit value for a {ty:?} field"));
                    }
                    take(&mut data, 4).ok_or_else(|| format!("{here}: truncated"))?;
                }
                2 => {
                    let n = varint(&mut data).ok_or_else(|| format!("{here}: bad length"))?;
                    let body =
                        take(&mut data, n as usize).ok_or_else(|| format!("{here}: truncated"))?;
                    match ty {
                        Type::String => {
                            std::str::from_utf8(body)
                                .map_err(|_| format!("{here}: a string that is not UTF-8"))?;
                        }
                        Type::Bytes => {}
                        Type::Message => self.message(f.type_name(), body, &here)?,
                        _ if repeated && packable => {
                            self.packed(ty, f.type_name(), body, &here)?;
                        }
                        _ => return Err(format!("{here}: length-delimited {ty:?}")),
                    }
                }
                other => return Err(format!("{here}: wire type {other}")),
            }
        }
        Ok(())
    }

    fn scalar_varint(&self, ty: Type, type_name: &str, v: u64, here: &str) -> Result<(), String> {
        match ty {
            Type::Bool if v > 1 => Err(format!("{here}: bool {v}")),
            Type::Uint32 if v > u64::from(u32::MAX) => Err(format!("{here}: uint32 {v}")),
            Type::Int32 if (v as i64) < i64::from(i32::MIN) || (v as i64) > i64::from(i32::MAX) => {
                Err(format!("{here}: int32 {v}"))
            }
            Type::Enum => {
                let values = self
                    .enums
                    .get(type_name)
                    .ok_or_else(|| format!("{here}: enum {type_name} not in the schema"))?;
                if values.contains(&(v as i64 as i32)) {
                    Ok(())
                } else {
                    Err(format!("{here}: {v} is not a value of {type_name}"))
                }
            }
            Type::Bool
            | Type::Uint32
            | Type::Int32
            | Type::Int64
            | Type::Uint64
            | Type::Sint32
            | Type::Sint64 => Ok(()),
            other => Err(format!("{here}: varint for a {other:?} field")),
        }
    }

    fn packed(&self, ty: Type, type_name: &str, mut body: &[u8], here: &str) -> Result<(), String> {
        while !body.is_empty() {
            match ty {
                Type::Double | Type::Fixed64 | Type::Sfixed64 => {
                    take(&mut body, 8).ok_or_else(|| format!("{here}: packed truncated"))?;
                }
                Type::Float | Type::Fixed32 | Type::Sfixed32 => {
                    take(&mut body, 4).ok_or_else(|| format!("{here}: packed truncated"))?;
                }
                _ => {
                    let v = varint(&mut body).ok_or_else(|| format!("{here}: bad varint"))?;
                    self.scalar_varint(ty, type_name, v, here)?;
                }
            }
        }
        Ok(())
    }
}

fn varint(data: &mut &[u8]) -> Option<u64> {
    let mut v = 0u64;
    for i in 0..10 {
        let (&b, rest) = data.split_first()?;
        *data = rest;
        v |= u64::from(b & 0x7f) << (7 * i);
        if b & 0x80 == 0 {
            return Some(v);
        }
    }
    None
}

fn take<'a>(data: &mut &'a [u8], n: usize) -> Option<&'a [u8]> {
    if data.len() < n {
        return None;
    }
    let (a, b) = data.split_at(n);
    *data = b;
    Some(a)
}

/// The validator finds what it should: an undeclared field, a wrong wire type, a
/// repeated singular field, an undeclared enum value.
#[test]
fn the_validator_rejects_what_the_schema_does_not_allow() {
    use foxglove::messages as fx;
    use foxglove::Encode;
    let schema = fx::Log::get_schema().unwrap();
    let s = Schemas::new(&schema.data).unwrap();
    let good = fx::Log {
        message: "hello".into(),
        level: 2,
        line: 3,
        ..Default::default()
    }
    .encode_to_vec();
    s.validate("foxglove.Log", &good).unwrap();
    // Field 9 does not exist in foxglove.Log.
    let mut extra = good.clone();
    extra.extend([9 << 3, 1]);
    assert!(s
        .validate("foxglove.Log", &extra)
        .unwrap_err()
        .contains("field number 9"));
    // `line` (6) is fixed32: a varint is the wrong wire type.
    let mut wrong = good.clone();
    wrong.extend([6 << 3, 1]);
    assert!(s.validate("foxglove.Log", &wrong).is_err());
    // `level` (2) twice.
    let mut twice = good.clone();
    twice.extend([2 << 3, 1]);
    assert!(s
        .validate("foxglove.Log", &twice)
        .unwrap_err()
        .contains("twice"));
    // Level 9 is not a LogLevel.
    let bad_level = fx::Log {
        level: 9,
        ..Default::default()
    }
    .encode_to_vec();
    assert!(s
        .validate("foxglove.Log", &bad_level)
        .unwrap_err()
        .contains("not a value"));
}
