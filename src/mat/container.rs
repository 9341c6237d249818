//! The MAT 5 container: header, top-level elements, zlib inflation, structural validation.
//!
//! `matrw` decodes the values but panics on several kinds of malformed input (a truncated or
//! corrupt zlib stream, a dimension product that disagrees with the data, a field-name
//! table shorter than announced, ...), and misreads some valid files (short field names in
//! the small element format, as scipy writes them). So the file is
//! first taken apart here: the header is checked, every top-level element is cut out (and
//! inflated when compressed) with bounds checks, and its tree of sub-elements is walked,
//! checking that every size fits and every numeric array holds as many values as its
//! dimensions say, while a canonical little-endian copy is written. Only that copy, one
//! element at a time, is handed to `matrw`, with `catch_unwind` as a last guard.

use std::io::Read;
use std::panic::{AssertUnwindSafe, catch_unwind};

use matrw::MatVariable;

/// Size of the MAT 5 header.
const HEADER_LEN: usize = 128;
/// `miMATRIX`.
const MI_MATRIX: u32 = 14;
/// `miCOMPRESSED`.
const MI_COMPRESSED: u32 = 15;
/// Largest inflated size of one compressed element accepted (a guard against zlib bombs).
const MAX_INFLATED: u64 = 1 << 32;
/// Deepest nesting of structs and cells accepted (guards the recursive decoder's stack).
const MAX_DEPTH: usize = 32;

/// MATLAB array classes (`mxClassID`).
pub(crate) mod class {
    /// `mxCELL_CLASS`.
    pub const CELL: u8 = 1;
    /// `mxSTRUCT_CLASS`.
    pub const STRUCT: u8 = 2;
    /// `mxOBJECT_CLASS`.
    pub const OBJECT: u8 = 3;
    /// `mxSPARSE_CLASS`.
    pub const SPARSE: u8 = 5;
    /// `mxDOUBLE_CLASS`.
    pub const DOUBLE: u8 = 6;
    /// `mxUINT64_CLASS`, the last plain numeric class.
    pub const UINT64: u8 = 15;

    /// MATLAB's name of a class.
    pub fn name(c: u8) -> &'static str {
        match c {
            1 => "cell",
            2 => "struct",
            3 => "object",
            4 => "char",
            5 => "sparse",
            6 => "double",
            7 => "single",
            8 => "int8",
            9 => "uint8",
            10 => "int16",
            11 => "uint16",
            12 => "int32",
            13 => "uint32",
            14 => "int64",
            15 => "uint64",
            16 => "function_handle",
            17 => "opaque",
            _ => "unknown class",
        }
    }

    /// True for the plain numeric classes (`double` ... `uint64`).
    pub fn is_numeric(c: u8) -> bool {
        (DOUBLE..=UINT64).contains(&c)
    }
}

/// Array flag bits (second byte of the array-flags word).
pub(crate) mod flag {
    /// Complex values follow the real part.
    pub const COMPLEX: u8 = 0x08;
}

/// Byte order of a file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Endian {
    Little,
    Big,
}

/// One top-level variable, uncompressed.
#[derive(Debug)]
pub(crate) struct Element {
    /// Variable name.
    pub name: String,
    /// Array class (`mxClassID`).
    pub class: u8,
    /// Array flag bits.
    pub flags: u8,
    /// The whole `miMATRIX` element (tag included), uncompressed, canonical (see
    /// [`Container::parse`]).
    bytes: Vec<u8>,
}

/// A MAT 5 file taken apart into validated top-level elements.
#[derive(Debug)]
pub(crate) struct Container {
    /// The variables, in file order.
    pub elements: Vec<Element>,
}

