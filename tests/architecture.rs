//! ARCHITECTURE.md's floor table is checked against the crates' real dependencies: a crate uses
//! only crates on its own floor or below (tests included), and every crate has a floor.

use std::collections::BTreeMap;
use std::process::Command;

use seeker_system::workspace;

/// A workspace crate as `cargo metadata` gives it: its name, whether it is an executable of
/// `services/`, and the names of the workspace crates it uses (normal, dev or build).
#[derive(Debug, Clone)]
struct Crate {
    name: String,
    is_service: bool,
    uses: Vec<String>,
}

/// A floor of the table: its number and name.
#[derive(Debug, Clone, PartialEq)]
struct Floor {
    number: usize,
    name: String,
}

fn workspace_crates() -> Vec<Crate> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args([
            "metadata",
            "--format-version",
            "1",
            "--no-deps",
            "--offline",
        ])
        .current_dir(workspace())
        .output()
        .expect("cargo metadata runs");
    assert!(
        out.status.success(),
        "cargo metadata failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let metadata: serde_json::Value =
        serde_json::from_slice(&out.stdout).expect("cargo metadata prints JSON");
    let packages = metadata["packages"].as_array().expect("a list of packages");
    let names: Vec<String> = packages
        .iter()
        .map(|p| p["name"].as_str().expect("a package's name").to_string())
        .collect();
    packages
        .iter()
        .map(|p| {
            let manifest = std::path::Path::new(p["manifest_path"].as_str().expect("a manifest"));
            let parent = manifest.parent().and_then(|d| d.parent());
            Crate {
                name: p["name"].as_str().expect("a name").to_string(),
                is_service: parent.and_then(|d| d.file_name()) == Some("services".as_ref()),
                uses: p["dependencies"]
                    .as_array()
                    .expect("a list of dependencies")
                    .iter()
                    .map(|d| d["name"].as_str().expect("a dependency's name").to_string())
                    .filter(|d| names.contains(d))
                    .collect(),
            }
        })
        .collect()
}

/// Each crate's floor, from the table under "## The floors": a row is
/// `| N. name | `a`, `b`, … | what |`, a crate named by its name less `seeker-`, `services/*`
/// for every executable of `services/`.
fn floors_of(architecture: &str, crates: &[Crate]) -> Result<BTreeMap<String, Floor>, String> {
    let section = architecture
        .split("\n## ")
        .find(|s| s.starts_with("The floors"))
        .ok_or("ARCHITECTURE.md has no section \"## The floors\"")?;
    let mut floors = BTreeMap::new();
    for row in section.lines().filter(|l| l.starts_with("| ")) {
        let cells: Vec<&str> = row.split('|').map(str::trim).collect();
        let Some((number, name)) = cells.get(1).and_then(|c| c.split_once(". ")) else {
            continue;
        };
        let Ok(number) = number.parse::<usize>() else {
            continue;
        };
        let floor = Floor {
            number,
            name: name.to_string(),
        };
        let listed = cells
            .get(2)
            .ok_or_else(|| format!("floor {number} names no crates"))?;
        for token in listed.split(',').map(|t| t.trim().trim_matches('`')) {
            let members: Vec<&Crate> = if token == "services/*" {
                crates.iter().filter(|c| c.is_service).collect()
            } else {
                let name = format!("seeker-{token}");
                let found: Vec<&Crate> = crates.iter().filter(|c| c.name == name).collect();
                if found.is_empty() {
                    return Err(format!(
                        "floor {number} ({}) names `{token}`, but the workspace has no crate {name}",
                        floor.name
                    ));
                }
                found
            };
            for c in members {
                if let Some(before) = floors.insert(c.name.clone(), floor.clone()) {
                    return Err(format!(
                        "{} is on two floors: {} and {}",
                        c.name, before.number, number
                    ));
                }
            }
        }
    }
    let missing: Vec<&str> = crates
        .iter()
        .filter(|c| !floors.contains_key(&c.name))
        .map(|c| c.name.as_str())
        .collect();
    if !missing.is_empty() {
        return Err(format!(
            "on no floor of ARCHITECTURE.md: {}",
            missing.join(", ")
        ));
    }
    Ok(floors)
}

/// Every edge that runs up a floor, named.
fn upward_edges(crates: &[Crate], floors: &BTreeMap<String, Floor>) -> Vec<String> {
    let mut up = Vec::new();
    for c in crates {
        let from = &floors[&c.name];
        for used in &c.uses {
            let to = &floors[used];
            if to.number > from.number {
                up.push(format!(
                    "{} (floor {}, {}) uses {} (floor {}, {})",
                    c.name, from.number, from.name, used, to.number, to.name
                ));
            }
        }
    }
    up
}

