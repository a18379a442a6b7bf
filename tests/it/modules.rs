//! The crate's modules depend on each other in pipeline order only, at
//! every level: no top-level module imports one that comes after it in
//! `ORDER`, and inside a folder no file imports a file that comes after it
//! in that folder's order (`FOLDERS`). So there is no import circle
//! anywhere, and the data flows one way, as `src/lib.rs` documents.
//!
//! Inside a folder, `mod.rs` is the node `mod` for the items it defines
//! itself; its `pub use child::...` re-exports are the folder's public face,
//! not dependencies: a file naming a re-exported item through `super::`
//! depends on the child that defines it. Test modules (`#[cfg(test)]` to the
//! end of a file) are not counted inside folders.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Top-level modules, each allowed to use only those before it.
const ORDER: [&str; 25] = [
    "error",
    "rng",
    "fastmath",
    "io",
    "provenance",
    "table",
    "figures",
    "config",
    "resources",
    "ctrnn",
    "gpu",
    "plume",
    "robot",
    "cost",
    "eval",
    "strategies",
    "paper",
    "ga",
    "protocol",
    "analysis",
    "gym",
    "experiments",
    "bench",
    "cluster",
    "cli",
];

/// The files of every folder module, each allowed to use only those before
/// it (`mod`: the items `mod.rs` defines itself).
const FOLDERS: &[(&str, &[&str])] = &[
    ("figures", &["mod", "bars", "map"]),
    ("gpu", &["mod", "shaders"]),
    (
        "plume",
        &[
            "field_model",
            "mod",
            "scenario",
            "import",
            "wind",
            "field",
            "cpu",
            "gpu",
            "cache",
            "stats",
            "render",
        ],
    ),
    ("robot", &["mod", "types", "world", "step", "cpu", "gpu"]),
    ("gym", &["mod", "exec", "world", "policy", "render"]),
    (
        "eval",
        &[
            "plan", "frames", "simd", "fast", "mod", "cpu", "gpu", "scalar", "backend",
        ],
    ),
    (
        "strategies",
        &[
            "mod",
            "controller",
            "moth",
            "moth_lanes",
            "fsm",
            "params",
            "ctrnn",
            "strategy",
            "runner",
        ],
    ),
    (
        "protocol",
        &[
            "mod",
            "migration",
            "restart",
            "run_config",
            "state",
            "checkpoint",
            "transport",
            "islands",
            "evolve",
            "report",
            "run_dir",
            "job",
            "merge",
        ],
    ),
    (
        "experiments",
        &[
            "mod",
            "optimize",
            "compare",
            "calibrate",
            "report",
            "paper_check",
            "reproduce",
            "robustness",
        ],
    ),
    (
        "analysis",
        &[
            "mod",
            "typical",
            "animate",
            "trace",
            "wind_angle",
            "gradient",
            "grid",
            "replace",
            "interval_replace",
            "static_plume",
            "puffs",
            "correlations",
            "o4_hist",
            "subject",
            "suite",
        ],
    ),
    (
        "cli",
        &[
            "output",
            "args",
            "common",
            "plume_cmd",
            "evolve_cmd",
            "merge_cmd",
            "eval_cmd",
            "optimize_cmd",
            "strategy_eval_cmd",
            "compare_cmd",
            "analyze_cmd",
            "bench_cmd",
            "reproduce_cmd",
            "mod",
        ],
    ),
];

fn sources(path: &Path, out: &mut Vec<String>) {
    if path.is_dir() {
        for e in std::fs::read_dir(path).unwrap() {
            sources(&e.unwrap().path(), out);
        }
    } else if path.extension().is_some_and(|x| x == "rs") {
        out.push(std::fs::read_to_string(path).unwrap());
    }
}

fn ident(s: &str) -> String {
    s.trim()
        .chars()
        .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
        .collect()
}

