//! The crate's layers held to the code. The order is written once, in the
//! crate docs ("## Layers" in `src/lib.rs`); these tests read that list and
//! every `.rs` file under `src/`, find the modules each file uses, and fail
//! on a use of a higher layer and on any cycle of uses.
//!
//! How a file's uses are found (no parser crate: each file is lexed, and
//! comments, doc comments, strings and character literals drop out):
//! - `use` trees (`use crate::a::{b, c::d as e, self}`, `use super::*`) and
//!   paths in code (`crate::a::f()`, `super::b::C`, `$crate::…`), resolved
//!   from the file's module: `crate` from the root, `super` from the parent
//!   (inside an inline `mod x { … }`, first out of it), `self` from the
//!   module, a bare first segment through a child module or a name that a
//!   `use` bound to a module (`use crate::gpu; gpu::x::Y`). In the binary
//!   (`main.rs` and its modules) `subdiv` is the library's root.
//! - A path names the deepest module it walks into, through modules visible
//!   where it is written: a private `mod x;` of `a` is seen from `a`'s
//!   subtree only (`crate::gpu::schedule` written in `bench` is the function
//!   that `gpu` re-exports, not its private module). Re-exports are not
//!   looked through: `crate::Boundary` names the crate root, the top layer,
//!   so code inside the crate names the module that defines an item.
//! - One node per file: an inline module (`mod avx { … }`) is part of its
//!   file.
//! - Parents and children: declaring `mod child;` is not a use. A parent
//!   that uses or re-exports a child (`pub use child::X`, `child::f()`)
//!   depends on it, and a child that uses its parent's own items (`super::X`
//!   with `X` defined in `mod.rs`) depends on the parent; both at once is a
//!   cycle. So a `mod.rs` that re-exports its children holds nothing they
//!   need: what they share lives in a child of its own (`gpu/caps.rs`).
//! - Test code is not part of the graph: `#[cfg(test)]` items (unit tests,
//!   and modules declared under it, such as this one) may use any layer, so
//!   that a test can check a module against a higher one.

mod scan;

use scan::{scan, Scan};
use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::path::{Path, PathBuf};

/// A module: one file.
#[derive(Debug)]
struct Module {
    /// Relative to the crate directory, for messages.
    file: String,
    public: bool,
    scan: Scan,
}

/// The crate's modules by path (`crate`, `gpu::caps`; the binary's are
/// `main`, `main::cli`, …) and the uses between them.
struct Crate {
    modules: BTreeMap<String, Module>,
    /// `(from, to)` → the lines of `from`'s file that use `to`.
    edges: BTreeMap<(String, String), Vec<usize>>,
}

/// The directory of a module file's submodules.
fn subtree(file: &Path) -> PathBuf {
    let stem = file
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or_default();
    match (stem, file.parent()) {
        ("lib" | "main" | "mod", Some(d)) => d.to_path_buf(),
        (_, Some(d)) => d.join(stem),
        (_, None) => PathBuf::new(),
    }
}

/// The parent of module `m` (`None` for the roots, `crate` and `main`).
fn parent(m: &str) -> Option<&str> {
    match m.rsplit_once("::") {
        Some((p, _)) => Some(p),
        None if m == "crate" || m == "main" => None,
        None => Some("crate"),
    }
}

/// The path of `m`'s child `name`.
fn child_path(m: &str, name: &str) -> String {
    if m == "crate" {
        name.to_string()
    } else {
        format!("{m}::{name}")
    }
}

/// The root `crate::` means in `m`: the library's, or the binary's (`main`).
fn root_of(m: &str) -> &'static str {
    if m == "main" || m.starts_with("main::") {
        "main"
    } else {
        "crate"
    }
}

