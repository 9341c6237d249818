//! Decoding and encoding the parameter section (C3D user guide, "The parameter section").
//!
//! The section starts with four bytes (two reserved, the number of 512-byte blocks, the
//! processor type 83 + n), followed by a chain of items. Each item is
//! `[name length (i8, negative: locked)] [id (i8, negative: group)] [name] [offset (i16)]`
//! then, for a group, `[description length] [description]`, and for a parameter
//! `[type] [number of dimensions] [dimensions] [data] [description length] [description]`.
//! The offset counts from its own first byte to the next item; 0 ends the chain, as does a
//! name length of 0.

use crate::error::{C3dError, Result};
use crate::parameter::{Group, Parameter, ParameterData, Parameters, trim};
use crate::processor::Processor;
use crate::warning::{WarningCode, Warnings};

/// One decoded item of the chain.
enum Item {
    Group {
        id: u8,
        group: Group,
    },
    Parameter {
        group_id: u8,
        offset: u64,
        parameter: Parameter,
    },
}

/// Parses the chain starting at `start` (after the 4-byte section header) up to `limit`
/// (exclusive, at most the file length). Returns the groups and where the chain ended.
pub(crate) fn parse(
    b: &[u8],
    start: usize,
    limit: usize,
    declared_end: usize,
    p: Processor,
    warn: &mut Warnings,
) -> Result<Parameters> {
    let len = b.len();
    let limit = limit.min(len);
    let mut items = Vec::new();
    let mut pos = start;
    let mut beyond_declared = false;
    loop {
        if pos + 2 > limit {
            if pos < len {
                warn.push(
                    WarningCode::ParameterChain,
                    format!(
                        "the parameter chain has no terminator before offset {limit}; it is ended there"
                    ),
                );
            }
            break;
        }
        let raw_len = b[pos] as i8;
        let raw_id = b[pos + 1] as i8;
        if raw_len == 0 {
            break;
        }
        if raw_id == 0 {
            warn.push(
                WarningCode::ParameterChain,
                format!("item at offset {pos} has group id 0; the chain is ended there"),
            );
            break;
        }
        if pos >= declared_end && !beyond_declared {
            beyond_declared = true;
            warn.push(
                WarningCode::ParameterChain,
                format!(
                    "the parameter chain runs past its declared blocks (ending at offset {declared_end}); read on to offset {limit}"
                ),
            );
        }
        let name_len = usize::from(raw_len.unsigned_abs());
        let off_pos = pos + 2 + name_len;
        if off_pos + 2 > limit {
            return Err(C3dError::ParameterChain {
                offset: pos as u64,
                reason: format!(
                    "its name and offset need bytes up to {} but the section ends at {limit}",
                    off_pos + 2
                ),
            });
        }
        let name = trim(&b[pos + 2..off_pos]);
        let offset = p.i16([b[off_pos], b[off_pos + 1]]);
        if offset < 0 {
            return Err(C3dError::ParameterChain {
                offset: pos as u64,
                reason: format!(
                    "{name}: offset to the next item {offset} points backwards (a cyclic chain)"
                ),
            });
        }
        let next = (offset > 0).then(|| off_pos + offset as usize);
        let item_end = match next {
            Some(n) if n <= limit => n,
            _ => limit,
        };
        let body = &b[off_pos + 2..item_end.max(off_pos + 2)];
        let locked = raw_len < 0;
        if raw_id < 0 {
            let (description, _) = description(body, 0);
            items.push(Item::Group {
                id: raw_id.unsigned_abs(),
                group: Group {
                    id: raw_id.unsigned_abs(),
                    name: name.clone(),
                    description,
                    locked,
                    parameters: Vec::new(),
                },
            });
        } else if let Some(parameter) = parameter(body, &name, locked, pos, p, warn) {
            items.push(Item::Parameter {
                group_id: raw_id as u8,
                offset: pos as u64,
                parameter,
            });
        }
        match next {
            Some(n) if n < limit => pos = n,
            Some(n) if n > len => {
                warn.push(
                    WarningCode::ParameterChain,
                    format!(
                        "{name} at offset {pos}: the next item would be at offset {n}, past the end of the file; the chain is ended there"
                    ),
                );
                break;
            }
            Some(n) => {
                if n < len {
                    warn.push(
                        WarningCode::ParameterChain,
                        format!(
                            "the parameter chain continues at offset {n}, in the data section; it is ended there"
                        ),
                    );
                }
                break;
            }
            None => break,
        }
    }
    Ok(assemble(items, warn))
}

