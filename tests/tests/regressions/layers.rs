//! The crates' import graphs, read from their source: no module imports itself through others
//! (no circles), a command (`host/src/cmd/*`) imports no other command, and nothing below the
//! commands imports them or the studies above it.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::Path;

/// Module path (`engine::sim`) → source text, for every `.rs` file under `src` (tests and
/// comments removed).
fn modules(src: &Path) -> BTreeMap<String, String> {
    fn walk(dir: &Path, root: &Path, out: &mut BTreeMap<String, String>) {
        let mut entries: Vec<_> = fs::read_dir(dir).expect("dir").map(|e| e.expect("entry").path()).collect();
        entries.sort();
        for p in entries {
            if p.is_dir() {
                walk(&p, root, out);
            } else if p.extension().is_some_and(|e| e == "rs") {
                let rel = p.strip_prefix(root).expect("prefix").with_extension("");
                let mut parts: Vec<String> = rel.iter().map(|s| s.to_string_lossy().into_owned()).collect();
                if parts.last().is_some_and(|l| l == "mod") {
                    parts.pop();
                }
                if parts == ["lib"] || parts == ["main"] || parts.is_empty() {
                    continue;
                }
                let text = fs::read_to_string(&p).expect("source");
                let text = text.split("#[cfg(test)]").next().unwrap_or("").to_string();
                let code: String = text
                    .lines()
                    .map(|l| l.split("//").next().unwrap_or(""))
                    .collect::<Vec<_>>()
                    .join("\n");
                out.insert(parts.join("::"), code);
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(src, src, &mut out);
    out
}

/// The modules each module names through `crate::…` paths (the longest prefix that is a
/// module), itself and its own ancestors left out.
fn graph(src: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let mods = modules(src);
    let names: BTreeSet<&str> = mods.keys().map(String::as_str).collect();
    let mut g = BTreeMap::new();
    for (m, code) in &mods {
        let mut deps = BTreeSet::new();
        for (i, _) in code.match_indices("crate::") {
            let rest = &code[i + "crate::".len()..];
            let path: String = rest.chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_' || *c == ':').collect();
            let mut segs: Vec<&str> = path.split("::").filter(|s| !s.is_empty()).collect();
            // `use crate::a::{b, c}`: the items in braces may be modules too
            let mut candidates = Vec::new();
            if rest[path.len()..].starts_with('{') {
                let inner: String = rest[path.len() + 1..].chars().take_while(|c| *c != '}').collect();
                for item in inner.split(',') {
                    let item = item.trim().split_whitespace().next().unwrap_or("");
                    candidates.push(format!("{}::{item}", segs.join("::")));
                }
            }
            while !segs.is_empty() {
                let c = segs.join("::");
                if names.contains(c.as_str()) {
                    candidates.push(c);
                    break;
                }
                segs.pop();
            }
            for c in candidates {
                if names.contains(c.as_str()) && c != *m && !m.starts_with(&format!("{c}::")) {
                    deps.insert(c);
                }
            }
        }
        g.insert(m.clone(), deps);
    }
    g
}

fn cycle(g: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        v: &str,
        g: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        stack: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        state.insert(v.to_string(), 1);
        stack.push(v.to_string());
        for w in g.get(v).into_iter().flatten() {
            match state.get(w.as_str()).copied().unwrap_or(0) {
                1 => {
                    let at = stack.iter().position(|s| s == w).unwrap_or(0);
                    let mut c = stack[at..].to_vec();
                    c.push(w.clone());
                    return Some(c);
                }
                0 => {
                    if let Some(c) = visit(w, g, state, stack) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        stack.pop();
        state.insert(v.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for v in g.keys() {
        if state.get(v.as_str()).copied().unwrap_or(0) == 0 {
            if let Some(c) = visit(v, g, &mut state, &mut Vec::new()) {
                return Some(c);
            }
        }
    }
    None
}

#[test]
fn the_core_has_no_import_circles() {
    let g = graph(&wcsph_tests::repo("core/src"));
    assert!(g.contains_key("world::step") && g.contains_key("error"), "{:?}", g.keys());
    assert_eq!(cycle(&g), None);
}

#[test]
fn the_host_is_layered() {
    let g = graph(&wcsph_tests::repo("host/src"));
    assert!(g.contains_key("cmd::cylinder") && g.contains_key("engine::sim"), "{:?}", g.keys());
    assert_eq!(cycle(&g), None);
    let top = |m: &str| m.split("::").next().unwrap_or("").to_string();
    for (m, deps) in &g {
        for d in deps {
            if m.starts_with("cmd::") {
                assert!(!d.starts_with("cmd"), "the command {m} imports the command {d}");
            }
            if top(m) != "cmd" {
                assert!(top(d) != "cmd", "{m} (a layer) imports the command {d}");
            }
            if !["cmd", "studies"].contains(&top(m).as_str()) {
                assert!(top(d) != "studies", "{m} (below the studies) imports the study {d}");
            }
        }
    }
}
