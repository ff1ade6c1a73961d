//! The structure docs/ARCHITECTURE.md describes, checked on the sources themselves: no
//! import cycle between the files of a crate, no source file over 500 lines, the URDF read
//! in one place (urdf-rs used by the kinematics crate alone), and nothing pointing outside
//! the repository.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use crate::common::root;

/// The source directories of the crates (and of the command line).
fn source_roots() -> Vec<PathBuf> {
    let mut roots = vec![root().join("src")];
    let mut crates: Vec<PathBuf> = std::fs::read_dir(root().join("crates"))
        .unwrap()
        .map(|e| e.unwrap().path().join("src"))
        .filter(|p| p.is_dir())
        .collect();
    crates.sort();
    roots.extend(crates);
    roots
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    files_with(dir, &["rs"], out);
}

/// The files under `dir` whose extension is one of `extensions`, in a stable order,
/// outside build output, dependencies and hidden folders.
fn files_with(dir: &Path, extensions: &[&str], out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        let name = p.file_name().unwrap().to_string_lossy();
        if p.is_dir() {
            if !(name.starts_with('.') || name == "target" || name == "node_modules") {
                files_with(&p, extensions, out);
            }
        } else if p
            .extension()
            .is_some_and(|e| extensions.iter().any(|x| e == *x))
        {
            out.push(p);
        }
    }
}

/// A file's module path in its crate: `scene::resolve` for `scene/resolve.rs`, `scene`
/// for `scene/mod.rs`, the empty path for `lib.rs` or `main.rs`.
fn module_of(src: &Path, file: &Path) -> String {
    let rel = file.strip_prefix(src).unwrap().with_extension("");
    let parts: Vec<String> = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    match parts.as_slice() {
        [only] if only == "lib" || only == "main" => String::new(),
        [init @ .., last] if last == "mod" => init.join("::"),
        all => all.join("::"),
    }
}

/// The paths a file names after `crate::` or `super::` (brace groups opened one level),
/// as module paths of its crate; its tests are left out.
fn named_paths(text: &str, module: &str) -> Vec<String> {
    let code = text.split("#[cfg(test)]").next().unwrap_or(text);
    let parent = module.rsplit_once("::").map_or("", |(p, _)| p).to_string();
    let mut out = Vec::new();
    for (prefix, base) in [("crate::", String::new()), ("super::", parent)] {
        let join = |item: &str| match base.as_str() {
            "" => item.to_string(),
            b => format!("{b}::{item}"),
        };
        let mut rest = code;
        while let Some(at) = rest.find(prefix) {
            // `pivot_crate::` or `my_super::` are other names.
            let before = rest[..at].chars().last();
            rest = &rest[at + prefix.len()..];
            if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
                continue;
            }
            if let Some(group) = rest.strip_prefix('{') {
                let end = group.find('}').unwrap_or(group.len());
                for item in group[..end].split(',') {
                    let item = item.split_whitespace().next().unwrap_or("");
                    if !item.is_empty() {
                        out.push(join(item));
                    }
                }
            } else {
                let end = rest
                    .find(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':'))
                    .unwrap_or(rest.len());
                out.push(join(rest[..end].trim_end_matches(':')));
            }
        }
    }
    out
}

/// Module → the other modules of its crate it imports from.
fn import_graph(src: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let mut files = Vec::new();
    rust_files(src, &mut files);
    let modules: BTreeMap<String, PathBuf> = files
        .iter()
        .map(|f| (module_of(src, f), f.clone()))
        .collect();
    let mut graph = BTreeMap::new();
    for (module, file) in &modules {
        let text = std::fs::read_to_string(file).unwrap();
        let mut deps = BTreeSet::new();
        for path in named_paths(&text, module) {
            // The longest module the path names (an item's path names its module).
            let parts: Vec<&str> = path.split("::").collect();
            if let Some(m) = (1..=parts.len())
                .rev()
                .map(|k| parts[..k].join("::"))
                .find(|m| modules.contains_key(m))
            {
                if &m != module && !m.is_empty() {
                    deps.insert(m);
                }
            }
        }
        graph.insert(module.clone(), deps);
    }
    graph
}

/// A cycle through `start`, if there is one (depth-first).
fn cycle_from(graph: &BTreeMap<String, BTreeSet<String>>, start: &str) -> Option<Vec<String>> {
    fn walk(
        graph: &BTreeMap<String, BTreeSet<String>>,
        start: &str,
        path: &mut Vec<String>,
        seen: &mut BTreeSet<String>,
    ) -> bool {
        let at = path.last().unwrap().clone();
        for next in &graph[&at] {
            if next == start {
                return true;
            }
            if seen.insert(next.clone()) {
                path.push(next.clone());
                if walk(graph, start, path, seen) {
                    return true;
                }
                path.pop();
            }
        }
        false
    }
    let mut path = vec![start.to_string()];
    let mut seen = BTreeSet::from([start.to_string()]);
    walk(graph, start, &mut path, &mut seen).then_some(path)
}

