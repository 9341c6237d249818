//! What a batch will do: the C3D files found ([`discover`]), read once each for their
//! content hash and a few parameters ([`probe`]), named (subject, session, trial), static
//! trials recognised and paired with the motion trials of their session ([`plan`]).
//!
//! # The rules
//! * **Inputs**: a directory is searched recursively for files whose extension is `c3d`
//!   (any case); a file is taken as it is; anything else is a glob pattern (`*`, `?`,
//!   `[…]`, `**` for any depth) whose matches are taken (directories among them searched).
//!   Files are deduplicated (by canonical path) and sorted by path.
//! * **Names**: the trial is the file's name without its extension; the session is the name
//!   of its directory; the subject is the first non-empty `SUBJECTS:NAMES` of the file, else
//!   the session's name. The manifest overrides any of them.
//! * **Static trials**: a file is static when the manifest says so (`kind` = `static`),
//!   else when its `SUBJECTS:IS_STATIC` is non-zero, its name contains `static` (any case),
//!   or it holds fewer than [`PlanOptions::static_max_frames`] frames.
//! * **Pairing**: a motion trial uses the static of its manifest row (`static` column),
//!   else the static trial of the same subject and session (the first by path when there
//!   are several, with a note), else none.
//! * **Manifest**: a CSV file with a header row and the columns `path` (required; relative
//!   to the manifest's directory or absolute), `kind` (`motion` or `static`), `static`,
//!   `subject`, `session` (optional, empty = not given). Its files are added to the inputs.

use std::collections::{BTreeMap, HashMap, HashSet};
use std::path::{Path, PathBuf};

use rayon::prelude::*;

use crate::error::{BatchError, Result, io};
use crate::job::{FailureKind, TrialFailure, TrialInput};

/// Settings of the planning.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanOptions {
    /// A manifest file (see the module's docs).
    pub manifest: Option<PathBuf>,
    /// Files with fewer frames than this are static trials (default 10).
    pub static_max_frames: usize,
}

impl Default for PlanOptions {
    fn default() -> Self {
        PlanOptions {
            manifest: None,
            static_max_frames: 10,
        }
    }
}

/// A file of the batch, as planned.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannedFile {
    /// What the job is given (for a static trial: its own names, no static).
    pub input: TrialInput,
    /// Whether it is a static trial.
    pub is_static: bool,
    /// The file's content hash ([`content_hash`]); empty when it cannot be read.
    pub hash: String,
    /// The static trial's hash.
    pub static_hash: Option<String>,
    /// Frames, when the file could be read.
    pub frames: Option<usize>,
    /// Why the file (or its static) cannot be processed, found while planning.
    pub failure: Option<TrialFailure>,
    /// Notes of the planning (several static trials …).
    pub notes: Vec<String>,
}

/// Every file of a batch, sorted by path.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Plan {
    /// The files.
    pub files: Vec<PlannedFile>,
}

impl Plan {
    /// The motion trials.
    pub fn motion(&self) -> impl Iterator<Item = &PlannedFile> {
        self.files.iter().filter(|f| !f.is_static)
    }
}

/// The content hash of a file's bytes: XXH3-128, as 32 lowercase hexadecimal digits.
///
/// ```
/// assert_eq!(kid3d_batch::content_hash(b"").len(), 32);
/// assert_ne!(kid3d_batch::content_hash(b"a"), kid3d_batch::content_hash(b"b"));
/// ```
pub fn content_hash(bytes: &[u8]) -> String {
    format!("{:032x}", xxhash_rust::xxh3::xxh3_128(bytes))
}

fn is_c3d(p: &Path) -> bool {
    p.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("c3d"))
}

fn walk(dir: &Path, out: &mut Vec<PathBuf>) -> Result<()> {
    for entry in walkdir::WalkDir::new(dir).sort_by_file_name() {
        let entry = entry.map_err(|e| {
            let path = e.path().unwrap_or(dir).to_path_buf();
            match e.into_io_error() {
                Some(source) => BatchError::Io { path, source },
                None => BatchError::Input {
                    input: dir.display().to_string(),
                    reason: "a directory loop".into(),
                },
            }
        })?;
        if entry.file_type().is_file() && is_c3d(entry.path()) {
            out.push(entry.into_path());
        }
    }
    Ok(())
}

