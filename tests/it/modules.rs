//! The crate's modules depend on each other in pipeline order only: no
//! module imports one that comes after it in `ORDER` (so there is no import
//! circle, and the data flows one way, as `src/lib.rs` documents).

use std::collections::BTreeSet;

/// Top-level modules, each allowed to use only those before it.
const ORDER: [&str; 21] = [
    "error",
    "rng",
    "fastmath",
    "io",
    "provenance",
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
    "ga",
    "protocol",
    "analysis",
    "bench",
    "cluster",
    "cli",
];

fn sources(path: &std::path::Path, out: &mut Vec<String>) {
    if path.is_dir() {
        for e in std::fs::read_dir(path).unwrap() {
            sources(&e.unwrap().path(), out);
        }
    } else if path.extension().is_some_and(|x| x == "rs") {
        out.push(std::fs::read_to_string(path).unwrap());
    }
}

/// Every top-level module a source text names as `crate::m` or `crate::{m, ..}`.
fn uses(text: &str) -> BTreeSet<String> {
    let mut found = BTreeSet::new();
    let mut rest = text;
    while let Some(p) = rest.find("crate::") {
        rest = &rest[p + 7..];
        let names: Vec<&str> = if let Some(inner) = rest.strip_prefix('{') {
            let end = inner.find('}').unwrap_or(inner.len());
            inner[..end].split(',').collect()
        } else {
            vec![rest]
        };
        for n in names {
            let id: String = n
                .trim()
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect();
            if !id.is_empty() {
                found.insert(id);
            }
        }
    }
    found
}

#[test]
fn modules_depend_in_pipeline_order() {
    let src = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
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