impl Container {
    /// Takes `bytes` apart. Each element is validated and copied in a canonical form:
    /// little-endian, normal-format tags except the small-format field-name length (what
    /// `matrw` reads; scipy, for one, writes short field names in the small format). The
    /// error is a reason, for [`super::MatError::NotMat`].
    pub fn parse(bytes: &[u8]) -> Result<Self, String> {
        let (endian, end) = check_header(bytes)?;
        let mut elements = Vec::new();
        let mut pos = HEADER_LEN;
        while pos < end {
            if end - pos < 8 {
                if bytes[pos..end].iter().all(|&b| b == 0) {
                    break;
                }
                return Err(format!(
                    "truncated: {} stray bytes at byte {pos}",
                    end - pos
                ));
            }
            let ty = read_u32(bytes, pos, endian);
            let size = read_u32(bytes, pos + 4, endian) as usize;
            let data_start = pos + 8;
            let data_end = data_start
                .checked_add(size)
                .filter(|&e| e <= end)
                .ok_or_else(|| {
                    format!(
                        "truncated: the element at byte {pos} declares {size} bytes, {} remain",
                        end - data_start
                    )
                })?;
            let raw = match ty {
                MI_COMPRESSED => inflate(&bytes[data_start..data_end], endian)
                    .map_err(|e| format!("the compressed element at byte {pos}: {e}"))?,
                MI_MATRIX => bytes[pos..data_end].to_vec(),
                other => {
                    return Err(format!(
                        "unexpected data type {other} at byte {pos} (expected miMATRIX or \
                         miCOMPRESSED)"
                    ));
                }
            };
            pos = if ty == MI_MATRIX {
                data_end.next_multiple_of(8).min(end)
            } else {
                data_end
            };
            let element = validate_element(&raw, endian)
                .map_err(|e| format!("the element at byte {}: {e}", data_start - 8))?;
            elements.extend(element);
        }
        Ok(Self { elements })
    }

    /// The first variable called `name`.
    pub fn find(&self, name: &str) -> Option<&Element> {
        self.elements.iter().find(|e| e.name == name)
    }

    /// Decodes one element with `matrw`.
    ///
    /// A `matrw` panic is caught and returned as an error (the structural validation above
    /// should leave none; this is the last guard). The error is a reason for `NotMat`.
    pub fn decode(&self, element: &Element) -> Result<MatVariable, String> {
        let mut buf = Vec::with_capacity(HEADER_LEN + element.bytes.len() + 8);
        let text = b"MATLAB 5.0 MAT-file, kid3d";
        buf.extend_from_slice(text);
        buf.resize(116, b' ');
        buf.resize(124, 0);
        buf.extend_from_slice(&0x0100u16.to_le_bytes());
        buf.extend_from_slice(b"IM");
        buf.extend_from_slice(&element.bytes);
        buf.resize(buf.len().next_multiple_of(8), 0);
        let name = &element.name;
        // Taking the variable out runs matrw's code too (its `name()` panics on a matrix it
        // could only parse as "empty", found by the MAT fuzz target): inside the guard.
        let result = catch_unwind(AssertUnwindSafe(|| {
            matrw::load_matfile_from_u8(&buf).map(|mut file| file.take(name))
        }));
        match result {
            Ok(Ok(v)) => v.ok_or_else(|| format!("variable `{name}` could not be decoded")),
            Ok(Err(e)) => Err(format!("variable `{name}` could not be decoded: {e}")),
            Err(panic) => {
                let msg = panic
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| panic.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "unknown cause".into());
                Err(format!(
                    "variable `{name}` could not be decoded (the MAT parser panicked: {msg})"
                ))
            }
        }
    }
}

