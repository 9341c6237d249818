//! The parameter section: groups of typed parameters (C3D user guide, "The parameter
//! section", "Group format", "Parameter format").

use std::fmt;

/// The data of a parameter, in the type the file stores it (C3D user guide, "Parameter
/// format": −1 character, 1 byte, 2 integer, 4 floating point). Arrays are in the file's
/// order (Fortran: the first dimension varies fastest).
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum ParameterData {
    /// Characters (type −1); for an array of strings the first dimension is the length of
    /// each string.
    Char(Vec<u8>),
    /// Bytes (type 1), read unsigned.
    Byte(Vec<u8>),
    /// 16-bit integers (type 2), read signed (see [`Parameter::u16s`] for counts stored
    /// unsigned).
    Int16(Vec<i16>),
    /// 32-bit floats (type 4), converted to IEEE single precision.
    Float(Vec<f32>),
}

impl ParameterData {
    /// The C3D type code: −1, 1, 2 or 4 (also the size of one element, in bytes).
    pub fn type_code(&self) -> i8 {
        match self {
            ParameterData::Char(_) => -1,
            ParameterData::Byte(_) => 1,
            ParameterData::Int16(_) => 2,
            ParameterData::Float(_) => 4,
        }
    }

    /// The number of elements.
    pub fn len(&self) -> usize {
        match self {
            ParameterData::Char(v) | ParameterData::Byte(v) => v.len(),
            ParameterData::Int16(v) => v.len(),
            ParameterData::Float(v) => v.len(),
        }
    }

    /// `true` when there is no element.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The type's name (`"char"`, `"byte"`, `"int16"`, `"float"`).
    pub fn type_name(&self) -> &'static str {
        match self {
            ParameterData::Char(_) => "char",
            ParameterData::Byte(_) => "byte",
            ParameterData::Int16(_) => "int16",
            ParameterData::Float(_) => "float",
        }
    }
}

/// One parameter: its name, description, dimensions and typed data.
#[derive(Clone, Debug, PartialEq)]
pub struct Parameter {
    /// The name as stored (C3D names are case-insensitive; lookups ignore case).
    pub name: String,
    /// The description (may be empty).
    pub description: String,
    /// Whether the parameter is locked (negative name length in the file).
    pub locked: bool,
    /// The dimensions, first varying fastest; empty for a scalar.
    pub dimensions: Vec<usize>,
    /// The data.
    pub data: ParameterData,
}

impl Parameter {
    /// A parameter with an empty description, unlocked.
    pub fn new(name: &str, dimensions: Vec<usize>, data: ParameterData) -> Parameter {
        Parameter {
            name: name.to_string(),
            description: String::new(),
            locked: false,
            dimensions,
            data,
        }
    }

    /// A float parameter: a scalar when `values` has one element, a vector otherwise.
    pub fn floats(name: &str, values: &[f32]) -> Parameter {
        let dims = if values.len() == 1 {
            vec![]
        } else {
            vec![values.len()]
        };
        Parameter::new(name, dims, ParameterData::Float(values.to_vec()))
    }

    /// An int16 parameter: a scalar when `values` has one element, a vector otherwise.
    pub fn ints(name: &str, values: &[i16]) -> Parameter {
        let dims = if values.len() == 1 {
            vec![]
        } else {
            vec![values.len()]
        };
        Parameter::new(name, dims, ParameterData::Int16(values.to_vec()))
    }

    /// A character parameter holding one string (dimension: its length).
    pub fn string(name: &str, value: &str) -> Parameter {
        Parameter::new(
            name,
            vec![value.len()],
            ParameterData::Char(value.as_bytes().to_vec()),
        )
    }

    /// A character parameter holding strings padded with spaces to the longest (at least
    /// `min_len`): dimensions `[len, n]`.
    pub fn strings<S: AsRef<str>>(name: &str, values: &[S], min_len: usize) -> Parameter {
        let len = values
            .iter()
            .map(|s| s.as_ref().len())
            .max()
            .unwrap_or(0)
            .max(min_len);
        let mut bytes = Vec::with_capacity(len * values.len());
        for s in values {
            let s = s.as_ref().as_bytes();
            bytes.extend_from_slice(s);
            bytes.resize(bytes.len() + len - s.len(), b' ');
        }
        Parameter::new(name, vec![len, values.len()], ParameterData::Char(bytes))
    }