/// The description at `body[at]` (length byte, text); `("", at)` when absent.
fn description(body: &[u8], at: usize) -> (String, bool) {
    let Some(&n) = body.get(at) else {
        return (String::new(), false);
    };
    let end = (at + 1 + usize::from(n)).min(body.len());
    (
        trim(&body[at + 1..end]),
        at + 1 + usize::from(n) <= body.len(),
    )
}

fn parameter(
    body: &[u8],
    name: &str,
    locked: bool,
    pos: usize,
    p: Processor,
    warn: &mut Warnings,
) -> Option<Parameter> {
    let mut bad = |why: String| {
        warn.push(
            WarningCode::MalformedParameter,
            format!("parameter {name} at offset {pos}: {why}; it is skipped"),
        );
        None
    };
    if body.len() < 2 {
        return bad("its type and dimensions run past the next item".into());
    }
    let code = body[0] as i8;
    let size: usize = match code {
        -1 | 1 => 1,
        2 => 2,
        4 => 4,
        t => return bad(format!("unknown type {t}")),
    };
    let ndims = usize::from(body[1]);
    if ndims > 7 {
        return bad(format!("{ndims} dimensions (at most 7)"));
    }
    if body.len() < 2 + ndims {
        return bad("its dimensions run past the next item".into());
    }
    let dimensions: Vec<usize> = body[2..2 + ndims].iter().map(|&d| usize::from(d)).collect();
    let count: u64 = dimensions.iter().map(|&d| d as u64).product();
    let bytes = count * size as u64;
    let data_start = 2 + ndims;
    let available = (body.len() - data_start) as u64;
    if bytes > available {
        return bad(format!(
            "dimensions {dimensions:?} need {bytes} bytes of data but the item holds {available}"
        ));
    }
    let raw = &body[data_start..data_start + bytes as usize];
    let data = match code {
        -1 => ParameterData::Char(raw.to_vec()),
        1 => ParameterData::Byte(raw.to_vec()),
        2 => ParameterData::Int16(raw.chunks_exact(2).map(|c| p.i16([c[0], c[1]])).collect()),
        _ => ParameterData::Float(
            raw.chunks_exact(4)
                .map(|c| p.f32_single([c[0], c[1], c[2], c[3]]))
                .collect(),
        ),
    };
    let (description, _complete) = description(body, data_start + bytes as usize);
    Some(Parameter {
        name: name.to_string(),
        description,
        locked,
        dimensions,
        data,
    })
}

/// Groups the items: parameters under their group (by id), duplicate groups merged.
fn assemble(items: Vec<Item>, warn: &mut Warnings) -> Parameters {
    let mut params = Parameters::default();
    // id → index in params.groups
    let mut by_id: [Option<usize>; 128] = [None; 128];
    let mut pending = Vec::new();
    for item in items {
        match item {
            Item::Group { id, group } => {
                let id = usize::from(id.min(127));
                if by_id[id].is_some() {
                    warn.push(
                        WarningCode::Duplicate,
                        format!(
                            "group id {id} defined twice (second: {}); the first definition is kept",
                            group.name
                        ),
                    );
                    continue;
                }
                if let Some(i) = params
                    .groups
                    .iter()
                    .position(|g| g.name.eq_ignore_ascii_case(&group.name))
                {
                    warn.push(
                        WarningCode::Duplicate,
                        format!(
                            "group {} defined twice (ids {} and {id}); their parameters are merged",
                            group.name, params.groups[i].id
                        ),
                    );
                    by_id[id] = Some(i);
                } else {
                    by_id[id] = Some(params.groups.len());
                    params.groups.push(group);
                }
            }
            Item::Parameter {
                group_id,
                offset,
                parameter,
            } => pending.push((group_id, offset, parameter)),
        }
    }
    let mut orphans: Vec<(u8, usize)> = Vec::new();
    let mut dups: Vec<(usize, Vec<String>)> = Vec::new();
    for (gid, _offset, parameter) in pending {
        match by_id[usize::from(gid.min(127))] {
            Some(i) => {
                let g = &mut params.groups[i];
                if g.get(&parameter.name).is_some() {
                    match dups.iter_mut().find(|(gi, _)| *gi == i) {
                        Some((_, names)) => names.push(parameter.name),
                        None => dups.push((i, vec![parameter.name])),
                    }
                } else {
                    g.parameters.push(parameter);
                }
            }
            None => match orphans.iter_mut().find(|(g, _)| *g == gid) {
                Some((_, n)) => *n += 1,
                None => orphans.push((gid, 1)),
            },
        }
    }
    for (i, names) in dups {
        let shown: Vec<&str> = names.iter().take(8).map(String::as_str).collect();
        warn.push(
            WarningCode::Duplicate,
            format!(
                "{} parameters of group {} are defined twice ({}{}); the first definitions are kept",
                names.len(),
                params.groups[i].name,
                shown.join(", "),
                if names.len() > shown.len() { ", ..." } else { "" }
            ),
        );
    }
    for (gid, n) in orphans {
        warn.push(
            WarningCode::OrphanParameter,
            format!("{n} parameters refer to undefined group {gid}; they are ignored"),
        );
    }
    params
}

