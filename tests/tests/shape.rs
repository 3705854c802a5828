//! The shape of the source tree: no long functions, no module circles, no test file left out.
//!
//! Every crate under `crates/` and `benches/` is read as the compiler sees it: from its root
//! (`src/lib.rs` or `src/main.rs`) through its `mod` declarations, parsed with `syn`. Code under
//! `#[cfg(test)]` (a test module, its file, any other item) and `#[test]` functions are left
//! out, and so is everything inside a `macro_rules!` body; every other `.rs` file under `src/`
//! must be reached, so that none escapes the check.
//!
//! **Functions.** A function (free, in an `impl` or a trait's default body, or nested in
//! another) is measured from the line of its `fn` keyword to the line of its closing brace, both
//! counted (attributes and doc comments are not). The limit is [`CORE_LIMIT`] lines in ant-core
//! and ant-sim and [`ADAPTER_LIMIT`] in the other crates.
//!
//! **Module circles.** The modules of a crate are its files and its inline `mod m { .. }`
//! blocks, named by their path (`crate::sim::faults`). A reference is a `use` of a path inside
//! the crate (`crate::..`, `super::..`, `self::..`, or a path starting with a child module's or
//! an imported name), or a `crate::`/`super::`/`self::` path in code, macro arguments included.
//! Its target is the module that defines the named item: the path walks down the module tree,
//! and a name that a module only imports (`pub use terrain::Terrain`) is followed to where it
//! comes from (no edge if that is another crate; a name reached through a glob import counts as
//! the importing module's). A module and its submodules are one unit, so a reference from a
//! module into its own subtree, or from a module to one of its ancestors' own items
//! (`super::Simulation`), is no edge: that is how one module is split across files. Every other
//! reference, from module `A` to module `B`, is an edge between the two children of their
//! closest common ancestor that contain them (from `crate::world::validate` to `crate::fault`
//! is `world -> fault`). A circle is a cycle of these edges: the children of any module must
//! form a layering. A circle is reported as its strongly connected set of modules with every
//! edge inside it and the first reference that makes each edge.
//!
//! The allow-lists below name what may stay over a limit or in a circle for now; an entry
//! that no longer matches anything fails the test, so they only shrink.
//!
//! **Test binaries.** Each crate's integration tests and the benches are one binary whose
//! root (`tests/main.rs`, `benches/main.rs`) declares the files as modules, so a file without
//! its `mod` line would compile into nothing and its tests would silently not run: every `.rs`
//! file under those directories must be reached from its root (a `#[path]` counts).

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use proc_macro2::{Spacing, TokenStream, TokenTree};
use syn::visit::{self, Visit};

/// Longest function in the engine crates (ant-core, ant-sim), in lines.
const CORE_LIMIT: usize = 80;
/// Longest function in every other crate (the adapters ant-log, ant-cli, ant-py; the benches).
const ADAPTER_LIMIT: usize = 100;

/// Functions still over the limit that may stay so for now: (file from the repository root,
/// function as this check names it, why).
const LONG_ALLOWED: &[(&str, &str, &str)] = &[];

/// Module edges (crate, from, to; module paths below `crate::`) left out of the circle check,
/// with why.
const EDGES_ALLOWED: &[(&str, &str, &str, &str)] = &[];

fn limit_of(crate_name: &str) -> usize {
    match crate_name {
        "ant-core" | "ant-sim" => CORE_LIMIT,
        _ => ADAPTER_LIMIT,
    }
}

/// One module: a file or an inline `mod` block.
#[derive(Debug)]
struct Module {
    /// Path below the crate root (`["sim", "faults"]`); empty for the root.
    path: Vec<String>,
    parent: Option<usize>,
    children: BTreeMap<String, usize>,
    /// Names this module binds with `use` (alias, the path it stands for).
    aliases: Vec<(String, Vec<String>)>,
    /// References made in this module: (path, file, line).
    refs: Vec<(Vec<String>, String, usize)>,
}

/// A function found over its limit or not: where, what, how long.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Function {
    file: String,
    line: usize,
    name: String,
    lines: usize,
}