/// The first path segment of every path `prefix` starts in `text`:
/// `prefix` + `a::b` gives `a`, `prefix` + `{a, b::{c, d}, e}` gives a, b, e.
fn heads(text: &str, prefix: &str) -> BTreeSet<String> {
    let mut found = BTreeSet::new();
    let mut rest = text;
    while let Some(p) = rest.find(prefix) {
        // `xcrate::` or `mysuper::` are other names
        let before = rest[..p].chars().last();
        rest = &rest[p + prefix.len()..];
        if before.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_') {
            continue;
        }
        if let Some(inner) = rest.strip_prefix('{') {
            // split the top level of the group on commas
            let mut depth = 0;
            let mut item = String::new();
            for c in inner.chars() {
                match c {
                    '{' => depth += 1,
                    '}' if depth == 0 => break,
                    '}' => depth -= 1,
                    ',' if depth == 0 => {
                        found.insert(ident(&item));
                        item.clear();
                        continue;
                    }
                    _ => {}
                }
                if depth == 0 {
                    item.push(c);
                }
            }
            found.insert(ident(&item));
        } else {
            found.insert(ident(rest));
        }
    }
    found.remove("");
    found
}

/// Every top-level module a source text names as `crate::m` or `crate::{m, ..}`.
fn uses(text: &str) -> BTreeSet<String> {
    heads(text, "crate::")
}

/// `text` without comment lines, `mod x;` declarations and its test
/// module, and with `super::` inside inline modules (`mod x { .. }`, where
/// it names the file itself) blanked out.
fn code(text: &str) -> String {
    let body = match text.find("#[cfg(test)]") {
        Some(p) => &text[..p],
        None => text,
    };
    let kept: Vec<&str> = body
        .lines()
        .filter(|l| {
            let t = l.trim_start();
            let decl = (t.starts_with("mod ") || t.starts_with("pub mod ")) && t.ends_with(';');
            !t.starts_with("//") && !decl
        })
        .collect();
    let mut out = kept.join("\n");
    let mut from = 0;
    while let Some(p) = out[from..].find("mod ") {
        let s = from + p;
        let b = out.as_bytes();
        if s > 0 && (b[s - 1].is_ascii_alphanumeric() || b[s - 1] == b'_') {
            from = s + 4;
            continue;
        }
        let line_end = out[s..].find('\n').map_or(out.len(), |e| s + e);
        let Some(open) = out[s..line_end].find('{').map(|o| s + o) else {
            from = s + 4;
            continue;
        };
        let mut depth = 0;
        let mut close = out.len();
        for (i, c) in out[open..].char_indices() {
            match c {
                '{' => depth += 1,
                '}' => {
                    depth -= 1;
                    if depth == 0 {
                        close = open + i;
                        break;
                    }
                }
                _ => {}
            }
        }
        let inner = out[open..close].replace("super::", "inner::");
        out.replace_range(open..close, &inner);
        from = close.min(out.len());
    }
    out
}

/// The `pub use child::...;` statements of a `mod.rs`: name -> child, and
/// the text without them.
fn reexports(text: &str, children: &BTreeSet<String>) -> (BTreeMap<String, String>, String) {
    let mut map = BTreeMap::new();
    let mut rest = String::new();
    let mut t = text;
    while let Some(p) = t.find("pub use ") {
        rest.push_str(&t[..p]);
        let end = t[p..].find(';').map_or(t.len(), |e| p + e + 1);
        let stmt = &t[p + 8..end];
        let child = ident(stmt);
        if children.contains(&child) {
            let after = &stmt[child.len()..];
            for name in heads(after, "::") {
                map.insert(name, child.clone());
            }
        } else {
            rest.push_str(&t[p..end]);
        }
        t = &t[end..];
    }
    rest.push_str(t);
    (map, rest)
}

/// Whether `word` occurs in `text` as a name of its own (not `.word`, not
/// part of a longer identifier).
fn names(text: &str, word: &str) -> bool {
    let b = text.as_bytes();
    let mut from = 0;
    while let Some(p) = text[from..].find(word) {
        let s = from + p;
        let e = s + word.len();
        let ok_before =
            s == 0 || !(b[s - 1].is_ascii_alphanumeric() || b[s - 1] == b'_' || b[s - 1] == b'.');
        let ok_after =
            word.ends_with(':') || e == b.len() || !(b[e].is_ascii_alphanumeric() || b[e] == b'_');
        if ok_before && ok_after {
            return true;
        }
        from = e;
    }
    false
}

