//! The core's modules form layers: the module graph has no cycle (ARCHITECTURE.md,
//! invariants). Module A uses B when A's code names `crate::B…` (or, inside a directory
//! module, `super::B…` / `crate::dir::B…` for a sibling B), directly or through a `pub use`
//! re-export (`crate::Humanoid` is `model`'s). Edges are counted between siblings: top-level
//! modules with each other, and the files of one directory module with each other (a child
//! naming its parent's items, or a parent its children, is not an edge). Comments, strings
//! and `#[cfg(test)]` items are left out: a test may use a higher layer to build its case.
//!
//! Run with `--nocapture` to see the graph.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

type ModPath = Vec<String>;

/// Source text with comments, string and char literals blanked (lifetimes kept).
fn strip(src: &str) -> String {
    let c: Vec<char> = src.chars().collect();
    let mut out = String::with_capacity(src.len());
    let mut i = 0;
    while i < c.len() {
        if c[i] == '/' && c.get(i + 1) == Some(&'/') {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
        } else if c[i] == '/' && c.get(i + 1) == Some(&'*') {
            let mut depth = 0;
            while i < c.len() {
                if c[i] == '/' && c.get(i + 1) == Some(&'*') {
                    depth += 1;
                    i += 2;
                } else if c[i] == '*' && c.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
            out.push(' ');
        } else if c[i] == 'r' && (c.get(i + 1) == Some(&'"') || (c.get(i + 1) == Some(&'#') && !is_ident(c.get(i.wrapping_sub(1)).copied()))) && !is_ident(c.get(i.wrapping_sub(1)).copied()) {
            // Raw string r"…" / r#"…"#.
            let mut j = i + 1;
            let mut hashes = 0;
            while c.get(j) == Some(&'#') {
                hashes += 1;
                j += 1;
            }
            if c.get(j) != Some(&'"') {
                out.push(c[i]);
                i += 1;
                continue;
            }
            j += 1;
            loop {
                if j >= c.len() {
                    break;
                }
                if c[j] == '"' && (0..hashes).all(|h| c.get(j + 1 + h) == Some(&'#')) {
                    j += 1 + hashes;
                    break;
                }
                j += 1;
            }
            out.push_str("\"\"");
            i = j;
        } else if c[i] == '"' {
            i += 1;
            while i < c.len() && c[i] != '"' {
                if c[i] == '\\' {
                    i += 1;
                }
                i += 1;
            }
            i += 1;
            out.push_str("\"\"");
        } else if c[i] == '\'' {
            // A char literal ('x', '\n', '\u{..}') or a lifetime ('a).
            if c.get(i + 1) == Some(&'\\') {
                let mut j = i + 2;
                while j < c.len() && c[j] != '\'' {
                    j += 1;
                }
                i = j + 1;
                out.push_str("' '");
            } else if c.get(i + 2) == Some(&'\'') {
                i += 3;
                out.push_str("' '");
            } else {
                out.push(c[i]);
                i += 1;
            }
        } else {
            out.push(c[i]);
            i += 1;
        }
    }
    out
}

fn is_ident(c: Option<char>) -> bool {
    c.is_some_and(|c| c.is_alphanumeric() || c == '_')
}

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Ident(String),
    Sep, // ::
    Punct(char),
}

fn tokens(s: &str) -> Vec<Tok> {
    let c: Vec<char> = s.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < c.len() {
        if c[i].is_alphabetic() || c[i] == '_' {
            let st = i;
            while i < c.len() && is_ident(Some(c[i])) {
                i += 1;
            }
            out.push(Tok::Ident(c[st..i].iter().collect()));
        } else if c[i] == ':' && c.get(i + 1) == Some(&':') {
            out.push(Tok::Sep);
            i += 2;
        } else if c[i].is_whitespace() {
            i += 1;
        } else {
            out.push(Tok::Punct(c[i]));
            i += 1;
        }
    }
    out
}