    /// The values as doubles (bytes and integers converted, characters `None`).
    pub fn f64s(&self) -> Option<Vec<f64>> {
        match &self.data {
            ParameterData::Char(_) => None,
            ParameterData::Byte(v) => Some(v.iter().map(|&x| f64::from(x)).collect()),
            ParameterData::Int16(v) => Some(v.iter().map(|&x| f64::from(x)).collect()),
            ParameterData::Float(v) => Some(v.iter().map(|&x| f64::from(x)).collect()),
        }
    }

    /// The first value as a double (`None` for characters or no data).
    pub fn f64(&self) -> Option<f64> {
        match &self.data {
            ParameterData::Char(_) => None,
            ParameterData::Byte(v) => v.first().map(|&x| f64::from(x)),
            ParameterData::Int16(v) => v.first().map(|&x| f64::from(x)),
            ParameterData::Float(v) => v.first().map(|&x| f64::from(x)),
        }
    }

    /// Integer values: int16 and bytes as they are, floats when they are whole numbers
    /// (some writers store counts and types as floats); `None` otherwise.
    pub fn i64s(&self) -> Option<Vec<i64>> {
        match &self.data {
            ParameterData::Char(_) => None,
            ParameterData::Byte(v) => Some(v.iter().map(|&x| i64::from(x)).collect()),
            ParameterData::Int16(v) => Some(v.iter().map(|&x| i64::from(x)).collect()),
            ParameterData::Float(v) => v
                .iter()
                .map(|&x| {
                    (x.is_finite() && x.fract() == 0.0 && x.abs() < 1.0e15).then_some(x as i64)
                })
                .collect(),
        }
    }

    /// The first integer value (see [`Parameter::i64s`]).
    pub fn i64(&self) -> Option<i64> {
        self.i64s().and_then(|v| v.first().copied())
    }

    /// Int16 values read as unsigned (counts above 32,767, e.g. `POINT:FRAMES`); floats as
    /// whole numbers in range.
    pub fn u16s(&self) -> Option<Vec<u64>> {
        match &self.data {
            ParameterData::Int16(v) => Some(v.iter().map(|&x| u64::from(x as u16)).collect()),
            _ => self
                .i64s()?
                .into_iter()
                .map(|x| u64::try_from(x).ok())
                .collect(),
        }
    }

    /// The strings of a character parameter: split by the first dimension, trailing spaces
    /// and NULs removed (leading spaces too). A scalar or 1-D character parameter is one
    /// string. `None` for other types.
    pub fn strings_value(&self) -> Option<Vec<String>> {
        let ParameterData::Char(bytes) = &self.data else {
            return None;
        };
        if self.dimensions.len() <= 1 {
            return Some(vec![trim(bytes)]);
        }
        let len = self.dimensions[0];
        if len == 0 {
            // No characters: as many empty strings as the other dimensions say, at most
            // 255 (one list's worth: they cost no bytes in the file).
            let n = self.dimensions[1..]
                .iter()
                .try_fold(1usize, |a, &d| a.checked_mul(d))
                .unwrap_or(usize::MAX)
                .min(255);
            return Some(vec![String::new(); n]);
        }
        Some(bytes.chunks(len).map(trim).collect())
    }

    /// The first string of a character parameter (see [`Parameter::strings_value`]).
    pub fn string_value(&self) -> Option<String> {
        self.strings_value()
            .map(|v| v.into_iter().next().unwrap_or_default())
    }
}

/// Bytes as text, trimmed of spaces and NULs: UTF-8 where the bytes are valid UTF-8 (what
/// this crate's writer writes, and what recent lab software writes), else Latin-1 (each byte
/// one character, as older files hold accented labels; never fails). A Latin-1 text is
/// seldom valid UTF-8: a byte ≥ 0x80 would have to be followed by the bytes of a UTF-8
/// sequence (e.g. "Ã©").
pub(crate) fn trim(bytes: &[u8]) -> String {
    let blank = |b: &u8| *b == b' ' || *b == 0;
    let start = bytes.iter().position(|b| !blank(b)).unwrap_or(bytes.len());
    let end = bytes
        .iter()
        .rposition(|b| !blank(b))
        .map_or(start, |e| e + 1);
    let t = &bytes[start..end];
    match std::str::from_utf8(t) {
        Ok(s) => s.to_string(),
        Err(_) => t.iter().map(|&b| char::from(b)).collect(),
    }
}

impl fmt::Display for Parameter {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.data {
            ParameterData::Char(_) => {
                let v = self.strings_value().unwrap_or_default();
                if v.len() == 1 {
                    write!(f, "{:?}", v[0])
                } else {
                    write!(f, "{v:?}")
                }
            }
            _ => {
                let v = self.f64s().unwrap_or_default();
                if v.len() == 1 && self.dimensions.is_empty() {
                    write!(f, "{}", v[0])
                } else {
                    write!(f, "{v:?}")
                }
            }
        }
    }
}