#[test]
fn no_file_imports_from_a_file_that_imports_from_it() {
    let mut cycles = Vec::new();
    for src in source_roots() {
        let graph = import_graph(&src);
        for module in graph.keys() {
            if let Some(c) = cycle_from(&graph, module) {
                cycles.push(format!("{}: {} → {module}", src.display(), c.join(" → ")));
                break; // one per crate is enough to read
            }
        }
    }
    assert!(cycles.is_empty(), "import cycles:\n{}", cycles.join("\n"));
}

/// In the twin, the scene layer (files → `Scene`) sits on top: the simulation (inputs,
/// plants, the loop's pieces) and the reports (trace, summary, metrics, figures) take
/// their settings as plain values and never read the scene's types. Only what runs a
/// whole scene — the run, a stepped session of it, a sweep, a campaign — imports `scene`.
#[test]
fn only_what_runs_a_whole_scene_imports_the_scene_layer() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("crates/twin/src");
    let graph = import_graph(&src);
    // The run's entry, its loop and its files read the scene; its plants, input and
    // watches are given what they need.
    let runs_scenes = |m: &str| {
        [
            "run",
            "run::periods",
            "run::outputs",
            "run::session",
            "campaign",
        ]
        .contains(&m)
            || m.starts_with("campaign::")
    };
    let offenders: Vec<String> = graph
        .iter()
        .filter(|(m, _)| !m.is_empty() && !m.starts_with("scene") && !runs_scenes(m))
        .filter(|(_, deps)| {
            deps.iter()
                .any(|d| d == "scene" || d.starts_with("scene::"))
        })
        .map(|(m, deps)| format!("{m} imports {deps:?}"))
        .collect();
    assert!(offenders.is_empty(), "{}", offenders.join("\n"));
    // The check sees the imports it should: the run does read the scene.
    assert!(
        graph["run"].iter().any(|d| d.starts_with("scene")),
        "{:?}",
        graph["run"]
    );
}