/// One crate read from its root.
#[derive(Debug)]
struct Crate {
    name: String,
    modules: Vec<Module>,
    functions: Vec<Function>,
    /// Files read (reached through `mod`), and files declared under `#[cfg(test)]`.
    files: BTreeSet<PathBuf>,
    test_files: BTreeSet<PathBuf>,
}

impl Crate {
    /// Reads a crate whose root file is `root`, through `read` (a file's text, or `None`).
    fn load(
        name: &str,
        root: &Path,
        read: &dyn Fn(&Path) -> Option<String>,
    ) -> Result<Crate, String> {
        let mut krate = Crate {
            name: name.to_owned(),
            modules: vec![Module {
                path: Vec::new(),
                parent: None,
                children: BTreeMap::new(),
                aliases: Vec::new(),
                refs: Vec::new(),
            }],
            functions: Vec::new(),
            files: BTreeSet::new(),
            test_files: BTreeSet::new(),
        };
        let dir = root.parent().unwrap_or(Path::new("")).to_path_buf();
        let mut pending = vec![(root.to_path_buf(), 0usize, dir)];
        while let Some((file, module, child_dir)) = pending.pop() {
            let text = read(&file).ok_or_else(|| format!("{}: cannot read", file.display()))?;
            let ast = syn::parse_file(&text)
                .map_err(|e| format!("{}:{}: {e}", file.display(), e.span().start().line))?;
            krate.files.insert(file.clone());
            let mut walker = Walker {
                krate: &mut krate,
                file: file.display().to_string(),
                stack: vec![(module, child_dir)],
                impl_of: Vec::new(),
                declared: Vec::new(),
            };
            walker.visit_file(&ast);
            let declared = std::mem::take(&mut walker.declared);
            for (name, module, dir, test, at) in declared {
                let (candidates, child_dir) = match at {
                    Some(at) => {
                        let found = normalized(&file.parent().unwrap_or(Path::new("")).join(at));
                        let child_dir = if found.ends_with("mod.rs") {
                            found.parent().unwrap_or(Path::new("")).to_path_buf()
                        } else {
                            found.with_extension("")
                        };
                        (vec![found], child_dir)
                    }
                    None => (
                        vec![
                            dir.join(format!("{name}.rs")),
                            dir.join(&name).join("mod.rs"),
                        ],
                        dir.join(&name),
                    ),
                };
                let found = candidates
                    .into_iter()
                    .find(|p| read(p).is_some())
                    .ok_or_else(|| format!("{}: `mod {name};` has no file", file.display()))?;
                if test {
                    krate.test_files.insert(found);
                } else {
                    let child = krate.add_module(module, &name);
                    pending.push((found, child, child_dir));
                }
            }
        }
        Ok(krate)
    }

    fn add_module(&mut self, parent: usize, name: &str) -> usize {
        let mut path = self.modules[parent].path.clone();
        path.push(name.to_owned());
        self.modules.push(Module {
            path,
            parent: Some(parent),
            children: BTreeMap::new(),
            aliases: Vec::new(),
            refs: Vec::new(),
        });
        let id = self.modules.len() - 1;
        self.modules[parent].children.insert(name.to_owned(), id);
        id
    }

    fn display(&self, module: usize) -> String {
        let path = &self.modules[module].path;
        if path.is_empty() {
            "crate".to_owned()
        } else {
            format!("crate::{}", path.join("::"))
        }
    }

    fn ancestors(&self, module: usize) -> Vec<usize> {
        let mut chain = vec![module];
        while let Some(p) = self.modules[chain[chain.len() - 1]].parent {
            chain.push(p);
        }
        chain.reverse();
        chain
    }