/// Drops `#[cfg(test)]` items: the attribute, then up to the item's `;` or matching `}`.
fn drop_test_items(t: Vec<Tok>) -> Vec<Tok> {
    let pat = [Tok::Punct('#'), Tok::Punct('['), Tok::Ident("cfg".into()), Tok::Punct('('), Tok::Ident("test".into()), Tok::Punct(')'), Tok::Punct(']')];
    let mut out = Vec::new();
    let mut i = 0;
    while i < t.len() {
        if t[i..].starts_with(&pat) {
            i += pat.len();
            let mut depth = 0i32;
            while i < t.len() {
                match &t[i] {
                    Tok::Punct('{') => depth += 1,
                    Tok::Punct('}') => {
                        depth -= 1;
                        if depth == 0 {
                            i += 1;
                            break;
                        }
                    }
                    Tok::Punct(';') if depth == 0 => {
                        i += 1;
                        break;
                    }
                    _ => {}
                }
                i += 1;
            }
        } else {
            out.push(t[i].clone());
            i += 1;
        }
    }
    out
}

/// A path as written: its segments (`crate`, `super`, `self` kept) and, for a `use`, the
/// name it binds.
#[derive(Debug, Clone)]
struct Written {
    segs: Vec<String>,
    /// `Some(name)` for the leaves of a `pub use` (a re-export under `name`).
    export: Option<String>,
}

/// Parses a use tree starting at `t[*i]` with `prefix` already read; pushes its leaves.
fn use_tree(t: &[Tok], i: &mut usize, prefix: Vec<String>, public: bool, out: &mut Vec<Written>) {
    let mut segs = prefix;
    loop {
        match t.get(*i) {
            Some(Tok::Punct('{')) => {
                *i += 1;
                loop {
                    match t.get(*i) {
                        Some(Tok::Punct('}')) => {
                            *i += 1;
                            return;
                        }
                        Some(Tok::Punct(',')) => *i += 1,
                        None => return,
                        _ => use_tree(t, i, segs.clone(), public, out),
                    }
                }
            }
            Some(Tok::Punct('*')) => {
                *i += 1;
                out.push(Written { segs: segs.clone(), export: None });
                return;
            }
            Some(Tok::Ident(id)) => {
                segs.push(id.clone());
                *i += 1;
                if t.get(*i) == Some(&Tok::Sep) {
                    *i += 1;
                    continue;
                }
                let mut name = id.clone();
                if t.get(*i) == Some(&Tok::Ident("as".into())) {
                    if let Some(Tok::Ident(n)) = t.get(*i + 1) {
                        name = n.clone();
                    }
                    *i += 2;
                }
                let export = (public && name != "self").then_some(name);
                out.push(Written { segs, export });
                return;
            }
            _ => return,
        }
    }
}

/// Every path a file writes: `use` trees (with their re-exports) and inline paths that start
/// with `crate`, `super` or `self`.
fn written_paths(t: &[Tok]) -> Vec<Written> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < t.len() {
        if t[i] == Tok::Ident("use".into()) {
            // `pub use` / `pub(crate) use` / `pub(super) use`.
            let public = (i >= 1 && t[i - 1] == Tok::Ident("pub".into())) || (i >= 4 && t[i - 4] == Tok::Ident("pub".into()) && t[i - 1] == Tok::Punct(')'));
            i += 1;
            if t.get(i) == Some(&Tok::Sep) {
                i += 1;
            }
            use_tree(t, &mut i, Vec::new(), public, &mut out);
            continue;
        }
        if let Tok::Ident(id) = &t[i] {
            let preceded = i >= 1 && t[i - 1] == Tok::Sep;
            if !preceded && (id == "crate" || id == "super" || id == "self") && t.get(i + 1) == Some(&Tok::Sep) {
                let mut segs = vec![id.clone()];
                let mut j = i + 1;
                while t.get(j) == Some(&Tok::Sep) {
                    match t.get(j + 1) {
                        Some(Tok::Ident(s)) => {
                            segs.push(s.clone());
                            j += 2;
                        }
                        _ => break,
                    }
                }
                out.push(Written { segs, export: None });
                i = j;
                continue;
            }
        }
        i += 1;
    }
    out
}

struct Crate {
    /// Module path → the paths its file writes.
    files: BTreeMap<ModPath, Vec<Written>>,
}

impl Crate {
    fn read(src: &Path) -> Crate {
        let mut files = BTreeMap::new();
        let mut stack = vec![src.to_path_buf()];
        while let Some(dir) = stack.pop() {
            for e in std::fs::read_dir(&dir).unwrap() {
                let p: PathBuf = e.unwrap().path();
                if p.is_dir() {
                    stack.push(p);
                } else if p.extension().is_some_and(|x| x == "rs") {
                    let rel = p.strip_prefix(src).unwrap();
                    let mut m: ModPath = rel.iter().map(|s| s.to_string_lossy().into_owned()).collect();
                    let last = m.pop().unwrap();
                    let stem = last.trim_end_matches(".rs");
                    if stem != "mod" && stem != "lib" {
                        m.push(stem.to_string());
                    }
                    let text = std::fs::read_to_string(&p).unwrap();
                    let toks = drop_test_items(tokens(&strip(&text)));
                    files.insert(m, written_paths(&toks));
                }
            }
        }
        Crate { files }
    }