/// The C3D files that `inputs` (directories, files, glob patterns) name, deduplicated and
/// sorted by path (see the module's rules).
///
/// # Errors
/// [`BatchError::Input`] for an input that does not exist and is no valid pattern, or that
/// matches no C3D file; [`BatchError::Io`] for a directory that cannot be read.
pub fn discover<S: AsRef<str>>(inputs: &[S]) -> Result<Vec<PathBuf>> {
    let mut found = Vec::new();
    for input in inputs {
        let input = input.as_ref();
        let p = Path::new(input);
        let before = found.len();
        if p.is_dir() {
            walk(p, &mut found)?;
        } else if p.is_file() {
            found.push(p.to_path_buf());
        } else if input.contains(['*', '?', '[']) {
            let paths = glob::glob(input).map_err(|e| BatchError::Input {
                input: input.to_string(),
                reason: format!("not a valid pattern: {e}"),
            })?;
            for m in paths {
                let m = m.map_err(|e| BatchError::Io {
                    path: e.path().to_path_buf(),
                    source: std::io::Error::new(e.error().kind(), e.error().to_string()),
                })?;
                if m.is_dir() {
                    walk(&m, &mut found)?;
                } else if m.is_file() && is_c3d(&m) {
                    found.push(m);
                }
            }
        } else {
            return Err(BatchError::Input {
                input: input.to_string(),
                reason: "no such file or directory".into(),
            });
        }
        if found.len() == before {
            return Err(BatchError::Input {
                input: input.to_string(),
                reason: "matched no C3D file".into(),
            });
        }
    }
    dedup_sorted(found)
}

fn dedup_sorted(mut found: Vec<PathBuf>) -> Result<Vec<PathBuf>> {
    found.sort();
    let mut seen = HashSet::new();
    let mut out = Vec::with_capacity(found.len());
    for p in found {
        let canonical = p.canonicalize().map_err(io(&p))?;
        if seen.insert(canonical) {
            out.push(p);
        }
    }
    Ok(out)
}

/// A manifest row.
#[derive(Clone, Debug, Default, PartialEq)]
struct ManifestRow {
    kind: Option<bool>,
    static_path: Option<PathBuf>,
    subject: Option<String>,
    session: Option<String>,
}

/// Reads a manifest: canonical path → row.
fn read_manifest(path: &Path) -> Result<(Vec<PathBuf>, HashMap<PathBuf, ManifestRow>)> {
    let bad = |line: usize, reason: String| BatchError::Manifest {
        path: path.to_path_buf(),
        line,
        reason,
    };
    let text = std::fs::read(path).map_err(io(path))?;
    let base = path.parent().unwrap_or(Path::new("."));
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(text.as_slice());
    let header = reader.headers().map_err(|e| bad(1, e.to_string()))?.clone();
    let column = |name: &str| header.iter().position(|h| h.eq_ignore_ascii_case(name));
    let Some(c_path) = column("path") else {
        return Err(bad(1, "no column `path`".into()));
    };
    let known = ["path", "kind", "static", "subject", "session"];
    if let Some(h) = header
        .iter()
        .find(|h| !known.iter().any(|k| h.eq_ignore_ascii_case(k)))
    {
        return Err(bad(
            1,
            format!("unknown column {h:?} (known: {})", known.join(", ")),
        ));
    }
    let (c_kind, c_static, c_subject, c_session) = (
        column("kind"),
        column("static"),
        column("subject"),
        column("session"),
    );
    let resolve = |line: usize, s: &str| -> Result<PathBuf> {
        let p = base.join(s);
        p.canonicalize()
            .map_err(|e| bad(line, format!("{}: {e}", p.display())))
    };
    let mut files = Vec::new();
    let mut rows = HashMap::new();
    for (k, record) in reader.records().enumerate() {
        let line = k + 2;
        let record = record.map_err(|e| bad(line, e.to_string()))?;
        let cell = |c: Option<usize>| {
            c.and_then(|c| record.get(c))
                .filter(|s| !s.is_empty())
                .map(str::to_string)
        };
        let Some(p) = cell(Some(c_path)) else {
            return Err(bad(line, "empty path".into()));
        };
        let canonical = resolve(line, &p)?;
        let kind = match cell(c_kind).as_deref() {
            None => None,
            Some(k) if k.eq_ignore_ascii_case("static") => Some(true),
            Some(k) if k.eq_ignore_ascii_case("motion") => Some(false),
            Some(k) => return Err(bad(line, format!("kind {k:?}: not `motion` or `static`"))),
        };
        let static_path = match cell(c_static) {
            Some(s) => Some(resolve(line, &s)?),
            None => None,
        };
        if kind == Some(true) && static_path.is_some() {
            return Err(bad(line, "a static trial with a static trial".into()));
        }
        files.push(base.join(&p));
        if let Some(s) = &static_path {
            files.push(s.clone());
        }
        let row = ManifestRow {
            kind,
            static_path,
            subject: cell(c_subject),
            session: cell(c_session),
        };
        if rows.insert(canonical.clone(), row).is_some() {
            return Err(bad(
                line,
                format!("{} is listed twice", canonical.display()),
            ));
        }
    }
    Ok((files, rows))
}