    /// The module that defines what `path`, written in module `from`, names; `None` when it
    /// lies outside the crate (another crate, the prelude, a local name).
    fn resolve(&self, from: usize, path: &[String], depth: usize) -> Option<usize> {
        let first = path.first()?;
        let (mut at, rest) = match first.as_str() {
            "crate" => (0, &path[1..]),
            "self" => (from, &path[1..]),
            "super" => {
                let mut at = from;
                let mut i = 0;
                while path.get(i).is_some_and(|s| s == "super") {
                    at = self.modules[at].parent?;
                    i += 1;
                }
                (at, &path[i..])
            }
            _ if self.modules[from].children.contains_key(first) => (from, path),
            _ => {
                let (_, target) = self.modules[from]
                    .aliases
                    .iter()
                    .find(|(a, _)| a == first)?;
                if depth > 8 || target.first() == Some(first) {
                    return None;
                }
                let mut full = target.clone();
                full.extend_from_slice(&path[1..]);
                return self.resolve(from, &full, depth + 1);
            }
        };
        for (i, seg) in rest.iter().enumerate() {
            if let Some(&child) = self.modules[at].children.get(seg) {
                at = child;
                continue;
            }
            let alias = self.modules[at].aliases.iter().find(|(a, _)| a == seg);
            if let Some((_, target)) = alias.filter(|_| depth <= 8) {
                let mut full = target.clone();
                full.extend_from_slice(&rest[i + 1..]);
                return self.resolve(at, &full, depth + 1);
            }
            return Some(at);
        }
        Some(at)
    }

    /// The edges between sibling modules, each with its first reference (file:line path).
    fn edges(&self) -> BTreeMap<(usize, usize), String> {
        let mut edges = BTreeMap::new();
        for (from, module) in self.modules.iter().enumerate() {
            for (path, file, line) in &module.refs {
                let Some(to) = self.resolve(from, path, 0) else {
                    continue;
                };
                let (a, b) = (self.ancestors(from), self.ancestors(to));
                let common = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
                if common == a.len() || common == b.len() {
                    continue; // into its own subtree, or to an ancestor's own items
                }
                edges
                    .entry((a[common], b[common]))
                    .or_insert_with(|| format!("{file}:{line} `{}`", path.join("::")));
            }
        }
        edges
    }

    /// Every circle: the modules of each strongly connected set with more than one module,
    /// with the edges inside it, after leaving out `allowed` edges.
    fn circles(&self, allowed: &BTreeSet<(usize, usize)>) -> Vec<String> {
        let edges: BTreeMap<_, _> = self
            .edges()
            .into_iter()
            .filter(|(e, _)| !allowed.contains(e))
            .collect();
        let n = self.modules.len();
        // Reachability by repeated relaxation: the graphs have tens of modules.
        let mut reach = vec![vec![false; n]; n];
        for &(a, b) in edges.keys() {
            reach[a][b] = true;
        }
        for k in 0..n {
            let via = reach[k].clone();
            for row in &mut reach {
                if row[k] {
                    for (r, &v) in row.iter_mut().zip(&via) {
                        *r |= v;
                    }
                }
            }
        }
        let mut seen = vec![false; n];
        let mut circles = Vec::new();
        for i in 0..n {
            if seen[i] || !reach[i][i] {
                continue;
            }
            let set: Vec<usize> = (0..n)
                .filter(|&j| j == i || (reach[i][j] && reach[j][i]))
                .collect();
            let mut text = format!(
                "{}: circle between {}:",
                self.name,
                set.iter()
                    .map(|&m| self.display(m))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
            for (&(a, b), site) in &edges {
                if set.contains(&a) && set.contains(&b) {
                    let _ = write!(
                        text,
                        "\n    {} -> {} ({site})",
                        self.display(a),
                        self.display(b)
                    );
                }
            }
            for &m in &set {
                seen[m] = true;
            }
            circles.push(text);
        }
        circles
    }

    /// The module with this path below the crate root (`"sim::faults"`), if any.
    fn module(&self, path: &str) -> Option<usize> {
        let segs: Vec<&str> = if path.is_empty() {
            Vec::new()
        } else {
            path.split("::").collect()
        };
        self.modules.iter().position(|m| m.path == segs)
    }
}

/// Whether an item's attributes mark it test-only (`#[cfg(test)]`, `#[test]`, `#[tokio::test]`).
fn is_test(attrs: &[syn::Attribute]) -> bool {
    attrs.iter().any(|a| {
        let path = a.path();
        if path.segments.last().is_some_and(|s| s.ident == "test") {
            return true;
        }
        path.is_ident("cfg") && a.parse_args::<syn::Ident>().is_ok_and(|i| i == "test")
    })
}

/// Walks one file: records its functions, `use`s, references and `mod` declarations.
struct Walker<'a> {
    krate: &'a mut Crate,
    file: String,
    /// The module being read, innermost last, with the directory its `mod x;` files live in.
    stack: Vec<(usize, PathBuf)>,
    /// The `impl` blocks being read, innermost last: the type's name.
    impl_of: Vec<String>,
    /// `mod x;` declarations: (name, parent module, directory, under `#[cfg(test)]`, the
    /// file a `#[path]` names relative to the declaring file's directory).
    declared: Vec<Declared>,
}