/// The dependencies between the files of folder `dir` (`mod` for mod.rs).
fn folder_edges(dir: &Path, folder: &str) -> BTreeMap<String, BTreeSet<String>> {
    let mut texts = BTreeMap::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p: PathBuf = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "rs") {
            let stem = p.file_stem().unwrap().to_string_lossy().to_string();
            texts.insert(stem, std::fs::read_to_string(&p).unwrap());
        }
    }
    let children: BTreeSet<String> = texts.keys().filter(|k| *k != "mod").cloned().collect();
    let (re, mod_rest) = reexports(&code(texts.get("mod").map_or("", |s| s)), &children);
    let resolve = |name: &str| -> String {
        if children.contains(name) {
            name.to_string()
        } else if let Some(c) = re.get(name) {
            c.clone()
        } else {
            "mod".to_string()
        }
    };
    let mut edges: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (stem, text) in &texts {
        let mut deps = BTreeSet::new();
        if stem == "mod" {
            for c in &children {
                if names(&mod_rest, &format!("{c}::")) || mod_rest.contains(&format!("self::{c}")) {
                    deps.insert(c.clone());
                }
            }
            for (name, c) in &re {
                if names(&mod_rest, name) {
                    deps.insert(c.clone());
                }
            }
        } else {
            let body = code(text);
            let mut heads_all = heads(&body, "super::");
            heads_all.extend(heads(&body, &format!("crate::{folder}::")));
            for h in heads_all {
                deps.insert(resolve(&h));
            }
        }
        deps.remove(stem);
        edges.insert(stem.clone(), deps);
    }
    edges
}

#[test]
fn modules_depend_in_pipeline_order() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut problems = Vec::new();
    for (i, m) in ORDER.iter().enumerate() {
        let mut texts = Vec::new();
        let file = src.join(format!("{m}.rs"));
        if file.exists() {
            sources(&file, &mut texts);
        }
        sources(&src.join(m), &mut texts);
        assert!(!texts.is_empty(), "module {m} not found");
        for t in &texts {
            for u in uses(t) {
                if let Some(j) = ORDER.iter().position(|o| *o == u) {
                    if j > i {
                        problems.push(format!("{m} uses {u}, which comes after it"));
                    }
                }
            }
        }
    }
    // every module of lib.rs is placed in the order
    let lib = std::fs::read_to_string(src.join("lib.rs")).unwrap();
    for line in lib.lines() {
        if let Some(m) = line.strip_prefix("pub mod ") {
            let m = m.trim_end_matches(';');
            assert!(ORDER.contains(&m), "module {m} is missing from ORDER");
        }
    }
    problems.sort();
    problems.dedup();
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn files_inside_folders_depend_in_order() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut problems = Vec::new();
    // every folder module is listed, with every file it has
    for e in std::fs::read_dir(&src).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            let name = p.file_name().unwrap().to_string_lossy().to_string();
            assert!(
                FOLDERS.iter().any(|(f, _)| *f == name),
                "folder src/{name} is missing from FOLDERS"
            );
        }
    }
    for (folder, order) in FOLDERS {
        let edges = folder_edges(&src.join(folder), folder);
        for stem in edges.keys() {
            if !order.contains(&stem.as_str()) {
                problems.push(format!("src/{folder}/{stem}.rs is missing from FOLDERS"));
            }
        }
        for (stem, deps) in &edges {
            let Some(i) = order.iter().position(|o| o == stem) else {
                continue;
            };
            for d in deps {
                match order.iter().position(|o| o == d) {
                    Some(j) if j > i => problems.push(format!(
                        "src/{folder}: {stem} uses {d}, which comes after it"
                    )),
                    _ => {}
                }
            }
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

/// The checker itself: a file that imports one later in its folder's order
/// is found, through `super::`, a `super::{..}` group, `crate::folder::`,
/// and a re-export of mod.rs; mod.rs's own use of a child is found too.
#[test]
fn the_order_check_finds_a_backward_import() {
    let dir = tempfile::tempdir().unwrap();
    let w = |name: &str, text: &str| std::fs::write(dir.path().join(name), text).unwrap();
    w(
        "mod.rs",
        "pub mod a;\npub mod b;\npub use b::Thing;\npub fn f() { a::g(); }\n",
    );
    w("a.rs", "use super::{Thing, f};\npub fn g() {}\n");
    w("b.rs", "pub struct Thing;\nfn h() { crate::fold::a::g(); }\n#[cfg(test)]\nmod tests { use super::mod_only; }\n");
    let e = folder_edges(dir.path(), "fold");
    assert_eq!(e["a"], BTreeSet::from(["b".to_string(), "mod".to_string()]));
    assert_eq!(e["b"], BTreeSet::from(["a".to_string()]));
    assert_eq!(e["mod"], BTreeSet::from(["a".to_string()]));
}
