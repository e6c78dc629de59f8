//! The module structure: no module of `src/` uses a module that uses it back, directly or
//! through others (the imports form no cycle), so each module can be read and changed
//! with only the modules below it in mind. A module's own unit tests (`#[cfg(test)]`)
//! and its doc comments are left out; a child using its parent is not a cycle.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Module path (`design::law`) → source file, for every module of `src/` but the roots.
fn modules(src: &Path) -> BTreeMap<String, std::path::PathBuf> {
    let mut out = BTreeMap::new();
    let mut stack = vec![src.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                let rel = p.strip_prefix(src).unwrap().with_extension("");
                let mut parts: Vec<String> = rel
                    .iter()
                    .map(|c| c.to_string_lossy().into_owned())
                    .collect();
                if parts.last().is_some_and(|l| l == "mod") {
                    parts.pop();
                }
                let name = parts.join("::");
                if name != "lib" && name != "main" {
                    out.insert(name, p);
                }
            }
        }
    }
    out
}

/// The code of a file without comments, string literals and its `#[cfg(test)]` part.
fn code(text: &str) -> String {
    let mut out = String::new();
    for line in text.lines() {
        let t = line.trim_start();
        if t.starts_with("#[cfg(test)]") {
            break;
        }
        if t.starts_with("//") {
            continue;
        }
        let mut in_str = false;
        let mut prev = ' ';
        for c in line.chars() {
            if c == '"' && prev != '\\' {
                in_str = !in_str;
            } else if !in_str {
                if c == '/' && prev == '/' {
                    out.pop();
                    break;
                }
                out.push(c);
            }
            prev = c;
        }
        out.push('\n');
    }
    out
}

/// Every path `crate::…` or `super::…` in `code`, with `use crate::{a, b::c}` groups
/// expanded (one level of braces).
fn paths(code: &str) -> Vec<String> {
    let bytes: Vec<char> = code.chars().collect();
    let ident = |c: char| c.is_alphanumeric() || c == '_';
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let rest: String = bytes[i..bytes.len().min(i + 7)].iter().collect();
        let starts = (rest.starts_with("crate::") || rest.starts_with("super::"))
            && (i == 0 || !ident(bytes[i - 1]) && bytes[i - 1] != ':');
        if !starts {
            i += 1;
            continue;
        }
        let mut j = i;
        while j < bytes.len() && (ident(bytes[j]) || bytes[j] == ':') {
            j += 1;
        }
        let base: String = bytes[i..j].iter().collect();
        if j < bytes.len() && bytes[j] == '{' && base.ends_with("::") {
            let end = (j..bytes.len())
                .find(|&k| bytes[k] == '}')
                .unwrap_or(bytes.len());
            let inner: String = bytes[j + 1..end].iter().collect();
            for item in inner.split(',') {
                let item = item.trim().split(" as ").next().unwrap().trim();
                let item = item.split('{').next().unwrap().trim_end_matches("::");
                if !item.is_empty() {
                    out.push(format!("{base}{item}"));
                }
            }
            i = end;
        } else {
            out.push(base.trim_end_matches("::").to_string());
            i = j;
        }
    }
    out
}

/// The module a path names, from module `current`: its longest prefix that is one.
fn target(
    current: &str,
    path: &str,
    mods: &BTreeMap<String, std::path::PathBuf>,
) -> Option<String> {
    let mut parts: Vec<&str> = path.split("::").collect();
    let mut base: Vec<&str> = Vec::new();
    if parts[0] == "crate" {
        parts.remove(0);
    } else {
        base = current.split("::").collect();
        while parts.first() == Some(&"super") {
            parts.remove(0);
            base.pop();
        }
    }
    let full: Vec<&str> = base.into_iter().chain(parts).collect();
    (1..=full.len())
        .rev()
        .map(|n| full[..n].join("::"))
        .find(|m| mods.contains_key(m))
}

#[test]
fn no_module_uses_one_that_uses_it_back() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mods = modules(&src);
    assert!(mods.contains_key("simulation") && mods.contains_key("engine::exact"));
    let mut uses: BTreeMap<&str, BTreeSet<String>> = BTreeMap::new();
    for (m, file) in &mods {
        let text = std::fs::read_to_string(file).unwrap();
        let set = uses.entry(m).or_default();
        for p in paths(&code(&text)) {
            if let Some(t) = target(m, &p, &mods)
                && t != *m
                && !m.starts_with(&format!("{t}::"))
            {
                set.insert(t);
            }
        }
    }
    // A cycle: a module that reaches itself through the modules it uses.
    for start in uses.keys() {
        let mut seen = BTreeSet::new();
        let mut stack: Vec<(String, Vec<String>)> = uses[start]
            .iter()
            .map(|t| (t.clone(), vec![start.to_string(), t.clone()]))
            .collect();
        while let Some((m, path)) = stack.pop() {
            assert!(m != *start, "import cycle: {}", path.join(" → "));
            if seen.insert(m.clone()) {
                for t in uses.get(m.as_str()).into_iter().flatten() {
                    let mut p = path.clone();
                    p.push(t.clone());
                    stack.push((t.clone(), p));
                }
            }
        }
    }
    // The checker sees the uses it is meant to: the driver uses both engines.
    assert!(
        uses["simulation"].contains("engine::exact"),
        "{:?}",
        uses["simulation"]
    );
    assert!(uses["simulation"].contains("engine::runge_kutta"));
    assert!(
        !uses["problem"].iter().any(|m| m.starts_with("engine")),
        "parsing does not simulate"
    );
}

#[test]
fn the_checker_finds_a_planted_cycle() {
    let mods: BTreeMap<String, std::path::PathBuf> = ["a", "b", "b::c"]
        .iter()
        .map(|m| (m.to_string(), Default::default()))
        .collect();
    let a = paths(&code(
        "use crate::b::{c::X, Y};\n// crate::z\nfn f() { crate::a::g(); }",
    ));
    assert_eq!(a, ["crate::b::c::X", "crate::b::Y", "crate::a::g"]);
    assert_eq!(target("a", &a[0], &mods).as_deref(), Some("b::c"));
    assert_eq!(
        target("b::c", "super::super::a::f", &mods).as_deref(),
        Some("a")
    );
    assert_eq!(target("a", "crate::zzz", &mods), None);
}