/// The checker sees a cycle where there is one: two files naming each other, directly and
/// through a brace group, and `super::` from a nested module.
#[test]
fn the_cycle_check_finds_a_planted_cycle() {
    let dir = crate::common::scratch("architecture");
    let src = dir.join("src");
    std::fs::create_dir_all(src.join("scene")).unwrap();
    std::fs::write(src.join("lib.rs"), "mod run; mod plot; mod scene;\n").unwrap();
    std::fs::write(src.join("run.rs"), "use crate::{log, plot};\n").unwrap();
    std::fs::write(src.join("plot.rs"), "use crate::run::RunError;\n").unwrap();
    std::fs::write(src.join("scene/mod.rs"), "mod a; mod b;\n").unwrap();
    std::fs::write(src.join("scene/a.rs"), "use super::b::Thing;\n").unwrap();
    std::fs::write(src.join("scene/b.rs"), "use pivot_crate::x; fn f() {}\n").unwrap();
    let graph = import_graph(&src);
    assert!(
        graph["run"].contains("plot") && graph["plot"].contains("run"),
        "{graph:?}"
    );
    assert!(cycle_from(&graph, "run").is_some());
    assert!(graph["scene::a"].contains("scene::b"));
    assert!(graph["scene::b"].is_empty(), "{graph:?}");
    assert!(cycle_from(&graph, "scene::a").is_none());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn no_source_file_is_over_500_lines() {
    let mut long = Vec::new();
    for src in source_roots() {
        let mut files = Vec::new();
        rust_files(&src, &mut files);
        for f in files {
            let lines = std::fs::read_to_string(&f).unwrap().lines().count();
            if lines > 500 {
                long.push(format!("{}: {lines} lines", f.display()));
            }
        }
    }
    assert!(long.is_empty(), "split these:\n{}", long.join("\n"));
}

#[test]
fn the_urdf_is_read_by_the_kinematics_crate_alone() {
    let mut readers = Vec::new();
    for src in source_roots() {
        if src.starts_with(root().join("crates/kinematics")) {
            continue;
        }
        let mut files = Vec::new();
        rust_files(&src, &mut files);
        for f in files {
            if std::fs::read_to_string(&f).unwrap().contains("urdf_rs") {
                readers.push(f.display().to_string());
            }
        }
    }
    assert!(
        readers.is_empty(),
        "urdf-rs used outside kinematics: {readers:?}"
    );
}

/// The repository stands on its own: no file sends the reader to the design notes or the
/// paper outside it (what the code needs of them is in docs/).
#[test]
fn nothing_points_outside_the_repository() {
    let mut files = Vec::new();
    files_with(root(), &["rs", "md", "toml", "py"], &mut files);
    assert!(files.len() > 100, "only {} files found", files.len());
    // Spelled in two halves so that this file does not match itself.
    let needle = format!("{}{}", "shared", "/");
    let hits: Vec<String> = files
        .iter()
        .filter_map(|f| {
            let text = std::fs::read_to_string(f).ok()?;
            let line = text.lines().position(|l| l.contains(&needle))?;
            Some(format!("{}:{}", f.display(), line + 1))
        })
        .collect();
    assert!(hits.is_empty(), "{}", hits.join("\n"));
}

/// The longest a function may be in the code a reader must follow period by period.
const MAX_FUNCTION_LINES: usize = 80;

/// Each function of `text` whose body spans more than `max` lines, by name and line. A
/// function starts at a line whose first word after any `pub`, `pub(..)`, `const` or
/// `unsafe` is `fn`, and ends where its braces close (braces in strings, characters and
/// line comments are skipped).
fn long_functions(text: &str, max: usize) -> Vec<(String, usize, usize)> {
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::new();
    for (start, line) in lines.iter().enumerate() {
        let words: Vec<&str> = line.split_whitespace().collect();
        let at = words
            .iter()
            .position(|w| !(w.starts_with("pub") || *w == "const" || *w == "unsafe"));
        let Some(name) = at
            .filter(|&i| words[i] == "fn")
            .and_then(|i| words.get(i + 1))
        else {
            continue;
        };
        let name: String = name
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        let (mut depth, mut opened) = (0i64, false);
        for (k, l) in lines.iter().enumerate().skip(start) {
            depth += brace_balance(l);
            opened |= depth > 0;
            if l.trim_end().ends_with(';') && !opened {
                break; // a declaration without a body
            }
            if opened && depth == 0 {
                if k - start + 1 > max {
                    out.push((name.clone(), start + 1, k - start + 1));
                }
                break;
            }
        }
    }
    out
}

/// Opening minus closing braces on a line, outside strings, characters and comments.
fn brace_balance(line: &str) -> i64 {
    let (mut balance, mut in_str, mut prev) = (0, false, ' ');
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '"' if prev != '\\' => in_str = !in_str,
            '/' if !in_str && chars.peek() == Some(&'/') => break,
            '\'' if !in_str => {
                // A character literal ('{', '\''); a lifetime has no closing quote nearby.
                let rest: String = chars.clone().take(3).collect();
                if rest.chars().nth(1) == Some('\'') || rest.starts_with("\\") {
                    for _ in 0..rest.find('\'').map_or(0, |i| i + 1).max(2) {
                        chars.next();
                    }
                }
            }
            '{' if !in_str => balance += 1,
            '}' if !in_str => balance -= 1,
            _ => {}
        }
        prev = if prev == '\\' && c == '\\' { ' ' } else { c };
    }
    balance
}

#[test]
fn no_function_over_80_lines_where_the_period_is_decided() {
    let mut long = Vec::new();
    for dir in [
        "crates/control/src",
        "crates/sns/src/solver",
        "crates/twin/src/run",
        "crates/twin/src/scene",
    ] {
        let mut files = Vec::new();
        rust_files(&root().join(dir), &mut files);
        assert!(!files.is_empty(), "{dir}");
        for f in files {
            let text = std::fs::read_to_string(&f).unwrap();
            for (name, line, n) in long_functions(&text, MAX_FUNCTION_LINES) {
                long.push(format!("{}:{line}: fn {name}, {n} lines", f.display()));
            }
        }
    }
    assert!(long.is_empty(), "split these:\n{}", long.join("\n"));
}

/// The length check sees a long function, and not a short one, a declaration or braces in
/// strings and characters.
#[test]
fn the_length_check_finds_a_planted_long_function() {
    let body = "    let x = 1;\n".repeat(85);
    let text = format!(
        "pub(crate) fn short() {{\n    let s = \"}}}}\"; let c = '{{';\n}}\n\
         fn declared();\n\
         pub fn long_one(a: u8) -> u8 {{\n{body}    a\n}}\n"
    );
    let found = long_functions(&text, 80);
    assert_eq!(found.len(), 1, "{found:?}");
    assert_eq!(
        (found[0].0.as_str(), found[0].1, found[0].2),
        ("long_one", 5, 88)
    );
}

#[test]
fn no_lint_is_allowed_for_too_many_arguments() {
    let mut hits = Vec::new();
    for src in source_roots() {
        let mut files = Vec::new();
        rust_files(&src, &mut files);
        for f in files {
            let text = std::fs::read_to_string(&f).unwrap();
            if let Some(i) = text.lines().position(|l| l.contains("too_many_arguments")) {
                hits.push(format!("{}:{}", f.display(), i + 1));
            }
        }
    }
    assert!(hits.is_empty(), "{}", hits.join("\n"));
}
