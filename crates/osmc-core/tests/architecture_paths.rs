//! docs/ARCHITECTURE.md names files and directories in backticks (`crates/osmc-sim`,
//! `tests/control_registry.rs`, `spatial/crba.rs`, `derivatives.rs`, …) and docs pages in
//! plain text (docs/weights.md); every one of them must exist, so that moving or renaming a
//! file without updating the document fails here.
//!
//! A name with a `/` is resolved against the repository root and the directories the
//! document writes paths relative to (the crates, their `src/`, osmc-core's `coords/` and `coords/mlp/`); a bare
//! file name (`chain.rs`, `mujoco_run.py`) must be a file somewhere in the crates, benches,
//! trainer or tests.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The directories paths in the document are written relative to, after the root.
const BASES: &[&str] = &[
    "",
    "crates/osmc-core",
    "crates/osmc-core/src",
    "crates/osmc-core/src/coords",
    "crates/osmc-core/src/coords/mlp",
    "crates/osmc-core/src/planar",
    "crates/osmc-core/src/spatial",
    "crates/osmc-sim",
    "crates/osmc-sim/src",
    "crates/osmc-py",
    "crates/osmc-py/src",
    "crates/osmc-py/python/osmc",
];

/// Where a bare file name may live (searched recursively).
const SEARCHED: &[&str] = &["crates", "benches", "trainer", "tests", "docs", "scripts"];

/// File extensions that make a backticked word without a `/` a file name.
const EXTENSIONS: &[&str] = &["rs", "md", "py", "pyi", "toml", "sh"];

/// The document without its fenced code blocks (they show code, not the file list).
fn prose(doc: &str) -> String {
    let mut out = String::new();
    let mut fenced = false;
    for line in doc.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
        } else if !fenced {
            out.push_str(line);
            out.push('\n');
        }
    }
    out
}

/// Whether a backticked span is a repository path: one word of path characters, starting
/// with a letter or digit (not `/arm`, a log topic, nor `.pyi`, an extension), and either
/// holding a `/` or ending in a known file extension.
fn is_path(span: &str) -> bool {
    let path_chars = span
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || matches!(c, '/' | '_' | '-' | '.'));
    let starts_well = span
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_alphanumeric() || c == '_');
    let has_extension = span
        .rsplit_once('.')
        .is_some_and(|(stem, ext)| !stem.is_empty() && EXTENSIONS.contains(&ext));
    path_chars && starts_well && (span.contains('/') || has_extension)
}

/// The paths the document names: backticked spans that are paths, and `docs/….md` in prose.
fn named_paths(doc: &str) -> BTreeSet<String> {
    let mut paths = BTreeSet::new();
    // Odd pieces between backticks are code spans (which may wrap onto the next line).
    for (i, piece) in prose(doc).split('`').enumerate() {
        if i % 2 == 1 {
            if is_path(piece) {
                paths.insert(piece.to_string());
            }
        } else {
            for word in piece.split(|c: char| c.is_whitespace() || "(),;:".contains(c)) {
                let word = word.trim_end_matches(['.', '\'']);
                let word = word.strip_suffix("'s").unwrap_or(word);
                if word.starts_with("docs/") && word.ends_with(".md") {
                    paths.insert(word.to_string());
                }
            }
        }
    }
    paths
}

/// Every file name under `dir`, recursively (build output and virtualenvs skipped).
fn file_names(dir: &Path, out: &mut BTreeSet<String>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let path = entry.path();
        if path.is_dir() {
            if !matches!(name.as_str(), "target" | ".venv" | ".git" | "node_modules") {
                file_names(&path, out);
            }
        } else {
            out.insert(name);
        }
    }
}