#[test]
fn no_crate_uses_a_crate_on_a_floor_above_its_own() {
    let architecture = std::fs::read_to_string(workspace().join("ARCHITECTURE.md"))
        .expect("ARCHITECTURE.md is readable");
    let crates = workspace_crates();
    assert!(crates.len() > 20, "the workspace's crates: {crates:?}");
    let floors = floors_of(&architecture, &crates).unwrap_or_else(|e| panic!("{e}"));
    let up = upward_edges(&crates, &floors);
    assert!(up.is_empty(), "edges up a floor:\n{}", up.join("\n"));
}

/// Spellings of the simulator's period: every one is `FrameRate`'s to give.
const PERIOD_LITERALS: [&str; 11] = [
    "16_667", "16667", "16_666", "16.67", "16.7", "0.0166", "1.0 / 60", "1 / 60", "1e3 / 60",
    "1e6 / 60", "1e9 / 60",
];

/// Whether `line` holds the number `n` on its own (`60`, `60.0`, `"60"`; not `160` or `0.60`).
fn has_number(line: &str, n: &str) -> bool {
    line.match_indices(n).any(|(at, _)| {
        let before = line[..at].chars().next_back();
        let after = line[at + n.len()..].trim_start_matches(".0").chars().next();
        !before.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_' || c == '.')
            && !after.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_' || c == '.')
    })
}

/// The code of `text` (a file named `name`) a rate literal may not be in: comments dropped, and
/// a Rust file's test module (from its `#[cfg(test)]` at the margin).
fn code_lines(name: &str, text: &str) -> Vec<(usize, String)> {
    let comment = if name.ends_with(".py") { "#" } else { "//" };
    text.lines()
        .enumerate()
        .take_while(|(_, l)| !(name.ends_with(".rs") && l.starts_with("#[cfg(test)]")))
        .map(|(i, l)| (i + 1, l.split(comment).next().unwrap_or("").to_string()))
        .collect()
}

/// A frame-rate literal on a line of code: a spelling of the period, or 60 where the line
/// speaks of a rate.
fn rate_literal(code: &str) -> Option<&'static str> {
    if let Some(p) = PERIOD_LITERALS.iter().find(|p| code.contains(**p)) {
        return Some(p);
    }
    let lower = code.to_ascii_lowercase();
    (lower.contains("rate") || lower.contains("hz") || lower.contains("fps"))
        .then_some(())
        .filter(|_| has_number(code, "60"))
        .map(|_| "60 beside a rate")
}

fn sources_under(dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries {
        let path = entry.expect("a directory entry").path();
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if path.is_dir() {
            if !["target", "node_modules", "tests", "benches"].contains(&name) {
                sources_under(&path, out);
            }
        } else if [".rs", ".js", ".html", ".py"]
            .iter()
            .any(|e| name.ends_with(e))
            && name != "tests.rs"
        {
            out.push(path);
        }
    }
}

#[test]
fn the_frame_rate_is_spelled_only_in_its_one_home() {
    let root = workspace();
    let home = root.join("shared/frames/src/rate.rs");
    let mut files = Vec::new();
    for dir in ["shared", "services", "python/src", "python/seeker"] {
        sources_under(&root.join(dir), &mut files);
    }
    assert!(
        files
            .iter()
            .any(|f| f.ends_with("shared/view/page/viewer.js")),
        "the page is checked too"
    );
    let mut found = Vec::new();
    for file in files.iter().filter(|f| **f != home) {
        let text = std::fs::read_to_string(file).expect("a source file");
        let name = file.file_name().unwrap().to_string_lossy();
        for (line, code) in code_lines(&name, &text) {
            if let Some(what) = rate_literal(&code) {
                let at = file.strip_prefix(&root).unwrap().display();
                found.push(format!("{at}:{line}: {what}: {}", code.trim()));
            }
        }
    }
    assert!(
        found.is_empty(),
        "frame-rate literals outside shared/frames/src/rate.rs (take FrameRate, or the run's rate):\n{}",
        found.join("\n")
    );
}

