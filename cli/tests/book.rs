//! The user guide is an mdBook (`docs/book.toml`, `docs/SUMMARY.md`): it
//! builds with mdbook's own library, every page of `docs/guide/` is in it,
//! and no link of the README or of a page points at a missing file, a
//! missing heading, or (from the book) outside it.

use std::collections::BTreeSet;
use std::path::{Component, Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

/// `text` without fenced blocks and inline code spans (links there are code).
fn prose(text: &str) -> String {
    let mut out = String::new();
    let mut fenced = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if !fenced {
            out.extend(line.split('`').step_by(2).flat_map(|s| [s, " "]));
            out.push('\n');
        }
    }
    out
}

/// The targets of the inline links `[text](target)` of a page.
fn links(text: &str) -> Vec<String> {
    let prose = prose(text);
    let mut out = Vec::new();
    let mut rest = prose.as_str();
    while let Some(i) = rest.find("](") {
        rest = &rest[i + 2..];
        if let Some(end) = rest.find(')') {
            out.push(rest[..end].trim().to_string());
            rest = &rest[end..];
        }
    }
    out
}

/// The ids of a page's headings, as mdBook and GitHub make them: lower
/// case, spaces to `-`, only letters, digits, `-` and `_` kept.
fn heading_ids(text: &str) -> BTreeSet<String> {
    prose(text)
        .lines()
        .filter_map(|l| l.strip_prefix('#'))
        .map(|h| {
            h.trim_start_matches('#')
                .trim()
                .to_lowercase()
                .chars()
                .filter_map(|c| match c {
                    ' ' => Some('-'),
                    c if c.is_alphanumeric() || c == '-' || c == '_' => Some(c),
                    _ => None,
                })
                .collect()
        })
        .collect()
}

/// `path` with `.` and `..` resolved lexically.
fn normal(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::ParentDir => {
                out.pop();
            }
            Component::CurDir => {}
            c => out.push(c),
        }
    }
    out
}

/// What is wrong with the links of `page`; `inside`: the directory its links
/// must stay in.
fn broken_links(page: &Path, inside: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(page).unwrap();
    let mut wrong = Vec::new();
    for target in links(&text) {
        if target.contains("://") || target.starts_with("mailto:") || target.is_empty() {
            continue;
        }
        let (file, anchor) = target.split_once('#').unwrap_or((&target, ""));
        let path = if file.is_empty() { page.to_path_buf() } else { normal(&page.parent().unwrap().join(file)) };
        let shown = format!("{}: ({target})", page.display());
        if !path.exists() {
            wrong.push(format!("{shown}: no such file"));
        } else if !path.starts_with(inside) {
            wrong.push(format!("{shown}: outside {}", inside.display()));
        } else if !anchor.is_empty() && !heading_ids(&std::fs::read_to_string(&path).unwrap()).contains(anchor) {
            wrong.push(format!("{shown}: no heading #{anchor} there"));
        }
    }
    wrong
}

#[test]
fn the_guide_builds_as_an_mdbook_and_no_link_is_broken() {
    let repo = repo();
    let docs = repo.join("docs");
    let mut book = mdbook_driver::MDBook::load(&docs).expect("docs/book.toml and docs/SUMMARY.md load");
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("book");
    let _ = std::fs::remove_dir_all(&out);
    book.config.build.build_dir = out.clone();
    book.build().expect("the book builds");

    // Every chapter rendered, and every page of docs/guide is a chapter.
    let summary = std::fs::read_to_string(docs.join("SUMMARY.md")).unwrap();
    let chapters: BTreeSet<String> = links(&summary).into_iter().filter(|l| !l.is_empty()).collect();
    for c in &chapters {
        let html = out.join(c).with_extension("html");
        assert!(html.is_file(), "{c}: no {} built", html.display());
    }
    for e in std::fs::read_dir(docs.join("guide")).unwrap() {
        let name = format!("guide/{}", e.unwrap().file_name().to_string_lossy());
        assert!(chapters.contains(&name), "docs/{name} is not in docs/SUMMARY.md");
    }

    let mut wrong = broken_links(&repo.join("README.md"), &repo);
    for c in &chapters {
        wrong.extend(broken_links(&docs.join(c), &docs));
    }
    assert!(wrong.is_empty(), "broken links:\n{}", wrong.join("\n"));
}

