//! The floors and the rooms hold.
//!
//! Between crates: each crate of the workspace depends only on the crates below it in the
//! table of floors in `src/lib.rs`'s doc (the compiler forbids cycles; this holds the order).
//! Inside a crate of several rooms (`shipcast-core`, `shipcast-ingest`, `shipcast-daemon`,
//! `shipcast-offline`):
//! every module imports only from modules listed before it in the table of rooms in that
//! crate's `lib.rs` doc (the one place the order is written down). Every `crate::<module>` path
//! and every `super::` path that climbs out of a top-level module, in code and in
//! `#[cfg(test)]` code alike (comments and doc comments are skipped), is an edge.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

/// The modules in the order of the table in a `lib.rs` doc (rows `//! | tier | [`name`] | …`).
fn layer_order(lib: &str) -> Vec<String> {
    lib.lines()
        .filter_map(|l| l.strip_prefix("//! | "))
        .filter_map(|row| {
            let cell = row.split('|').nth(1)?.trim();
            let name = cell.strip_prefix("[`")?.strip_suffix("`]")?;
            Some(name.to_owned())
        })
        .collect()
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in fs::read_dir(dir).expect("read src") {
        let p = entry.expect("entry").path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// The module path of a file under `src/`: `a.rs`, `a/mod.rs` → `[a]`; `a/b.rs` → `[a, b]`.
fn module_path(rel: &Path) -> Vec<String> {
    let mut parts: Vec<String> = rel
        .iter()
        .map(|c| c.to_string_lossy().into_owned())
        .collect();
    let last = parts.pop().unwrap_or_default();
    let stem = last.trim_end_matches(".rs");
    if stem != "mod" {
        parts.push(stem.to_owned());
    }
    parts
}

/// The code of a line without its `//` comment (strings containing `//` are rare enough in this
/// code base that a naive cut is fine; a false cut can only hide an edge after it on the line).
fn code(line: &str) -> &str {
    match line.find("//") {
        Some(i) => &line[..i],
        None => line,
    }
}

/// The top-level modules one file imports from: `(module, line number)` per edge.
fn edges(file_module: &[String], text: &str, known: &[String]) -> Vec<(String, usize)> {
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let c = code(line);
        let mut rest = c;
        while let Some(i) = rest.find("crate::") {
            let before = rest[..i].chars().last();
            let tail = &rest[i + "crate::".len()..];
            rest = tail;
            if before.is_some_and(|ch| ch.is_alphanumeric() || ch == '_') {
                continue; // e.g. `shipcast_crate::` or `$crate::`
            }
            let name: String = tail
                .chars()
                .take_while(|ch| ch.is_alphanumeric() || *ch == '_')
                .collect();
            if known.contains(&name) {
                out.push((name, n + 1));
            }
        }
        // `super::super::x` from `a/b/c.rs` stays in `a`; from `a/b.rs`, `super::x` is `a::x`:
        // only a climb above the top-level module names another module.
        let mut rest = c;
        while let Some(i) = rest.find("super::") {
            let mut tail = &rest[i..];
            let mut ups = 0;
            while let Some(t) = tail.strip_prefix("super::") {
                ups += 1;
                tail = t;
            }
            rest = tail;
            if ups >= file_module.len() {
                let name: String = tail
                    .chars()
                    .take_while(|ch| ch.is_alphanumeric() || *ch == '_')
                    .collect();
                if known.contains(&name) {
                    out.push((name, n + 1));
                }
            }
        }
    }
    out
}

/// Every back-edge in the tree at `src`: `file:line: a imports b (b is above a)`.
fn back_edges(src: &Path) -> Vec<String> {
    let lib = fs::read_to_string(src.join("lib.rs")).expect("lib.rs");
    let order = layer_order(&lib);
    let rank: BTreeMap<&str, usize> = order
        .iter()
        .enumerate()
        .map(|(i, m)| (m.as_str(), i))
        .collect();
    let mut files = Vec::new();
    rust_files(src, &mut files);
    files.sort();
    let mut bad = Vec::new();
    for f in files {
        let rel = f.strip_prefix(src).expect("under src");
        if rel == Path::new("lib.rs") || rel == Path::new("main.rs") {
            continue; // the crate roots
        }
        let module = module_path(rel);
        let Some(top) = module.first() else {
            continue;
        };
        let Some(&own) = rank.get(top.as_str()) else {
            bad.push(format!(
                "{}: module `{top}` is not in the table of {}",
                src.join(rel).display(),
                src.join("lib.rs").display()
            ));
            continue;
        };
        let text = fs::read_to_string(&f).expect("read");
        for (to, line) in edges(&module, &text, &order) {
            if to != *top && rank[to.as_str()] > own {
                bad.push(format!(
                    "{}:{line}: `{top}` imports `{to}`, which is above it in {}",
                    src.join(rel).display(),
                    src.join("lib.rs").display()
                ));
            }
        }
    }
    bad
}

/// The crates whose `lib.rs` carries a table of rooms.
const ROOMED: [&str; 4] = [
    "crates/core/src",
    "crates/ingest/src",
    "crates/daemon/src",
    "crates/offline/src",
];

/// The workspace's crates from the bottom floor up, with their directories.
const FLOORS: [(&str, &str); 7] = [
    ("shipcast-msg", "crates/msg"),
    ("shipcast-core", "crates/core"),
    ("shipcast-ingest", "crates/ingest"),
    ("shipcast-voyage", "crates/voyage"),
    ("shipcast-daemon", "crates/daemon"),
    ("shipcast-offline", "crates/offline"),
    ("shipcast", "."),
];

#[test]
fn each_table_lists_every_module_of_its_lib_rs() {
    for src in ROOMED {
        let lib = fs::read_to_string(Path::new(src).join("lib.rs")).expect("lib.rs");
        let mut order = layer_order(&lib);
        let mut declared: Vec<String> = lib
            .lines()
            .filter_map(|l| l.strip_prefix("pub mod "))
            .map(|l| l.trim_end_matches(';').to_owned())
            .collect();
        order.sort();
        declared.sort();
        assert!(!order.is_empty(), "{src}/lib.rs has no table of rooms");
        assert_eq!(
            order, declared,
            "{src}: the table of rooms and the `pub mod`s differ"
        );
    }
}

#[test]
fn dependencies_point_down_the_layers() {
    let bad: Vec<String> = ROOMED
        .iter()
        .flat_map(|src| back_edges(Path::new(src)))
        .collect();
    assert!(bad.is_empty(), "back-edges:\n{}", bad.join("\n"));
}

/// The `shipcast-*` crates a manifest's `[dependencies]` names (not its dev-dependencies).
fn floor_dependencies(manifest: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut in_deps = false;
    for line in manifest.lines() {
        let l = line.trim();
        if l.starts_with('[') {
            in_deps = l == "[dependencies]";
            continue;
        }
        if in_deps
            && let Some(name) = l.split(['.', ' ', '=']).next()
            && name.starts_with("shipcast")
        {
            out.push(name.to_owned());
        }
    }
    out
}

#[test]
fn crates_depend_only_on_the_floors_below() {
    for (i, (name, dir)) in FLOORS.iter().enumerate() {
        let manifest = fs::read_to_string(Path::new(dir).join("Cargo.toml")).expect("manifest");
        let below: Vec<&str> = FLOORS[..i].iter().map(|(n, _)| *n).collect();
        for dep in floor_dependencies(&manifest) {
            assert!(
                below.contains(&dep.as_str()),
                "{dir}/Cargo.toml: {name} depends on {dep}, which is not below it"
            );
        }
    }
    // The check can fail: the daemon naming the offline crate.
    assert_eq!(
        floor_dependencies(
            "[dependencies]\nshipcast-offline.workspace = true\n[dev-dependencies]\nshipcast-x = 1\n"
        ),
        ["shipcast-offline"]
    );
}

/// The check itself can fail: a copy of a small tree with one deliberate back-edge.
#[test]
fn a_back_edge_is_found() {
    let dir = tempfile::tempdir().expect("tempdir");
    let src = dir.path();
    fs::write(
        src.join("lib.rs"),
        "//! | tier | module | owns |\n//! | --- | --- | --- |\n//! | 0 | [`waves`] | seas |\n\
         //! | 1 | [`model`] | lstm |\npub mod waves;\npub mod model;\n",
    )
    .expect("lib");
    fs::create_dir(src.join("waves")).expect("dir");
    fs::write(
        src.join("waves/mod.rs"),
        "mod sea;\n// crate::model in a comment is no edge\n",
    )
    .expect("waves");
    fs::write(
        src.join("waves/sea.rs"),
        "use super::super::model::Lstm; // climbs out of waves\n",
    )
    .expect("sea");
    fs::write(src.join("model.rs"), "use crate::waves::Sea;\n").expect("model");
    let bad = back_edges(src);
    assert_eq!(bad.len(), 1, "{bad:?}");
    assert!(
        bad[0].contains("waves/sea.rs:1: `waves` imports `model`"),
        "{bad:?}"
    );
}