/// A `mod x;` declaration; see [`Walker::declared`].
type Declared = (String, usize, PathBuf, bool, Option<PathBuf>);

/// The file a `#[path = "..."]` attribute names, if there is one.
fn path_attribute(attrs: &[syn::Attribute]) -> Option<PathBuf> {
    attrs
        .iter()
        .find(|a| a.path().is_ident("path"))
        .and_then(|a| {
            let syn::Meta::NameValue(nv) = &a.meta else {
                return None;
            };
            match &nv.value {
                syn::Expr::Lit(syn::ExprLit {
                    lit: syn::Lit::Str(s),
                    ..
                }) => Some(PathBuf::from(s.value())),
                _ => None,
            }
        })
}

/// `path` with its `.` and `..` components folded away (no file system lookups).
fn normalized(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            std::path::Component::CurDir => {}
            std::path::Component::ParentDir if out.file_name().is_some() => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

impl Walker<'_> {
    fn module(&self) -> usize {
        self.stack.last().map_or(0, |(m, _)| *m)
    }

    fn function(&mut self, attrs: &[syn::Attribute], sig: &syn::Signature, block: &syn::Block) {
        let start = sig.fn_token.span.start().line;
        let end = block.brace_token.span.close().start().line;
        let name = match self.impl_of.last() {
            Some(ty) => format!("{ty}::{}", sig.ident),
            None => sig.ident.to_string(),
        };
        if !is_test(attrs) {
            self.krate.functions.push(Function {
                file: self.file.clone(),
                line: start,
                name,
                lines: end + 1 - start,
            });
        }
    }

    fn reference(&mut self, path: Vec<String>, line: usize) {
        let module = self.module();
        self.krate.modules[module]
            .refs
            .push((path, self.file.clone(), line));
    }

    /// Flattens a `use` tree into its paths; each binds a name unless it is a glob or `_`.
    fn use_tree(&mut self, prefix: &mut Vec<String>, tree: &syn::UseTree, line: usize) {
        match tree {
            syn::UseTree::Path(p) => {
                prefix.push(p.ident.to_string());
                self.use_tree(prefix, &p.tree, line);
                prefix.pop();
            }
            syn::UseTree::Name(n) if n.ident == "self" => {
                self.bind(prefix.clone(), prefix.last().cloned(), line)
            }
            syn::UseTree::Name(n) => {
                let mut path = prefix.clone();
                path.push(n.ident.to_string());
                self.bind(path, Some(n.ident.to_string()), line);
            }
            syn::UseTree::Rename(r) => {
                let mut path = prefix.clone();
                if r.ident != "self" {
                    path.push(r.ident.to_string());
                }
                let alias = (r.rename != "_").then(|| r.rename.to_string());
                self.bind(path, alias, line);
            }
            syn::UseTree::Glob(_) => self.bind(prefix.clone(), None, line),
            syn::UseTree::Group(g) => {
                for t in &g.items {
                    self.use_tree(prefix, t, line);
                }
            }
        }
    }

    fn bind(&mut self, path: Vec<String>, alias: Option<String>, line: usize) {
        let module = self.module();
        if let Some(alias) = alias {
            self.krate.modules[module]
                .aliases
                .push((alias, path.clone()));
        }
        self.reference(path, line);
    }

    /// `crate::a::b`, `super::x`, `self::y` paths in a macro's tokens.
    fn macro_tokens(&mut self, tokens: TokenStream) {
        let tokens: Vec<TokenTree> = tokens.into_iter().collect();
        let mut i = 0;
        while i < tokens.len() {
            match &tokens[i] {
                TokenTree::Group(g) => self.macro_tokens(g.stream()),
                TokenTree::Ident(id) if id == "crate" || id == "super" || id == "self" => {
                    let line = id.span().start().line;
                    let mut path = vec![id.to_string()];
                    while let (
                        Some(TokenTree::Punct(a)),
                        Some(TokenTree::Punct(b)),
                        Some(TokenTree::Ident(next)),
                    ) = (tokens.get(i + 1), tokens.get(i + 2), tokens.get(i + 3))
                    {
                        if a.as_char() != ':' || a.spacing() != Spacing::Joint || b.as_char() != ':'
                        {
                            break;
                        }
                        path.push(next.to_string());
                        i += 3;
                    }
                    if path.len() > 1 {
                        self.reference(path, line);
                    }
                }
                _ => {}
            }
            i += 1;
        }
    }
}