impl Crate {
    /// Every module from the two roots down, and their uses.
    fn read() -> Crate {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
        let mut modules = BTreeMap::new();
        let mut tests = BTreeSet::new();
        let mut todo: VecDeque<(String, PathBuf, bool)> = VecDeque::from([
            ("crate".to_string(), dir.join("src/lib.rs"), true),
            ("main".to_string(), dir.join("src/main.rs"), true),
        ]);
        while let Some((path, file, public)) = todo.pop_front() {
            let text = std::fs::read_to_string(&file)
                .unwrap_or_else(|e| panic!("{}: {e}", file.display()));
            let scan = scan(&text);
            let base = subtree(&file);
            let child_file = |name: &str| {
                let (a, b) = (
                    base.join(format!("{name}.rs")),
                    base.join(name).join("mod.rs"),
                );
                assert!(
                    a.exists() != b.exists(),
                    "module {name} of {}: one of {} and {} must exist",
                    file.display(),
                    a.display(),
                    b.display()
                );
                if a.exists() {
                    a
                } else {
                    b
                }
            };
            for (name, public) in &scan.children {
                todo.push_back((child_path(&path, name), child_file(name), *public));
            }
            for name in &scan.test_children {
                tests.insert(child_file(name));
            }
            let rel = file
                .strip_prefix(dir)
                .unwrap_or(&file)
                .display()
                .to_string();
            modules.insert(
                path,
                Module {
                    file: rel,
                    public,
                    scan,
                },
            );
        }
        // Every file is a module, or a test module's (or part of one).
        let mut stack = vec![dir.join("src")];
        while let Some(d) = stack.pop() {
            for e in std::fs::read_dir(&d).expect("src is readable") {
                let p = e.expect("a directory entry").path();
                if p.is_dir() {
                    stack.push(p);
                } else if p.extension().is_some_and(|x| x == "rs") {
                    let rel = p.strip_prefix(dir).unwrap_or(&p).display().to_string();
                    let known = modules.values().any(|m| m.file == rel)
                        || tests.iter().any(|t| p == *t || p.starts_with(subtree(t)));
                    assert!(known, "{rel} is no module of the crate");
                }
            }
        }
        let mut c = Crate {
            modules,
            edges: BTreeMap::new(),
        };
        c.edges = c.find_edges();
        c
    }

    /// The child module `name` of `m`, if `from` may see it.
    fn child(&self, m: &str, name: &str, from: &str) -> Option<String> {
        let p = child_path(m, name);
        let module = self.modules.get(&p)?;
        let inside = from == m
            || from.starts_with(&format!("{m}::"))
            || (m == "crate" && root_of(from) == "crate");
        (module.public || inside).then_some(p)
    }

    /// The module `segs` names from `from` (see the module docs), and
    /// whether every segment is a module.
    fn resolve(
        &self,
        from: &str,
        inline: usize,
        segs: &[String],
        aliases: &BTreeMap<String, String>,
    ) -> Option<(String, bool)> {
        let scan = &self.modules[from].scan;
        let (mut cur, mut k) = match segs[0].as_str() {
            "crate" => (root_of(from).to_string(), 1),
            "subdiv" if root_of(from) == "main" => ("crate".to_string(), 1),
            "self" => (from.to_string(), 1),
            "super" => {
                let (mut cur, mut k, mut inline) = (from.to_string(), 0, inline);
                while segs.get(k).is_some_and(|s| s == "super") {
                    if inline > 0 {
                        inline -= 1;
                    } else {
                        cur = parent(&cur)?.to_string();
                    }
                    k += 1;
                }
                (cur, k)
            }
            first => match aliases.get(first) {
                Some(m) => (m.clone(), 1),
                None if scan.inline_mods.contains(first) => (from.to_string(), 1),
                None => (self.child(from, first, from)?, 1),
            },
        };
        while let Some(next) = segs.get(k).and_then(|s| self.child(&cur, s, from)) {
            cur = next;
            k += 1;
        }
        Some((cur, k == segs.len()))
    }