/// Checks the 128-byte header; returns the byte order and where the data ends (the start
/// of the subsystem data, if any, else the file's end).
fn check_header(bytes: &[u8]) -> Result<(Endian, usize), String> {
    if bytes.is_empty() {
        return Err("empty file".into());
    }
    if bytes.len() < HEADER_LEN {
        return Err(format!(
            "{} bytes, shorter than the 128-byte MAT-file header",
            bytes.len()
        ));
    }
    if !bytes.starts_with(b"MATLAB") {
        return Err(
            "no MAT-file header (the file does not begin with \"MATLAB\"; MAT v4 \
                    files are not supported)"
                .into(),
        );
    }
    let endian = match &bytes[126..128] {
        b"IM" => Endian::Little,
        b"MI" => Endian::Big,
        other => {
            return Err(format!(
                "bad endian indicator {:?} in the header",
                String::from_utf8_lossy(other)
            ));
        }
    };
    let version = match endian {
        Endian::Little => u16::from_le_bytes([bytes[124], bytes[125]]),
        Endian::Big => u16::from_be_bytes([bytes[124], bytes[125]]),
    };
    match version {
        0x0100 => {}
        0x0200 => {
            return Err("MAT v7.3 (HDF5) files are not supported; save with -v7 or -v6".into());
        }
        v => return Err(format!("unsupported MAT-file version 0x{v:04x}")),
    }
    let sub = &bytes[116..124];
    let mut end = bytes.len();
    if !sub.iter().all(|&b| b == 0 || b == b' ') {
        let mut a = [0u8; 8];
        a.copy_from_slice(sub);
        let off = match endian {
            Endian::Little => u64::from_le_bytes(a),
            Endian::Big => u64::from_be_bytes(a),
        };
        if let Ok(off) = usize::try_from(off)
            && off >= HEADER_LEN
            && off < end
        {
            end = off;
        }
    }
    Ok((endian, end))
}

fn read_u32(b: &[u8], pos: usize, endian: Endian) -> u32 {
    let a = [b[pos], b[pos + 1], b[pos + 2], b[pos + 3]];
    match endian {
        Endian::Little => u32::from_le_bytes(a),
        Endian::Big => u32::from_be_bytes(a),
    }
}

/// Inflates one `miCOMPRESSED` payload and cuts out the `miMATRIX` element it holds.
fn inflate(data: &[u8], endian: Endian) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    flate2::read::ZlibDecoder::new(data)
        .take(MAX_INFLATED + 1)
        .read_to_end(&mut out)
        .map_err(|e| format!("corrupt or truncated zlib stream ({e})"))?;
    if out.len() as u64 > MAX_INFLATED {
        return Err("inflates to more than 4 GiB".into());
    }
    if out.len() < 8 {
        return Err(format!("inflates to only {} bytes", out.len()));
    }
    let ty = read_u32(&out, 0, endian);
    if ty != MI_MATRIX {
        return Err(format!("holds data type {ty}, expected miMATRIX"));
    }
    let size = read_u32(&out, 4, endian) as usize;
    if 8 + size > out.len() {
        return Err(format!(
            "truncated: the inflated element declares {size} bytes, {} present",
            out.len() - 8
        ));
    }
    out.truncate(8 + size);
    Ok(out)
}

/// A bounds-checked reader of sub-elements within `b[pos..end]`.
struct Reader<'a> {
    b: &'a [u8],
    pos: usize,
    end: usize,
    endian: Endian,
}

/// One sub-element: data type, data bytes, and whether it used the small format.
struct Sub<'a> {
    ty: u32,
    data: &'a [u8],
    small: bool,
}

impl<'a> Reader<'a> {
    fn u32(&self, pos: usize) -> u32 {
        read_u32(self.b, pos, self.endian)
    }

    fn remaining(&self) -> usize {
        self.end - self.pos
    }

    /// Reads the next sub-element (small or normal format) and moves past its padding.
    fn sub(&mut self, what: &str) -> Result<Sub<'a>, String> {
        if self.remaining() < 8 {
            return Err(format!("missing {what}"));
        }
        let first = self.u32(self.pos);
        if first >> 16 != 0 {
            let size = (first >> 16) as usize;
            if size > 4 {
                return Err(format!("bad small-format tag for {what}"));
            }
            let data = &self.b[self.pos + 4..self.pos + 4 + size];
            self.pos += 8;
            return Ok(Sub {
                ty: first & 0xffff,
                data,
                small: true,
            });
        }
        let size = self.u32(self.pos + 4) as usize;
        let start = self.pos + 8;
        let padded = size.next_multiple_of(8);
        if padded > self.end - start {
            return Err(format!(
                "{what} declares {size} bytes, only {} remain",
                self.end - start
            ));
        }
        self.pos = start + padded;
        Ok(Sub {
            ty: first,
            data: &self.b[start..start + size],
            small: false,
        })
    }
}

