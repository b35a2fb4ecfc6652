//! The crate's modules import each other downwards only: no circle of `use crate::…` among
//! the top-level modules (a module's own submodules may use their parent).

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Each top-level module and the top-level modules its code (not its comments or tests)
/// names through `crate::`.
fn imports() -> BTreeMap<String, BTreeSet<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let mut files = vec![src.clone()];
    while let Some(path) = files.pop() {
        if path.is_dir() {
            files.extend(
                std::fs::read_dir(&path)
                    .expect("src/ lists")
                    .map(|e| e.expect("an entry").path()),
            );
            continue;
        }
        let rel = path
            .strip_prefix(&src)
            .expect("under src/")
            .to_string_lossy()
            .into_owned();
        let Some(top) = rel
            .strip_suffix(".rs")
            .map(|m| m.split('/').next().unwrap_or(m))
        else {
            continue;
        };
        if top == "lib" {
            continue;
        }
        let text = std::fs::read_to_string(&path).expect("a source file reads");
        let code = text.split("#[cfg(test)]").next().unwrap_or("");
        let deps = graph.entry(top.to_string()).or_default();
        for line in code.lines().filter(|l| !l.trim_start().starts_with("//")) {
            for part in line.split("crate::").skip(1) {
                let name: String = part
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect();
                if name != top && !name.is_empty() {
                    deps.insert(name);
                }
            }
        }
    }
    graph
}

/// A circle through `from`, if one exists: the modules from `from` back to it.
fn circle(graph: &BTreeMap<String, BTreeSet<String>>, from: &str) -> Option<Vec<String>> {
    let mut stack = vec![vec![from.to_string()]];
    let mut seen = BTreeSet::new();
    while let Some(path) = stack.pop() {
        let last = &path[path.len() - 1];
        for next in graph.get(last).into_iter().flatten() {
            if next == from {
                return Some(path.clone());
            }
            if graph.contains_key(next) && seen.insert(next.clone()) {
                stack.push([path.clone(), vec![next.clone()]].concat());
            }
        }
    }
    None
}

#[test]
fn no_module_imports_itself_through_others() {
    let graph = imports();
    assert!(
        graph.len() > 20,
        "the crate's modules were found: {graph:?}"
    );
    assert!(graph["render"].contains("world"), "imports are read");
    let circles: Vec<Vec<String>> = graph.keys().filter_map(|m| circle(&graph, m)).collect();
    assert!(circles.is_empty(), "modules in a circle: {circles:?}");
}