/// What [`probe`] learns of a file.
#[derive(Clone, Debug, PartialEq)]
pub struct Probe {
    /// [`content_hash`] of its bytes.
    pub hash: String,
    /// Frames.
    pub frames: usize,
    /// The first non-empty `SUBJECTS:NAMES`.
    pub subject: Option<String>,
    /// `SUBJECTS:IS_STATIC` non-zero.
    pub is_static: bool,
}

/// Reads a file once: its hash, and (as a C3D file) its frames and subject parameters.
///
/// # Errors
/// A [`TrialFailure`] of kind [`FailureKind::Read`] naming the file, with the hash when the
/// bytes could be read but not decoded.
pub fn probe(path: &Path) -> std::result::Result<Probe, (Option<String>, TrialFailure)> {
    let bytes = std::fs::read(path).map_err(|e| {
        (
            None,
            TrialFailure::new(FailureKind::Read, format!("{}: {e}", path.display())),
        )
    })?;
    let hash = content_hash(&bytes);
    let c3d = kid3d_c3d::from_bytes(&bytes, &kid3d_c3d::ReadOptions::default()).map_err(|e| {
        (
            Some(hash.clone()),
            TrialFailure::new(FailureKind::Read, e.in_file(path).to_string()),
        )
    })?;
    let subject = c3d
        .parameters
        .string_list("SUBJECTS", "NAMES")
        .into_iter()
        .map(|s| s.trim().to_string())
        .find(|s| !s.is_empty());
    let is_static = c3d
        .parameters
        .number_list("SUBJECTS", "IS_STATIC")
        .is_some_and(|v| v.iter().any(|x| *x != 0.0));
    Ok(Probe {
        hash,
        frames: c3d.n_frames,
        subject,
        is_static,
    })
}

fn name_of(p: &Path) -> String {
    p.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}

fn dir_name(p: &Path) -> String {
    p.parent()
        .and_then(|d| {
            let d = if d.as_os_str().is_empty() {
                Path::new(".")
            } else {
                d
            };
            d.canonicalize().ok()
        })
        .and_then(|d| d.file_name().map(|s| s.to_string_lossy().into_owned()))
        .unwrap_or_default()
}