impl<'ast> Visit<'ast> for Walker<'_> {
    fn visit_item(&mut self, item: &'ast syn::Item) {
        let attrs = match item {
            syn::Item::Const(i) => &i.attrs,
            syn::Item::Enum(i) => &i.attrs,
            syn::Item::Fn(i) => &i.attrs,
            syn::Item::Impl(i) => &i.attrs,
            syn::Item::Macro(i) => &i.attrs,
            syn::Item::Mod(i) => &i.attrs,
            syn::Item::Static(i) => &i.attrs,
            syn::Item::Struct(i) => &i.attrs,
            syn::Item::Trait(i) => &i.attrs,
            syn::Item::Type(i) => &i.attrs,
            syn::Item::Union(i) => &i.attrs,
            syn::Item::Use(i) => &i.attrs,
            _ => return visit::visit_item(self, item),
        };
        let test_mod_file = matches!(item, syn::Item::Mod(m) if m.content.is_none());
        if is_test(attrs) && !test_mod_file {
            return;
        }
        visit::visit_item(self, item);
    }

    fn visit_item_mod(&mut self, item: &'ast syn::ItemMod) {
        let (parent, dir) = self.stack.last().cloned().unwrap_or((0, PathBuf::new()));
        let name = item.ident.to_string();
        match &item.content {
            None => self.declared.push((
                name,
                parent,
                dir,
                is_test(&item.attrs),
                path_attribute(&item.attrs),
            )),
            Some((_, items)) => {
                let module = self.krate.add_module(parent, &name);
                self.stack.push((module, dir.join(&name)));
                for i in items {
                    self.visit_item(i);
                }
                self.stack.pop();
            }
        }
    }

    fn visit_item_fn(&mut self, item: &'ast syn::ItemFn) {
        self.function(&item.attrs, &item.sig, &item.block);
        let outer = std::mem::take(&mut self.impl_of);
        visit::visit_item_fn(self, item);
        self.impl_of = outer;
    }

    fn visit_item_impl(&mut self, item: &'ast syn::ItemImpl) {
        let name = match &*item.self_ty {
            syn::Type::Path(p) => p.path.segments.last().map(|s| s.ident.to_string()),
            _ => None,
        };
        self.impl_of.push(name.unwrap_or_else(|| "_".to_owned()));
        visit::visit_item_impl(self, item);
        self.impl_of.pop();
    }

    fn visit_impl_item_fn(&mut self, item: &'ast syn::ImplItemFn) {
        if is_test(&item.attrs) {
            return;
        }
        self.function(&item.attrs, &item.sig, &item.block);
        visit::visit_impl_item_fn(self, item);
    }

    fn visit_trait_item_fn(&mut self, item: &'ast syn::TraitItemFn) {
        if is_test(&item.attrs) {
            return;
        }
        if let Some(block) = &item.default {
            self.function(&item.attrs, &item.sig, block);
        }
        visit::visit_trait_item_fn(self, item);
    }

    fn visit_item_use(&mut self, item: &'ast syn::ItemUse) {
        if item.leading_colon.is_none() {
            let line = item.use_token.span.start().line;
            self.use_tree(&mut Vec::new(), &item.tree, line);
        }
    }

    fn visit_path(&mut self, path: &'ast syn::Path) {
        let first = path.segments.first().map(|s| s.ident.to_string());
        if path.leading_colon.is_none()
            && path.segments.len() > 1
            && matches!(first.as_deref(), Some("crate" | "super" | "self"))
        {
            let line = path.segments[0].ident.span().start().line;
            self.reference(
                path.segments.iter().map(|s| s.ident.to_string()).collect(),
                line,
            );
        }
        visit::visit_path(self, path);
    }

    fn visit_macro(&mut self, mac: &'ast syn::Macro) {
        self.macro_tokens(mac.tokens.clone());
        visit::visit_macro(self, mac);
    }

    fn visit_item_macro(&mut self, item: &'ast syn::ItemMacro) {
        // A `macro_rules!` body is a pattern, not code of this module.
        if !item.mac.path.is_ident("macro_rules") {
            visit::visit_item_macro(self, item);
        }
    }
}