/// Encodes the parameter section (Intel) starting with its 4-byte header; the result is
/// padded to whole blocks. Group ids are renumbered 1, 2, … in order.
pub(crate) fn encode(params: &Parameters) -> Result<Vec<u8>> {
    let mut out = vec![0x01, 0x50, 0, Processor::Intel.code()];
    if params.groups.len() > 127 {
        return Err(C3dError::InvalidInput {
            what: "parameters".into(),
            reason: format!("{} groups, at most 127", params.groups.len()),
        });
    }
    let mut items: Vec<Vec<u8>> = Vec::new();
    for (gi, g) in params.groups.iter().enumerate() {
        let id = (gi + 1) as i8;
        let mut it = name_part(&g.name, g.locked, -id, "group")?;
        push_description(&mut it, &g.description);
        items.push(it);
    }
    for (gi, g) in params.groups.iter().enumerate() {
        let id = (gi + 1) as i8;
        for prm in &g.parameters {
            let what = format!("parameter {}:{}", g.name, prm.name);
            let mut it = name_part(&prm.name, prm.locked, id, &what)?;
            it.push(prm.data.type_code() as u8);
            if prm.dimensions.len() > 7 || prm.dimensions.iter().any(|&d| d > 255) {
                return Err(C3dError::InvalidInput {
                    what,
                    reason: format!(
                        "dimensions {:?}: at most 7, each at most 255",
                        prm.dimensions
                    ),
                });
            }
            let count: usize = prm.dimensions.iter().product();
            if count != prm.data.len() {
                return Err(C3dError::InvalidInput {
                    what,
                    reason: format!(
                        "dimensions {:?} hold {count} values but the data has {}",
                        prm.dimensions,
                        prm.data.len()
                    ),
                });
            }
            it.push(prm.dimensions.len() as u8);
            it.extend(prm.dimensions.iter().map(|&d| d as u8));
            match &prm.data {
                ParameterData::Char(v) | ParameterData::Byte(v) => it.extend_from_slice(v),
                ParameterData::Int16(v) => it.extend(v.iter().flat_map(|x| x.to_le_bytes())),
                ParameterData::Float(v) => it.extend(v.iter().flat_map(|x| x.to_le_bytes())),
            }
            push_description(&mut it, &prm.description);
            items.push(it);
        }
    }
    let n = items.len();
    for (i, mut it) in items.into_iter().enumerate() {
        let name_len = usize::from((it[0] as i8).unsigned_abs());
        let off_pos = 2 + name_len;
        let next = if i + 1 == n { 0 } else { it.len() - off_pos };
        let next = i16::try_from(next).map_err(|_| C3dError::InvalidInput {
            what: "parameter".into(),
            reason: format!("an item of {} bytes (at most 32,767)", it.len()),
        })?;
        it[off_pos..off_pos + 2].copy_from_slice(&next.to_le_bytes());
        out.extend_from_slice(&it);
    }
    // Terminator (a zero name length), then pad to whole blocks.
    out.extend_from_slice(&[0, 0]);
    let blocks = out.len().div_ceil(512);
    if blocks > 255 {
        return Err(C3dError::InvalidInput {
            what: "parameters".into(),
            reason: format!("{blocks} blocks, at most 255"),
        });
    }
    out.resize(blocks * 512, 0);
    out[2] = blocks as u8;
    Ok(out)
}

fn name_part(name: &str, locked: bool, id: i8, what: &str) -> Result<Vec<u8>> {
    let bytes: Option<Vec<u8>> = name.chars().map(|c| u8::try_from(c).ok()).collect();
    let Some(bytes) = bytes.filter(|b| !b.is_empty() && b.len() <= 127) else {
        return Err(C3dError::InvalidInput {
            what: what.to_string(),
            reason: format!("name {name:?}: 1 to 127 Latin-1 characters"),
        });
    };
    let l = bytes.len() as i8;
    let mut it = vec![if locked { (-l) as u8 } else { l as u8 }, id as u8];
    it.extend_from_slice(&bytes);
    it.extend_from_slice(&[0, 0]);
    Ok(it)
}

fn push_description(it: &mut Vec<u8>, d: &str) {
    let d: Vec<u8> = d.chars().map(|c| u8::try_from(c).unwrap_or(b'?')).collect();
    let n = d.len().min(255);
    it.push(n as u8);
    it.extend_from_slice(&d[..n]);
}