/// Plans a batch over `inputs` (see the module's rules): discovery, the manifest, one
/// [`probe`] of each file (in parallel on the current rayon pool), names, static trials
/// and their pairing. Files that cannot be read are planned as failed, not errors.
///
/// # Errors
/// As [`discover`]; [`BatchError::Manifest`] for a malformed manifest;
/// [`BatchError::DuplicateTrial`] when two files get the same subject, session and trial.
pub fn plan<S: AsRef<str>>(inputs: &[S], options: &PlanOptions) -> Result<Plan> {
    let mut paths = if inputs.is_empty() {
        Vec::new()
    } else {
        discover(inputs)?
    };
    let (extra, manifest) = match &options.manifest {
        Some(m) => read_manifest(m)?,
        None => (Vec::new(), HashMap::new()),
    };
    if paths.is_empty() && extra.is_empty() {
        return Err(BatchError::Input {
            input: String::new(),
            reason: "no input given".into(),
        });
    }
    paths.extend(extra);
    let paths = dedup_sorted(paths)?;
    let canonical: Vec<PathBuf> = paths
        .iter()
        .map(|p| p.canonicalize().map_err(io(p)))
        .collect::<Result<_>>()?;
    let probes: Vec<_> = paths.par_iter().map(|p| probe(p)).collect();
    let named_static: HashSet<&PathBuf> = manifest
        .values()
        .filter_map(|r| r.static_path.as_ref())
        .collect();

    let mut files: Vec<PlannedFile> = Vec::with_capacity(paths.len());
    for ((path, canon), probe) in paths.iter().zip(&canonical).zip(probes) {
        let row = manifest.get(canon).cloned().unwrap_or_default();
        let session = row.session.clone().unwrap_or_else(|| dir_name(path));
        let (hash, frames, file_subject, file_static, failure) = match probe {
            Ok(p) => (p.hash, Some(p.frames), p.subject, p.is_static, None),
            Err((hash, f)) => (hash.unwrap_or_default(), None, None, false, Some(f)),
        };
        let subject = row
            .subject
            .clone()
            .or(file_subject)
            .unwrap_or_else(|| session.clone());
        let trial = name_of(path);
        let is_static = row.kind.unwrap_or_else(|| {
            named_static.contains(canon)
                || file_static
                || trial.to_lowercase().contains("static")
                || frames.is_some_and(|n| n < options.static_max_frames)
        });
        files.push(PlannedFile {
            input: TrialInput {
                path: path.clone(),
                static_path: row.static_path.clone(),
                subject,
                session,
                trial,
            },
            is_static,
            hash,
            static_hash: None,
            frames,
            failure,
            notes: Vec::new(),
        });
    }

    // unique keys
    let mut keys: HashMap<(String, String, String), usize> = HashMap::new();
    for (i, f) in files.iter().enumerate() {
        let k = (
            f.input.subject.clone(),
            f.input.session.clone(),
            f.input.trial.clone(),
        );
        if let Some(&j) = keys.get(&k) {
            return Err(BatchError::DuplicateTrial {
                subject: k.0,
                session: k.1,
                trial: k.2,
                first: files[j].input.path.clone(),
                second: f.input.path.clone(),
            });
        }
        keys.insert(k, i);
    }

    // pairing
    let by_canonical: HashMap<&PathBuf, usize> =
        canonical.iter().enumerate().map(|(i, c)| (c, i)).collect();
    let mut statics: BTreeMap<(String, String), Vec<usize>> = BTreeMap::new();
    for (i, f) in files.iter().enumerate() {
        if f.is_static {
            statics
                .entry((f.input.subject.clone(), f.input.session.clone()))
                .or_default()
                .push(i);
        }
    }
    for i in 0..files.len() {
        if files[i].is_static {
            continue;
        }
        let given = manifest
            .get(&canonical[i])
            .and_then(|r| r.static_path.as_ref());
        let s = match given {
            Some(s) => Some(by_canonical[s]),
            None => {
                let key = (
                    files[i].input.subject.clone(),
                    files[i].input.session.clone(),
                );
                match statics.get(&key).map(Vec::as_slice) {
                    Some([only]) => Some(*only),
                    Some([first, rest @ ..]) => {
                        let note = format!(
                            "{} static trials in session {:?} of {:?}: used {} (give the others in a manifest)",
                            rest.len() + 1,
                            key.1,
                            key.0,
                            files[*first].input.path.display()
                        );
                        files[i].notes.push(note);
                        Some(*first)
                    }
                    _ => None,
                }
            }
        };
        if let Some(s) = s {
            if !files[s].is_static {
                return Err(BatchError::Manifest {
                    path: options.manifest.clone().unwrap_or_default(),
                    line: 0,
                    reason: format!(
                        "{} is the static trial of {} but its row says kind = motion",
                        files[s].input.path.display(),
                        files[i].input.path.display()
                    ),
                });
            }
            let (sp, sh, sf) = (
                files[s].input.path.clone(),
                files[s].hash.clone(),
                files[s].failure.clone(),
            );
            let f = &mut files[i];
            f.input.static_path = Some(sp.clone());
            f.static_hash = Some(sh);
            if f.failure.is_none()
                && let Some(sf) = sf
            {
                f.failure = Some(TrialFailure::new(
                    FailureKind::Static,
                    format!("static trial {}: {}", sp.display(), sf.message),
                ));
            }
        }
    }
    Ok(Plan { files })
}