#[test]
fn every_path_named_in_the_architecture_document_exists() {
    let root = root();
    let doc = std::fs::read_to_string(root.join("docs/ARCHITECTURE.md"))
        .expect("docs/ARCHITECTURE.md is readable");
    let paths = named_paths(&doc);
    assert!(
        paths.len() > 50,
        "only {} paths found: is the extraction broken? {paths:?}",
        paths.len()
    );
    let mut names = BTreeSet::new();
    for dir in SEARCHED {
        file_names(&root.join(dir), &mut names);
    }
    let missing: Vec<&String> = paths
        .iter()
        .filter(|p| {
            if p.contains('/') {
                !BASES.iter().any(|base| root.join(base).join(p).exists())
            } else {
                !names.contains(p.as_str())
            }
        })
        .collect();
    assert!(
        missing.is_empty(),
        "docs/ARCHITECTURE.md names paths that do not exist (relative to the root or to {:?}): {missing:?}",
        &BASES[1..]
    );
}

#[test]
fn the_path_filter_keeps_paths_and_drops_code() {
    for path in [
        "crates/osmc-sim",
        "tests/control_registry.rs",
        "spatial/crba.rs",
        "chain.rs",
        "mujoco_run.py",
        "benches/",
        "BASELINES.md",
    ] {
        assert!(is_path(path), "{path}");
    }
    for code in [
        "/arm",
        ".pyi",
        "x₀ ⊕ δ",
        "control::REGISTRY",
        "kind = \"jacobian_transpose\"",
        "Coordinates.load",
        "\"planar\" | \"spatial\"",
    ] {
        assert!(!is_path(code), "{code}");
    }
    let found = named_paths(
        "a `spatial/` b `x::y` see docs/logs.md, docs/weights.md's and (docs/nullspace.md)\n```rust\n`in/code.rs`\n```\n`cargo\n  doc` `tests/x.rs`\n",
    );
    let want: BTreeSet<String> = [
        "docs/logs.md",
        "docs/nullspace.md",
        "docs/weights.md",
        "spatial/",
        "tests/x.rs",
    ]
    .map(String::from)
    .into();
    assert_eq!(found, want);
}

/// The non-test source of every `.rs` file under `dir`: each file's text up to its
/// `#[cfg(test)]` module (unit tests may build any robot).
fn sources(dir: &Path, out: &mut Vec<(PathBuf, String)>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .expect("a source directory")
        .flatten()
        .map(|e| e.path())
        .collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            sources(&path, out);
        } else if path.extension().is_some_and(|x| x == "rs") {
            let text = std::fs::read_to_string(&path).expect("readable source");
            let code = match text.find("#[cfg(test)]") {
                Some(i) => text[..i].to_string(),
                None => text,
            };
            out.push((path, code));
        }
    }
}

#[test]
fn the_layers_import_downwards_only() {
    // In osmc-core, coords/, linalg/, the robot models and task import nothing from
    // control/; coords/ names no concrete robot type (its robot-specific parts live with
    // the robot: planar/analytic.rs, spatial/record.rs, found through `RobotModel`).
    let src = root().join("crates/osmc-core/src");
    let mut files = Vec::new();
    for dir in ["coords", "linalg", "planar", "spatial"] {
        sources(&src.join(dir), &mut files);
    }
    for file in ["robot.rs", "task.rs"] {
        let path = src.join(file);
        files.push((
            path.clone(),
            std::fs::read_to_string(&path).expect("readable"),
        ));
    }
    assert!(files.len() > 40, "only {} files found", files.len());
    let mut offences = Vec::new();
    for (path, code) in &files {
        let rel = path
            .strip_prefix(&src)
            .expect("under src")
            .display()
            .to_string();
        for line in code.lines().filter(|l| !l.trim_start().starts_with("//")) {
            if line.contains("crate::control") {
                offences.push(format!("{rel}: {}", line.trim()));
            }
            if rel.starts_with("coords")
                && [
                    "PlanarChain",
                    "SpatialChain",
                    "crate::planar",
                    "crate::spatial::SpatialChain",
                ]
                .iter()
                .any(|t| line.contains(t))
            {
                offences.push(format!("{rel}: {}", line.trim()));
            }
        }
    }
    assert!(
        offences.is_empty(),
        "imports against the layering: {offences:#?}"
    );
}