/// The findings over a set of crates: every long function and every circle, minus what the
/// allow-lists name; an allow-list entry that no longer matches is a finding too.
fn findings(
    crates: &[Crate],
    long_allowed: &[(&str, &str, &str)],
    edges_allowed: &[(&str, &str, &str, &str)],
) -> Vec<String> {
    let mut out = Vec::new();
    let mut used = BTreeSet::new();
    for krate in crates {
        let limit = limit_of(&krate.name);
        for f in &krate.functions {
            if f.lines <= limit {
                continue;
            }
            if let Some(i) = long_allowed
                .iter()
                .position(|(file, name, _)| *file == f.file && *name == f.name)
            {
                used.insert(i);
                continue;
            }
            out.push(format!(
                "{}:{} {} is {} lines (limit {limit})",
                f.file, f.line, f.name, f.lines
            ));
        }
        let mut allowed = BTreeSet::new();
        for (c, from, to, _) in edges_allowed.iter().filter(|(c, ..)| *c == krate.name) {
            match (krate.module(from), krate.module(to)) {
                (Some(a), Some(b)) if krate.edges().contains_key(&(a, b)) => {
                    allowed.insert((a, b));
                }
                _ => out.push(format!(
                    "{c}: allowed edge {from} -> {to} is not an edge (remove it)"
                )),
            }
        }
        out.extend(krate.circles(&allowed));
    }
    for (i, (file, name, _)) in long_allowed.iter().enumerate() {
        if !used.contains(&i) {
            out.push(format!(
                "{file}: allowed long function {name} is within the limit or gone (remove it)"
            ));
        }
    }
    out
}

/// The repository's crates, read from disk, and the `.rs` files under their `src/` that no
/// `mod` reaches.
fn repository() -> (Vec<Crate>, Vec<String>) {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let read = |p: &Path| std::fs::read_to_string(repo.join(p)).ok();
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(repo.join("crates"))
        .expect("crates/ is readable")
        .map(|e| PathBuf::from("crates").join(e.expect("a directory entry").file_name()))
        .collect();
    dirs.push(PathBuf::from("benches"));
    dirs.sort();
    let mut crates = Vec::new();
    let mut unreached = Vec::new();
    for dir in dirs {
        let name = match dir.file_name().and_then(|n| n.to_str()) {
            Some("benches") => "antcov-benches".to_owned(),
            Some(n) => n.to_owned(),
            None => continue,
        };
        let root = ["lib.rs", "main.rs"]
            .iter()
            .map(|f| dir.join("src").join(f))
            .find(|p| repo.join(p).is_file())
            .unwrap_or_else(|| panic!("{}: no src/lib.rs or src/main.rs", dir.display()));
        let krate = Crate::load(&name, &root, &read).unwrap_or_else(|e| panic!("{e}"));
        let mut stack = vec![dir.join("src")];
        while let Some(d) = stack.pop() {
            for entry in std::fs::read_dir(repo.join(&d)).expect("a readable directory") {
                let path = d.join(entry.expect("a directory entry").file_name());
                if repo.join(&path).is_dir() {
                    stack.push(path);
                } else if path.extension().is_some_and(|e| e == "rs")
                    && !krate.files.contains(&path)
                    && !krate.test_files.contains(&path)
                {
                    unreached.push(format!(
                        "{}: not reached from {}",
                        path.display(),
                        root.display()
                    ));
                }
            }
        }
        crates.push(krate);
    }
    (crates, unreached)
}