/// A group of parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct Group {
    /// The group's id in the file (1 to 127; written anew by the writer).
    pub id: u8,
    /// Its name as stored.
    pub name: String,
    /// Its description.
    pub description: String,
    /// Whether it is locked.
    pub locked: bool,
    /// Its parameters, in file order.
    pub parameters: Vec<Parameter>,
}

impl Group {
    /// An empty group.
    pub fn new(id: u8, name: &str) -> Group {
        Group {
            id,
            name: name.to_string(),
            description: String::new(),
            locked: false,
            parameters: Vec::new(),
        }
    }

    /// The parameter `name` (case-insensitive).
    pub fn get(&self, name: &str) -> Option<&Parameter> {
        self.parameters
            .iter()
            .find(|p| p.name.eq_ignore_ascii_case(name))
    }

    /// Sets (replaces or appends) a parameter, keeping its description and lock flag if it
    /// existed.
    pub fn set(&mut self, mut p: Parameter) {
        if let Some(old) = self
            .parameters
            .iter_mut()
            .find(|q| q.name.eq_ignore_ascii_case(&p.name))
        {
            if p.description.is_empty() {
                p.description = std::mem::take(&mut old.description);
            }
            p.locked |= old.locked;
            p.name = std::mem::take(&mut old.name);
            *old = p;
        } else {
            self.parameters.push(p);
        }
    }

    /// Removes the parameter `name` (case-insensitive), if present.
    pub fn remove(&mut self, name: &str) -> Option<Parameter> {
        let i = self
            .parameters
            .iter()
            .position(|p| p.name.eq_ignore_ascii_case(name))?;
        Some(self.parameters.remove(i))
    }
}

/// All the groups of a file, in file order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Parameters {
    /// The groups.
    pub groups: Vec<Group>,
}

impl Parameters {
    /// The group `name` (case-insensitive).
    pub fn group(&self, name: &str) -> Option<&Group> {
        self.groups
            .iter()
            .find(|g| g.name.eq_ignore_ascii_case(name))
    }

    /// The group `name`, created (with the next free id) if absent.
    pub fn group_mut(&mut self, name: &str) -> &mut Group {
        if let Some(i) = self
            .groups
            .iter()
            .position(|g| g.name.eq_ignore_ascii_case(name))
        {
            return &mut self.groups[i];
        }
        let id = (1..=127u8)
            .find(|id| self.groups.iter().all(|g| g.id != *id))
            .unwrap_or(127);
        self.groups.push(Group::new(id, name));
        let n = self.groups.len();
        &mut self.groups[n - 1]
    }

    /// The parameter `group:name` (both case-insensitive), e.g.
    /// `get("PROCESSING", "Bodymass")`.
    pub fn get(&self, group: &str, name: &str) -> Option<&Parameter> {
        self.group(group)?.get(name)
    }

    /// Sets `group:name`, creating the group if needed (see [`Group::set`]).
    pub fn set(&mut self, group: &str, p: Parameter) {
        self.group_mut(group).set(p);
    }

    /// Removes `group:name`, if present.
    pub fn remove(&mut self, group: &str, name: &str) -> Option<Parameter> {
        self.groups
            .iter_mut()
            .find(|g| g.name.eq_ignore_ascii_case(group))?
            .remove(name)
    }

    /// The numbers of a list split over `NAME`, `NAME2` … (as `ANALOG:SCALE2`),
    /// concatenated; `None` when `NAME` is absent or not numeric.
    pub fn number_list(&self, group: &str, name: &str) -> Option<Vec<f64>> {
        let mut out = self.get(group, name)?.f64s()?;
        for k in 2.. {
            match self
                .get(group, &format!("{name}{k}"))
                .and_then(Parameter::f64s)
            {
                Some(v) => out.extend(v),
                None => break,
            }
        }
        Some(out)
    }

    /// The strings of a character parameter, or an empty list when absent.
    pub(crate) fn strings(&self, group: &str, name: &str) -> Option<Vec<String>> {
        self.get(group, name)?.strings_value()
    }

    /// The labels of a list split over `NAME`, `NAME2`, `NAME3` … (C3D user guide,
    /// `POINT:LABELS2`), concatenated.
    pub fn string_list(&self, group: &str, name: &str) -> Vec<String> {
        let mut out = self.strings(group, name).unwrap_or_default();
        for k in 2.. {
            match self.strings(group, &format!("{name}{k}")) {
                Some(v) => out.extend(v),
                None => break,
            }
        }
        out
    }
}