/// Size in bytes of one value of a MAT data type (`None`: not a numeric data type).
fn data_type_size(ty: u32) -> Option<usize> {
    match ty {
        1 | 2 | 16 => Some(1),  // miINT8, miUINT8, miUTF8
        3 | 4 | 17 => Some(2),  // miINT16, miUINT16, miUTF16
        5..=7 | 18 => Some(4),  // miINT32, miUINT32, miSINGLE, miUTF32
        9 | 12 | 13 => Some(8), // miDOUBLE, miINT64, miUINT64
        _ => None,
    }
}

/// The canonical copy being built: little-endian, normal-format tags (but the small-format
/// field-name length `matrw` requires).
struct Out(Vec<u8>);

impl Out {
    fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }

    /// A normal-format sub-element whose values are `es` bytes each, converted from the
    /// file's byte order.
    fn sub(&mut self, ty: u32, data: &[u8], es: usize, endian: Endian) {
        self.u32(ty);
        self.u32(data.len() as u32);
        if endian == Endian::Big && es > 1 {
            for v in data.chunks_exact(es) {
                self.0.extend(v.iter().rev());
            }
        } else {
            self.0.extend_from_slice(data);
        }
        self.0.resize(self.0.len().next_multiple_of(8), 0);
    }
}

/// What the walk found out about an array.
struct Info {
    name: String,
    class: u8,
    flags: u8,
}

/// Validates one top-level element and returns its canonical copy with its name, class and
/// flags (`None` for an empty, nameless element, which is skipped).
fn validate_element(raw: &[u8], endian: Endian) -> Result<Option<Element>, String> {
    let mut r = Reader {
        b: raw,
        pos: 0,
        end: raw.len(),
        endian,
    };
    let mut out = Out(Vec::with_capacity(raw.len()));
    Ok(copy_matrix(&mut r, 0, &mut out)?.map(|i| Element {
        name: i.name,
        class: i.class,
        flags: i.flags,
        bytes: out.0,
    }))
}

/// Validates the `miMATRIX` element at `r.pos`, appends its canonical copy to `out`, and
/// moves past it.
fn copy_matrix(r: &mut Reader<'_>, depth: usize, out: &mut Out) -> Result<Option<Info>, String> {
    if depth > MAX_DEPTH {
        return Err(format!(
            "structs or cells nested deeper than {MAX_DEPTH} levels"
        ));
    }
    if r.remaining() < 8 {
        return Err("truncated array".into());
    }
    let ty = r.u32(r.pos);
    if ty != MI_MATRIX {
        return Err(format!("expected an miMATRIX array, found data type {ty}"));
    }
    let size = r.u32(r.pos + 4) as usize;
    let start = r.pos + 8;
    if size > r.end - start {
        return Err(format!(
            "an array declares {size} bytes, only {} remain",
            r.end - start
        ));
    }
    if !size.is_multiple_of(8) {
        return Err(format!("an array's size {size} is not a multiple of 8"));
    }
    r.pos = start + size;
    let at = out.0.len();
    out.u32(MI_MATRIX);
    out.u32(0); // patched at the end
    let info = copy_body(
        &mut Reader {
            b: r.b,
            pos: start,
            end: start + size,
            endian: r.endian,
        },
        depth,
        out,
    )?;
    let len = (out.0.len() - at - 8) as u32;
    out.0[at + 4..at + 8].copy_from_slice(&len.to_le_bytes());
    Ok(info)
}