#[test]
fn the_rate_check_finds_the_spellings_it_forbids_and_not_other_sixties() {
    for hit in [
        "pub const DT: f64 = 1.0 / 60.0;",
        "const DROP_AFTER_US: u64 = 16_667;",
        "    rate_hz: 60.0,",
        "#[arg(long, default_value = \"60\")] rate",
        "g.fillText(\"past the 16.7 ms deadline\")",
    ] {
        assert!(rate_literal(hit).is_some(), "{hit}");
    }
    for miss in [
        "tags as f64 / (seconds / 60.0)",
        "rate: 160.0",
        "let rate = 0.60;",
        "#[arg(long, default_value_t = 60.0)] seconds: f64,",
    ] {
        assert!(rate_literal(miss).is_none(), "{miss}");
    }
    let lines = code_lines(
        "x.rs",
        "let a = 1; // 60 Hz\n#[cfg(test)]\nmod tests { const R: f64 = 1.0 / 60.0; }",
    );
    assert_eq!(lines, [(1, "let a = 1; ".to_string())]);
}

fn toy(name: &str, uses: &[&str]) -> Crate {
    Crate {
        name: name.into(),
        is_service: name == "main-one",
        uses: uses.iter().map(|u| u.to_string()).collect(),
    }
}

const TOY_TABLE: &str = "# A\n\n## The floors\n\ntext\n\n| floor | crates | what |\n|---|---|---|\n\
    | 1. bottom | `a`, `b` | x |\n| 2. middle | `c` | y |\n| 3. top | `services/*` | z |\n\n## Next\n";

#[test]
fn the_check_names_an_edge_up_a_floor_and_a_crate_on_no_floor() {
    let crates = vec![
        toy("seeker-a", &[]),
        toy("seeker-b", &["seeker-a"]),
        toy("seeker-c", &["seeker-a", "seeker-b"]),
        toy("main-one", &["seeker-c"]),
    ];
    let floors = floors_of(TOY_TABLE, &crates).expect("every crate has a floor");
    assert_eq!(floors["main-one"].number, 3);
    assert!(upward_edges(&crates, &floors).is_empty());

    let mut wrong = crates.clone();
    wrong[0].uses.push("seeker-c".into());
    assert_eq!(
        upward_edges(&wrong, &floors),
        ["seeker-a (floor 1, bottom) uses seeker-c (floor 2, middle)"]
    );

    let mut extra = crates.clone();
    extra.push(toy("seeker-d", &[]));
    assert_eq!(
        floors_of(TOY_TABLE, &extra).unwrap_err(),
        "on no floor of ARCHITECTURE.md: seeker-d"
    );
    let renamed = TOY_TABLE.replace("`c`", "`see`");
    assert!(
        floors_of(&renamed, &crates)
            .unwrap_err()
            .contains("names `see`, but the workspace has no crate seeker-see")
    );
    let twice = TOY_TABLE.replace("`c`", "`c`, `a`");
    assert!(
        floors_of(&twice, &crates)
            .unwrap_err()
            .contains("seeker-a is on two floors")
    );
}

/// A library crate's top-level modules and which others each one's code names (`crate::m`, or
/// an item the crate root re-exports from `m`), its test modules left out. `files` are
/// (path inside `src/`, text).
fn module_uses(files: &[(String, String)]) -> BTreeMap<String, Vec<String>> {
    let module_of = |path: &str| -> Option<String> {
        let top = path.split('/').next()?.trim_end_matches(".rs");
        (top != "lib" && top != "main").then(|| top.to_string())
    };
    let modules: Vec<String> = files.iter().filter_map(|(p, _)| module_of(p)).collect();
    // `pub use m::{a, b};` at the root: `crate::a` is m's.
    let mut exported = BTreeMap::new();
    if let Some((_, root)) = files.iter().find(|(p, _)| p == "lib.rs") {
        let flat = root.replace('\n', " ");
        for statement in flat.split(';') {
            let Some(rest) = statement.trim().split("use ").nth(1) else {
                continue;
            };
            let Some((m, items)) = rest.split_once("::") else {
                continue;
            };
            if modules.iter().any(|x| x == m) {
                for item in items
                    .trim_matches(|c| c == '{' || c == '}' || c == ' ')
                    .split(',')
                {
                    // A list's trailing comma leaves an empty item: no name.
                    if !item.trim().is_empty() {
                        exported.insert(item.trim().to_string(), m.to_string());
                    }
                }
            }
        }
    }
    let mut uses: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for (path, text) in files {
        let Some(me) = module_of(path) else { continue };
        let named = uses.entry(me.clone()).or_default();
        for (_, line) in code_lines(path, text) {
            for piece in line.split("crate::").skip(1) {
                let first: String = piece
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect();
                let target = if modules.contains(&first) {
                    Some(first)
                } else {
                    exported.get(&first).cloned()
                };
                if let Some(t) = target.filter(|t| *t != me && !named.contains(t)) {
                    named.push(t);
                }
            }
        }
    }
    uses
}