/// The `.rs` files under `dir` (relative to the repository `repo`), recursively.
fn rust_files(repo: &Path, dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(repo.join(&d)).expect("a readable directory") {
            let path = d.join(entry.expect("a directory entry").file_name());
            if repo.join(&path).is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                out.push(path);
            }
        }
    }
    out.sort();
    out
}

#[test]
fn every_test_and_bench_file_is_part_of_its_binary() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let read = |p: &Path| std::fs::read_to_string(repo.join(p)).ok();
    let mut roots: Vec<PathBuf> = std::fs::read_dir(repo.join("crates"))
        .expect("crates/ is readable")
        .map(|e| {
            let name = e.expect("a directory entry").file_name();
            PathBuf::from("crates").join(name).join("tests/main.rs")
        })
        .filter(|p| repo.join(p).is_file())
        .collect();
    roots.extend(["tests/tests/main.rs", "benches/benches/main.rs"].map(PathBuf::from));
    roots.sort();
    assert!(roots.len() >= 5, "the roots were found: {roots:?}");
    let mut reached = BTreeSet::new();
    for root in &roots {
        let krate = Crate::load("tests", root, &read).unwrap_or_else(|e| panic!("{e}"));
        reached.extend(krate.files);
    }
    let left_out: Vec<String> = roots
        .iter()
        .flat_map(|root| rust_files(&repo, root.parent().expect("a directory")))
        .filter(|f| !reached.contains(f))
        .map(|f| format!("{}: no `mod` of its binary's root reaches it", f.display()))
        .collect();
    assert!(left_out.is_empty(), "{}", left_out.join("\n"));
}