    fn is_module(&self, m: &[String]) -> bool {
        self.files.contains_key(m)
    }

    /// The absolute path `w` names from module `m` (`None`: another crate, or a name bound
    /// by a `use`, already counted there).
    fn absolute(&self, m: &ModPath, segs: &[String]) -> Option<Vec<String>> {
        let mut base: Vec<String>;
        let mut rest = segs;
        match segs.first().map(String::as_str) {
            Some("crate") => {
                base = Vec::new();
                rest = &segs[1..];
            }
            Some("super") | Some("self") => {
                base = m.clone();
                while let Some(s) = rest.first() {
                    match s.as_str() {
                        "super" => {
                            base.pop()?;
                        }
                        "self" => {}
                        _ => break,
                    }
                    rest = &rest[1..];
                }
            }
            Some(first) => {
                // Edition 2018 use paths: a child module of `m` (else an external crate).
                let mut child = m.clone();
                child.push(first.to_string());
                if !self.is_module(&child) {
                    return None;
                }
                base = m.clone();
            }
            None => return None,
        }
        base.extend(rest.iter().cloned());
        Some(base)
    }

    /// The module an absolute path lands in: its longest module prefix, followed through
    /// `pub use` re-exports of the next segment.
    fn resolve(&self, abs: &[String], depth: usize) -> ModPath {
        let mut k = abs.len();
        while k > 0 && !self.is_module(&abs[..k]) {
            k -= 1;
        }
        let module: ModPath = abs[..k].to_vec();
        if depth < 8 {
            if let Some(name) = abs.get(k) {
                for w in &self.files[&module] {
                    if w.export.as_deref() == Some(name.as_str()) {
                        if let Some(target) = self.absolute(&module, &w.segs) {
                            let mut t = target;
                            t.extend(abs[k + 1..].iter().cloned());
                            return self.resolve(&t, depth + 1);
                        }
                    }
                }
            }
        }
        module
    }

    /// Edges between siblings: parent module → (user → used).
    fn graph(&self) -> BTreeMap<ModPath, BTreeMap<String, BTreeSet<String>>> {
        let mut g: BTreeMap<ModPath, BTreeMap<String, BTreeSet<String>>> = BTreeMap::new();
        for (m, written) in &self.files {
            if let Some((last, parent)) = m.split_last() {
                g.entry(parent.to_vec()).or_default().entry(last.clone()).or_default();
            }
            for w in written {
                let Some(abs) = self.absolute(m, &w.segs) else { continue };
                let to = self.resolve(&abs, 0);
                let common = m.iter().zip(&to).take_while(|(a, b)| a == b).count();
                if common == m.len() || common == to.len() {
                    continue; // self, an ancestor or a descendant
                }
                g.entry(m[..common].to_vec()).or_default().entry(m[common].clone()).or_default().insert(to[common].clone());
            }
        }
        g
    }
}