    fn find_edges(&self) -> BTreeMap<(String, String), Vec<usize>> {
        let mut edges: BTreeMap<(String, String), Vec<usize>> = BTreeMap::new();
        for (from, m) in &self.modules {
            // Names bound to modules (twice: a `use` may start from another's name).
            let mut aliases = BTreeMap::new();
            for _ in 0..2 {
                for u in m.scan.uses.iter().filter(|u| u.is_use) {
                    if let (Some(a), Some((to, true))) =
                        (&u.alias, self.resolve(from, u.inline, &u.segs, &aliases))
                    {
                        aliases.insert(a.clone(), to);
                    }
                }
            }
            for u in &m.scan.uses {
                if let Some((to, _)) = self.resolve(from, u.inline, &u.segs, &aliases) {
                    if to != *from {
                        edges.entry((from.clone(), to)).or_default().push(u.line);
                    }
                }
            }
        }
        edges
    }
}

/// The layers of the crate docs: `(label, modules)` from the ground up.
fn declared_layers() -> Vec<(String, Vec<String>)> {
    let lib = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("src/lib.rs"))
        .expect("src/lib.rs");
    let docs: Vec<&str> = lib
        .lines()
        .filter_map(|l| l.strip_prefix("//!"))
        .map(|l| l.strip_prefix(' ').unwrap_or(l))
        .collect();
    let start = docs
        .iter()
        .position(|l| *l == "## Layers")
        .expect("the crate docs have a \"## Layers\" section")
        + 1;
    let mut items: Vec<String> = Vec::new();
    for l in docs[start..].iter().take_while(|l| !l.starts_with("## ")) {
        let numbered = l
            .split_once(". ")
            .is_some_and(|(n, _)| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()));
        if numbered {
            let (n, rest) = l.split_once(". ").expect("numbered");
            assert_eq!(
                n.parse::<usize>().ok(),
                Some(items.len() + 1),
                "layers are numbered 1, 2, …: {l}"
            );
            items.push(rest.to_string());
        } else if l.starts_with(' ') && !items.is_empty() {
            items.last_mut().expect("an item").push_str(l);
        }
    }
    assert!(
        !items.is_empty(),
        "the \"## Layers\" section lists no layers"
    );
    items
        .iter()
        .map(|item| {
            let label = item.split(':').next().unwrap_or(item).trim().to_string();
            let names = item
                .split('`')
                .skip(1)
                .step_by(2)
                .map(str::to_string)
                .collect();
            (label, names)
        })
        .collect()
}

/// Each module's layer (index into `layers`): the layer that lists it, else
/// the one that lists its nearest listed ancestor (never the root).
fn layer_of(
    c: &Crate,
    layers: &[(String, Vec<String>)],
) -> Result<BTreeMap<String, usize>, Vec<String>> {
    let mut listed = BTreeMap::new();
    let mut errors = Vec::new();
    for (i, (label, names)) in layers.iter().enumerate() {
        for n in names {
            if !c.modules.contains_key(n) {
                errors.push(format!(
                    "layer {} ({label}) lists `{n}`, which is no module",
                    i + 1
                ));
            } else if let Some(j) = listed.insert(n.clone(), i) {
                errors.push(format!("`{n}` is listed in layers {} and {}", j + 1, i + 1));
            }
        }
    }
    let mut of = BTreeMap::new();
    for m in c.modules.keys() {
        let mut cur = Some(m.as_str());
        while let Some(p) = cur.filter(|p| !listed.contains_key(*p)) {
            cur = parent(p).filter(|q| *q != "crate");
        }
        match cur.and_then(|p| listed.get(p)) {
            Some(&i) => {
                of.insert(m.clone(), i);
            }
            None => errors.push(format!("`{m}` ({}) is in no layer", c.modules[m].file)),
        }
    }
    if errors.is_empty() {
        Ok(of)
    } else {
        Err(errors)
    }
}