#[test]
fn the_tree_has_no_long_functions_and_no_module_circles() {
    let (crates, mut out) = repository();
    assert!(
        crates
            .iter()
            .any(|c| c.name == "ant-sim" && c.functions.len() > 100),
        "the tree was read"
    );
    out.extend(findings(&crates, LONG_ALLOWED, EDGES_ALLOWED));
    assert!(
        out.is_empty(),
        "{} shape findings:\n{}",
        out.len(),
        out.join("\n")
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load(name: &str, files: &[(&str, &str)]) -> Crate {
        let files: BTreeMap<PathBuf, String> = files
            .iter()
            .map(|(p, t)| (PathBuf::from(p), t.to_string()))
            .collect();
        Crate::load(name, Path::new("src/lib.rs"), &|p| files.get(p).cloned()).expect("parses")
    }

    fn body(lines: usize) -> String {
        (0..lines)
            .map(|i| format!("    let _x{i} = {i};\n"))
            .collect()
    }

    #[test]
    fn a_path_attribute_names_the_file_from_the_declaring_files_directory() {
        let k = load(
            "ant-cli",
            &[
                (
                    "src/lib.rs",
                    "mod a;\n#[path = \"../common/x.rs\"]\nmod x;\n",
                ),
                ("src/a.rs", "#[path = \"a/b.rs\"]\nmod b;\n"),
                ("src/a/b.rs", ""),
                ("common/x.rs", "mod y;\n"),
                ("common/x/y.rs", ""),
            ],
        );
        let files: Vec<&str> = k.files.iter().filter_map(|p| p.to_str()).collect();
        assert_eq!(
            files,
            [
                "common/x/y.rs",
                "common/x.rs",
                "src/a/b.rs",
                "src/a.rs",
                "src/lib.rs"
            ]
        );
    }

    #[test]
    fn a_long_function_is_found_with_its_place_and_length() {
        // 81 lines: `fn` line, 79 body lines, closing brace.
        let long = format!(
            "//! doc\n\npub struct S;\nimpl S {{\n    pub fn long() {{\n{}    }}\n}}\n",
            body(79)
        );
        let ok = format!("fn short() {{\n{}}}\n", body(78));
        let tests = format!(
            "#[cfg(test)]\nmod tests {{\n    fn helper() {{\n{}    }}\n}}\n#[test]\nfn t() {{\n{}}}\n",
            body(200),
            body(200)
        );
        let k = load(
            "ant-sim",
            &[
                ("src/lib.rs", &format!("mod a;\n{ok}{tests}")),
                ("src/a.rs", &long),
            ],
        );
        let found = findings(&[k], &[], &[]);
        assert_eq!(
            found,
            vec!["src/a.rs:5 S::long is 81 lines (limit 80)".to_owned()]
        );
        // The same function is within the adapters' limit, and an allowed one is not reported.
        let k = load(
            "ant-cli",
            &[
                ("src/lib.rs", &format!("mod a;\n{ok}")),
                ("src/a.rs", &long),
            ],
        );
        assert!(findings(&[k], &[], &[]).is_empty());
        let k = load(
            "ant-sim",
            &[("src/lib.rs", "mod a;\n"), ("src/a.rs", &long)],
        );
        assert!(findings(&[k], &[("src/a.rs", "S::long", "why")], &[]).is_empty());
        // A test module in a file of its own is left out.
        let k = load(
            "ant-sim",
            &[
                ("src/lib.rs", "#[cfg(test)]\nmod tests;\n"),
                ("src/tests.rs", &long),
            ],
        );
        assert!(findings(&[k], &[], &[]).is_empty());
        // A stale allow-list entry is reported.
        let k = load("ant-sim", &[("src/lib.rs", &ok)]);
        assert_eq!(
            findings(&[k], &[("src/a.rs", "S::long", "why")], &[]).len(),
            1
        );
    }

    #[test]
    fn a_circle_between_siblings_is_found_through_subtrees_macros_and_re_exports() {
        let files = [
            ("src/lib.rs", "pub mod a;\npub mod b;\npub mod c;\n"),
            // a's child uses b through a path in a macro.
            ("src/a/mod.rs", "mod inner;\npub struct A;\n"),
            (
                "src/a/inner.rs",
                "use super::A;\nfn f() { let _ = format!(\"{}\", crate::b::name()); }\n",
            ),
            // b uses c's re-export of a's item: the edge is b -> a.
            (
                "src/b.rs",
                "pub fn name() -> &'static str { \"b\" }\nfn g(_: crate::c::A) {}\n",
            ),
            ("src/c.rs", "pub use crate::a::A;\n"),
        ];
        let k = load("ant-sim", &files);
        let found = findings(&[k], &[], &[]);
        assert_eq!(found.len(), 1, "{found:?}");
        assert!(
            found[0].starts_with("ant-sim: circle between crate::a, crate::b:"),
            "{}",
            found[0]
        );
        assert!(
            found[0].contains("crate::a -> crate::b (src/a/inner.rs:2 `crate::b::name`)"),
            "{}",
            found[0]
        );
        assert!(
            found[0].contains("crate::b -> crate::a (src/b.rs:2 `crate::c::A`)"),
            "{}",
            found[0]
        );
        // Allowing one edge of it breaks the circle; parent and child using each other is none.
        let k = load("ant-sim", &files);
        assert!(findings(&[k], &[], &[("ant-sim", "b", "a", "why")]).is_empty());
        let k = load(
            "ant-sim",
            &[
                ("src/lib.rs", "pub mod a;\nfn f(_: a::A) {}\n"),
                ("src/a.rs", "pub struct A;\nfn g() { super::f(A) }\n"),
            ],
        );
        assert!(findings(&[k], &[], &[]).is_empty());
    }
}