/// One cycle of `edges` if there is one.
fn find_cycle(edges: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(n: &str, edges: &BTreeMap<String, BTreeSet<String>>, state: &mut BTreeMap<String, u8>, stack: &mut Vec<String>) -> Option<Vec<String>> {
        state.insert(n.to_string(), 1);
        stack.push(n.to_string());
        for m in edges.get(n).into_iter().flatten() {
            match state.get(m.as_str()).copied().unwrap_or(0) {
                1 => {
                    let at = stack.iter().position(|s| s == m).unwrap();
                    let mut c = stack[at..].to_vec();
                    c.push(m.clone());
                    return Some(c);
                }
                0 => {
                    if let Some(c) = visit(m, edges, state, stack) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        stack.pop();
        state.insert(n.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for n in edges.keys() {
        if state.get(n.as_str()).copied().unwrap_or(0) == 0 {
            if let Some(c) = visit(n, edges, &mut state, &mut Vec::new()) {
                return Some(c);
            }
        }
    }
    None
}

fn scope_name(p: &ModPath) -> String {
    if p.is_empty() {
        "crate".into()
    } else {
        format!("crate::{}", p.join("::"))
    }
}

/// All cycles, one per strongly connected group found (removing an edge of each in turn).
fn cycles(edges: &BTreeMap<String, BTreeSet<String>>) -> Vec<Vec<String>> {
    let mut e = edges.clone();
    let mut out = Vec::new();
    while let Some(c) = find_cycle(&e) {
        e.get_mut(&c[c.len() - 2]).unwrap().remove(&c[c.len() - 1]);
        out.push(c);
    }
    out
}

/// The strongly connected groups of more than one module (each module of one reaches every
/// other), sorted.
fn tangles(edges: &BTreeMap<String, BTreeSet<String>>) -> Vec<Vec<String>> {
    let reach = |from: &str| {
        let mut seen = BTreeSet::new();
        let mut todo = vec![from.to_string()];
        while let Some(n) = todo.pop() {
            for m in edges.get(&n).into_iter().flatten() {
                if seen.insert(m.clone()) {
                    todo.push(m.clone());
                }
            }
        }
        seen
    };
    let r: BTreeMap<&String, BTreeSet<String>> = edges.keys().map(|n| (n, reach(n))).collect();
    let mut groups: BTreeSet<Vec<String>> = BTreeSet::new();
    for n in edges.keys() {
        let g: Vec<String> = edges.keys().filter(|m| *m == n || (r[n].contains(*m) && r[*m].contains(n))).cloned().collect();
        if g.len() > 1 {
            groups.insert(g);
        }
    }
    groups.into_iter().collect()
}

#[test]
fn the_module_graph_has_no_cycle() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let krate = Crate::read(&src);
    let graph = krate.graph();
    let mut found = Vec::new();
    for (scope, edges) in &graph {
        println!("{}:", scope_name(scope));
        for (from, to) in edges {
            println!("  {from} -> {}", to.iter().cloned().collect::<Vec<_>>().join(", "));
        }
        for group in tangles(edges) {
            found.push(format!("{}: {{{}}} use each other", scope_name(scope), group.join(", ")));
        }
        for c in cycles(edges) {
            found.push(format!("{}: {}", scope_name(scope), c.join(" -> ")));
        }
    }
    assert!(found.is_empty(), "module cycles (each a chain of `uses`):\n  {}", found.join("\n  "));
}

/// The layers as ARCHITECTURE.md lists them, lowest first: a module uses only those before it.
const LAYERS: &[(&str, &[&str])] = &[
    ("crate", &["math", "error", "model", "kinematics", "limits", "ik", "obstacle", "collision", "load", "scene", "validity", "footsteps", "skills", "planner", "learning"]),
    ("crate::ik", &["subproblems", "chain", "spherical", "orbit", "numeric"]),
];

#[test]
fn modules_use_only_the_layers_below_them() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let graph = Crate::read(&src).graph();
    let mut wrong = Vec::new();
    for (scope, order) in LAYERS {
        let edges = graph.iter().find(|(p, _)| scope_name(p) == *scope).map(|(_, e)| e).expect("scope exists");
        for (from, to) in edges {
            let Some(i) = order.iter().position(|m| m == from) else {
                wrong.push(format!("{scope}::{from} is in no layer: add it to LAYERS and ARCHITECTURE.md"));
                continue;
            };
            for t in to {
                if !order[..i].contains(&t.as_str()) {
                    wrong.push(format!("{scope}::{from} uses {t}, which is not below it"));
                }
            }
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

/// The parser sees what the rule counts, and nothing in comments, strings or tests.
#[test]
fn the_parser_reads_paths_as_the_rule_counts_them() {
    let text = r##"
        use super::{a::X, b, Y as Z};
        pub use crate::c::W;
        // use crate::d::Nope;
        const S: &str = "crate::e::Nope";
        const R: &str = r#"crate::f::Nope"#;
        fn f<'a>(x: &'a u8) -> char { let _ = crate::g::h(x); 'c' }
        #[cfg(test)]
        mod tests { use crate::i::Nope; }
    "##;
    let w = written_paths(&drop_test_items(tokens(&strip(text))));
    let got: Vec<String> = w.iter().map(|w| w.segs.join("::") + &w.export.as_ref().map(|e| format!(" as {e}")).unwrap_or_default()).collect();
    assert_eq!(got, ["super::a::X", "super::b", "super::Y", "crate::c::W as W", "crate::g::h"]);
}