/// The circles among a crate's modules: each strongly connected set of two or more, sorted.
fn circles(uses: &BTreeMap<String, Vec<String>>) -> Vec<Vec<String>> {
    let reaches = |from: &str, to: &str| {
        let (mut seen, mut todo) = (vec![from.to_string()], vec![from.to_string()]);
        while let Some(m) = todo.pop() {
            for next in uses.get(&m).into_iter().flatten() {
                if next == to {
                    return true;
                }
                if !seen.contains(next) {
                    seen.push(next.clone());
                    todo.push(next.clone());
                }
            }
        }
        false
    };
    let mut found: Vec<Vec<String>> = Vec::new();
    for m in uses.keys() {
        let mut circle: Vec<String> = uses
            .keys()
            .filter(|o| *o == m || (reaches(m, o) && reaches(o, m)))
            .cloned()
            .collect();
        circle.sort();
        if circle.len() > 1 && !found.contains(&circle) {
            found.push(circle);
        }
    }
    found
}

fn crate_sources(src: &std::path::Path) -> Vec<(String, String)> {
    let mut paths = Vec::new();
    sources_under(src, &mut paths);
    paths
        .into_iter()
        .filter(|p| p.extension().is_some_and(|e| e == "rs"))
        .map(|p| {
            let inside = p
                .strip_prefix(src)
                .expect("under src")
                .to_string_lossy()
                .into_owned();
            let text = std::fs::read_to_string(&p).expect("a readable source");
            (inside, text)
        })
        .collect()
}

/// ARCHITECTURE's "Circles left" table: `| crate dir | modules, ↔ between |` rows.
fn circles_left(architecture: &str) -> Vec<String> {
    let section = architecture
        .split("## Circles left")
        .nth(1)
        .expect("ARCHITECTURE.md has a \"Circles left\" section");
    section
        .lines()
        .take_while(|l| !l.starts_with("## "))
        .filter(|l| l.starts_with("| `"))
        .map(|l| {
            let cells: Vec<&str> = l.split('|').map(|c| c.trim().trim_matches('`')).collect();
            format!("{}: {}", cells[1], cells[2].replace('`', ""))
        })
        .collect()
}

#[test]
fn no_crate_has_a_circle_among_its_modules_but_those_architecture_lists() {
    let mut found = Vec::new();
    for dir in ["shared", "services"] {
        for entry in std::fs::read_dir(workspace().join(dir)).expect("the workspace's crates") {
            let krate = entry.expect("a crate directory").path();
            let name = format!("{dir}/{}", krate.file_name().unwrap().to_string_lossy());
            for circle in circles(&module_uses(&crate_sources(&krate.join("src")))) {
                found.push(format!("{name}: {}", circle.join(" ↔ ")));
            }
        }
    }
    found.sort();
    let architecture = std::fs::read_to_string(workspace().join("ARCHITECTURE.md")).unwrap();
    let mut listed = circles_left(&architecture);
    listed.sort();
    let new: Vec<_> = found.iter().filter(|c| !listed.contains(c)).collect();
    let gone: Vec<_> = listed.iter().filter(|c| !found.contains(c)).collect();
    assert!(
        new.is_empty() && gone.is_empty(),
        "modules that use each other, not in ARCHITECTURE's \"Circles left\": {new:#?}\n\
         listed there and gone (take them out of the table): {gone:#?}"
    );
}

#[test]
fn the_circle_check_finds_a_circle_through_a_re_export_and_not_a_one_way_use() {
    let file = |p: &str, t: &str| (p.to_string(), t.to_string());
    let files = [
        file(
            "lib.rs",
            "mod a;\nmod b;\nmod c;\npub use c::{Helper, other};\n",
        ),
        file("a.rs", "use crate::b::thing;\n"),
        file("b/mod.rs", "fn f() { crate::Helper::new(); }\n"),
        file(
            "b/inner.rs",
            "use crate::a;\n#[cfg(test)]\nmod tests { use crate::c; }\n",
        ),
        file("c.rs", "// crate::a in a comment\n"),
    ];
    let uses = module_uses(&files);
    assert_eq!(uses["b"], ["c", "a"], "{uses:?}");
    assert!(uses["c"].is_empty(), "comments are not code: {uses:?}");
    assert_eq!(circles(&uses), [vec!["a".to_string(), "b".to_string()]]);
}
