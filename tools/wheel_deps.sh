#!/usr/bin/env bash
# The wheel builds the library without the command line: no argument parser, PNG encoder,
# plotting library, font, progress bar or Parquet writer (Apache Arrow's crates) in the dependency tree of
# `python/` (the `kid3d` program is behind the facade's `cli` feature, which
# python/Cargo.toml does not enable). The `csv` crate is allowed: the batch's tables are
# written and read back as CSV by the library (`kid3d.batch(..., out=...)`).
set -euo pipefail
cd "$(dirname "$0")/../python"
tree=$(cargo tree --edges normal,build --prefix none --format '{p}')
banned=$(grep -E '^(clap|clap_builder|clap_derive|png|plotters|plotters-backend|plotters-bitmap|ab_glyph|dejavu|image|font-kit|indicatif|console|parquet|arrow-[a-z]+) ' <<<"$tree" | sort -u || true)
if [ -n "$banned" ]; then
  echo "the wheel's dependency tree holds command-line crates:" >&2
  echo "$banned" >&2
  exit 1
fi
echo "wheel dependency tree: no command-line crates ($(wc -l <<<"$tree") entries)"