/// The strongly connected components of more than one module (Tarjan).
fn cycles(c: &Crate) -> Vec<Vec<String>> {
    struct Walk<'a> {
        next: BTreeMap<&'a str, Vec<&'a str>>,
        index: BTreeMap<&'a str, usize>,
        low: BTreeMap<&'a str, usize>,
        stack: Vec<&'a str>,
        out: Vec<Vec<String>>,
    }
    fn visit<'a>(w: &mut Walk<'a>, v: &'a str) {
        let i = w.index.len();
        w.index.insert(v, i);
        w.low.insert(v, i);
        w.stack.push(v);
        for u in w.next.get(v).cloned().unwrap_or_default() {
            if !w.index.contains_key(u) {
                visit(w, u);
                let l = w.low[u].min(w.low[v]);
                w.low.insert(v, l);
            } else if w.stack.contains(&u) {
                let l = w.index[u].min(w.low[v]);
                w.low.insert(v, l);
            }
        }
        if w.low[v] == w.index[v] {
            let at = w.stack.iter().position(|x| *x == v).expect("on the stack");
            let comp: Vec<String> = w.stack.drain(at..).map(str::to_string).collect();
            if comp.len() > 1 {
                w.out.push(comp);
            }
        }
    }
    let mut w = Walk {
        next: BTreeMap::new(),
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        out: Vec::new(),
    };
    for (a, b) in c.edges.keys() {
        w.next.entry(a.as_str()).or_default().push(b.as_str());
    }
    for m in c.modules.keys() {
        if !w.index.contains_key(m.as_str()) {
            visit(&mut w, m);
        }
    }
    w.out.iter_mut().for_each(|comp| comp.sort());
    w.out.sort();
    w.out
}

/// One cycle through the first module of `comp`, as `a → b → a`.
fn one_cycle(c: &Crate, comp: &[String]) -> String {
    let start = &comp[0];
    let mut came: BTreeMap<&str, &str> = BTreeMap::new();
    let mut queue = VecDeque::from([start.as_str()]);
    while let Some(v) = queue.pop_front() {
        for ((a, b), _) in c.edges.range((v.to_string(), String::new())..) {
            if a != v {
                break;
            }
            if comp.contains(b) && !came.contains_key(b.as_str()) {
                came.insert(b, v);
                queue.push_back(b);
            }
        }
        if came.contains_key(start.as_str()) {
            break;
        }
    }
    let mut path = vec![start.as_str()];
    let mut v = came[start.as_str()];
    while v != start {
        path.push(v);
        v = came[v];
    }
    path.push(start);
    path.reverse();
    let lines = |a: &str, b: &str| c.edges[&(a.to_string(), b.to_string())][0];
    path.windows(2)
        .map(|p| format!("{} ({}:{})", p[0], c.modules[p[0]].file, lines(p[0], p[1])))
        .chain([start.clone()])
        .collect::<Vec<_>>()
        .join(" → ")
}

#[test]
fn every_module_is_in_one_layer() {
    let c = Crate::read();
    if let Err(e) = layer_of(&c, &declared_layers()) {
        panic!(
            "the crate docs' layers do not match the modules:\n{}",
            e.join("\n")
        );
    }
}

#[test]
fn no_module_uses_a_higher_layer() {
    let c = Crate::read();
    let layers = declared_layers();
    let Ok(of) = layer_of(&c, &layers) else {
        return; // every_module_is_in_one_layer says why
    };
    let name = |m: &str| format!("`{m}` (layer {}, {})", of[m] + 1, layers[of[m]].0);
    let bad: Vec<String> = c
        .edges
        .iter()
        .filter(|((a, b), _)| of[b] > of[a])
        .map(|((a, b), lines)| {
            format!(
                "{}:{}: {} uses {}",
                c.modules[a].file,
                lines[0],
                name(a),
                name(b)
            )
        })
        .collect();
    assert!(
        bad.is_empty(),
        "uses of higher layers (see the crate docs' layers):\n{}",
        bad.join("\n")
    );
}

#[test]
fn the_module_graph_has_no_cycles() {
    let c = Crate::read();
    let found: Vec<String> = cycles(&c)
        .iter()
        .map(|comp| format!("{{{}}}: {}", comp.join(", "), one_cycle(&c, comp)))
        .collect();
    assert!(
        found.is_empty(),
        "modules that use each other (file:line of the first use):\n{}",
        found.join("\n")
    );
}