#[test]
fn the_link_check_finds_a_missing_file_heading_and_a_link_out_of_the_book() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("book-links");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("book")).unwrap();
    std::fs::write(dir.join("outside.md"), "# Out\n").unwrap();
    std::fs::write(dir.join("book/other.md"), "# Its own heading: the one\n").unwrap();
    let page = dir.join("book/page.md");
    std::fs::write(
        &page,
        "# Page\n[a](other.md#its-own-heading-the-one) [b](other.md#nothing) [c](missing.md) [d](../outside.md) \
         [e](#page) [f](https://example.org) `[g](in-code.md)`\n```\n[h](fenced.md)\n```\n",
    )
    .unwrap();
    let wrong = broken_links(&page, &dir.join("book"));
    let expected = ["(other.md#nothing): no heading", "(missing.md): no such file", "(../outside.md): outside"];
    assert_eq!(wrong.len(), expected.len(), "{wrong:?}");
    for (w, e) in wrong.iter().zip(expected) {
        assert!(w.contains(e), "{w} should say {e}");
    }
}

/// The names cosim's own `cosim schema` gives a tagged kind of the scenario
/// (`ControllerSpec`'s `kind`, …) or a named enum (`ModelName`).
fn schema_names(schema: &serde_json::Value, definition: &str) -> Vec<String> {
    schema["definitions"][definition]["oneOf"]
        .as_array()
        .unwrap_or_else(|| panic!("{definition} is not a oneOf in the schema"))
        .iter()
        .map(|v| v["const"].as_str().or(v["properties"]["kind"]["const"].as_str()).expect("a named variant").to_string())
        .collect()
}

/// The possible values clap lists for a `cosim init` flag.
fn init_values(flag: &str) -> Vec<String> {
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_cosim")).args(["init", flag, "not-a-value"]).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    let list = err.split_once("[possible values: ").and_then(|(_, r)| r.split_once(']')).expect("clap lists the values").0;
    list.split(", ").map(str::to_string).collect()
}

/// The words of `page` between `after` and the first `until` that follows,
/// split at `sep`, each trimmed of backticks and spaces.
fn listed(page: &str, after: &str, until: &str, sep: &str) -> Vec<String> {
    let start = page.find(after).unwrap_or_else(|| panic!("the page has no {after:?}")) + after.len();
    let end = page[start..].find(until).expect("the list ends") + start;
    page[start..end].split(sep).map(|w| w.trim().trim_matches('`').trim().to_string()).filter(|w| !w.is_empty()).collect()
}

/// The robots, laws and observers the scenario page lists are the code's:
/// the schema's models and kinds, `cosim init`'s robots and laws, and the
/// model-based and model-free laws together every law.
#[test]
fn the_scenario_pages_lists_are_the_codes() {
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_cosim")).arg("schema").output().unwrap();
    let schema: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let page = std::fs::read_to_string(repo().join("docs/guide/scenarios.md")).unwrap().split_whitespace().collect::<Vec<_>>().join(" ");

    assert_eq!(listed(&page, "`[robot]` (model = ", ";", "|"), schema_names(&schema, "ModelName"));
    assert_eq!(listed(&page, "`[observer]` (", ";", "|"), schema_names(&schema, "ObserverSpec"));
    let laws = schema_names(&schema, "ControllerSpec");
    let mut built_in = listed(&page, "(`kind` and gains: ", ";", ",");
    built_in.extend(["fmu".into(), "external".into()]);
    assert_eq!(built_in, laws);
    // `cosim init` writes every law but an FMU's, which needs its file.
    assert_eq!(init_values("--controller"), laws.iter().filter(|k| *k != "fmu").cloned().collect::<Vec<_>>());

    let robots = listed(&page, "Robots: ", " (a one-link", ",");
    let urdf = listed(&page, "and the URDF robots ", " of `robots/`", ",");
    assert_eq!([robots, urdf].concat(), init_values("--robot"));

    let names = |s: &str| -> Vec<String> {
        s.replace(" and ", ", ").split(", ").map(|w| w.split_whitespace().next().unwrap_or("").to_string()).collect()
    };
    let model_based = names(&listed(&page, "but only these use it: ", " (`M`", "\u{0}").concat());
    let model_free = names(&listed(&page, "G`). ", " are model-free", "\u{0}").concat());
    let mut both: Vec<String> = [model_based.clone(), model_free.clone()].concat();
    both.sort();
    // An external or FMU law is cosim's only as a process or a file.
    let mut expected: Vec<String> = laws.iter().filter(|l| *l != "external" && *l != "fmu").cloned().collect();
    expected.sort();
    assert_eq!(both, expected, "model-based {model_based:?} and model-free {model_free:?} are not every law once");
}