/// The sub-elements of an array (`m` spans its body).
fn copy_body(m: &mut Reader<'_>, depth: usize, out: &mut Out) -> Result<Option<Info>, String> {
    let endian = m.endian;
    if m.remaining() == 0 {
        return Ok(None);
    }
    let flags = m.sub("array flags")?;
    if flags.ty != 6 || flags.data.len() != 8 || flags.small {
        return Err("malformed array flags".into());
    }
    out.sub(6, flags.data, 4, endian);
    let word = read_u32(flags.data, 0, endian);
    let cls = (word & 0xff) as u8;
    let fl = ((word >> 8) & 0xff) as u8;
    if cls == class::OBJECT || !(class::CELL..=class::UINT64).contains(&cls) {
        // Objects, function handles, opaque: not validated, copied as they are.
        out.0.extend_from_slice(&m.b[m.pos..m.end]);
        m.pos = m.end;
        return Ok(Some(Info {
            name: String::new(),
            class: cls,
            flags: fl,
        }));
    }
    let dims = m.sub("dimensions")?;
    if dims.ty != 5 || !dims.data.len().is_multiple_of(4) || dims.data.len() < 8 {
        return Err("malformed dimensions".into());
    }
    let mut count: usize = 1;
    for c in dims.data.chunks_exact(4) {
        let d = read_u32(c, 0, endian);
        if d > i32::MAX as u32 {
            return Err("negative dimension".into());
        }
        count = count.checked_mul(d as usize).ok_or("dimensions overflow")?;
    }
    out.sub(5, dims.data, 4, endian);
    let name = m.sub("array name")?;
    if name.ty != 1 {
        return Err("malformed array name".into());
    }
    out.sub(1, name.data, 1, endian);
    let name = std::str::from_utf8(name.data)
        .map_err(|_| "array name is not UTF-8")?
        .trim_end_matches('\0')
        .to_string();
    let ctx = |e: String| {
        if name.is_empty() {
            e
        } else {
            format!("`{name}`: {e}")
        }
    };
    match cls {
        class::STRUCT => {
            let fnl = m.sub("field name length").map_err(ctx)?;
            if fnl.ty != 5 || fnl.data.len() != 4 {
                return Err(ctx("malformed field name length".into()));
            }
            let len = read_u32(fnl.data, 0, endian) as usize;
            if !(1..=64).contains(&len) {
                return Err(ctx(format!("field name length {len} outside 1..=64")));
            }
            out.u32((4 << 16) | 5);
            out.u32(len as u32);
            let names = m.sub("field names").map_err(ctx)?;
            if names.ty != 1 || !names.data.len().is_multiple_of(len) {
                return Err(ctx("malformed field names".into()));
            }
            for f in names.data.chunks_exact(len) {
                std::str::from_utf8(f).map_err(|_| ctx("field name is not UTF-8".into()))?;
            }
            out.sub(1, names.data, 1, endian);
            let n_fields = names.data.len() / len;
            let n = count
                .checked_mul(n_fields)
                .filter(|&n| n <= m.remaining() / 8)
                .ok_or_else(|| ctx("more struct fields than bytes".into()))?;
            for _ in 0..n {
                copy_matrix(m, depth + 1, out).map_err(ctx)?;
            }
        }
        class::CELL => {
            if count > m.remaining() / 8 {
                return Err(ctx("more cells than bytes".into()));
            }
            for _ in 0..count {
                copy_matrix(m, depth + 1, out).map_err(ctx)?;
            }
        }
        class::SPARSE => {
            // Not decoded here: copied as the remaining sub-elements, checked for size only.
            let parts = if fl & flag::COMPLEX != 0 { 4 } else { 3 };
            for part in 0..parts {
                let d = m.sub("sparse data").map_err(ctx)?;
                let es = data_type_size(d.ty)
                    .ok_or_else(|| ctx(format!("sparse part {part}: bad data type")))?;
                out.sub(d.ty, d.data, es, endian);
            }
        }
        _ => {
            let parts = if fl & flag::COMPLEX != 0 { 2 } else { 1 };
            for part in 0..parts {
                let what = if part == 0 {
                    "real part"
                } else {
                    "imaginary part"
                };
                let d = m.sub(what).map_err(ctx)?;
                let es = data_type_size(d.ty)
                    .ok_or_else(|| ctx(format!("{what}: data type {} is not numeric", d.ty)))?;
                if d.ty == 16 {
                    std::str::from_utf8(d.data)
                        .map_err(|_| ctx("character data is not UTF-8".into()))?;
                } else if !d.data.len().is_multiple_of(es) || d.data.len() / es != count {
                    return Err(ctx(format!(
                        "{what} holds {} bytes for {count} values of {es} bytes",
                        d.data.len()
                    )));
                }
                out.sub(d.ty, d.data, es, endian);
            }
        }
    }
    Ok(Some(Info {
        name,
        class: cls,
        flags: fl,
    }))
}
