//! The documentation checked against the code, so that it cannot drift: every table and key
//! `docs/scene-file.md` lists is one the parser takes and the other way round (the parser's
//! own "expected one of" lists are the truth), every complete scene in the Markdown parses,
//! the README stays a short guide with the two commands, and no Markdown file narrates the
//! project's own history.

use super::Scene;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The tables of `docs/scene-file.md` (headings "### `[name]`" or "### `[[name]]`") with the
/// keys in the first column of the table under each.
fn documented() -> BTreeMap<String, BTreeSet<String>> {
    let doc = read(&root().join("docs/scene-file.md"));
    let mut tables: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let mut current: Option<String> = None;
    for line in doc.lines() {
        if let Some(h) = line.strip_prefix("### ") {
            current = h
                .trim()
                .strip_prefix('`')
                .and_then(|h| h.strip_suffix('`'))
                .filter(|h| h.starts_with('['))
                .map(|h| h.trim_matches(['[', ']']).to_string());
            if let Some(t) = &current {
                tables.entry(t.clone()).or_default();
            }
        } else if let (Some(t), Some(row)) = (&current, line.strip_prefix("| `"))
            && let Some((key, _)) = row.split_once('`')
        {
            tables.entry(t.clone()).or_default().insert(key.to_string());
        }
    }
    tables
}

/// The keys the parser takes in `table` ("" for the top level), read from the error it gives
/// for a key it does not know.
fn parsed_keys(table: &str, array: bool) -> BTreeSet<String> {
    let text = match (table, array) {
        ("", _) => "zz_not_a_key = 1\n".to_string(),
        (t, true) => format!("[[{t}]]\nzz_not_a_key = 1\n"),
        (t, false) => format!("[{t}]\nzz_not_a_key = 1\n"),
    };
    let probe = |text: &str| match Scene::parse(text, "probe.toml", Path::new(".")) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("an unknown key in `{table}` parsed"),
    };
    let mut message = probe(&text);
    // A table inside an array of tables (`[[pairs.keys]]`) needs its parent's entry first.
    if let Some((parent, _)) = table.split_once('.')
        && message.contains("expected a sequence")
    {
        message = probe(&format!("[[{parent}]]\n{text}"));
    }
    let expected = message
        .split_once("expected")
        .unwrap_or_else(|| panic!("`{table}`: no list of keys in `{message}`"))
        .1;
    expected
        .split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect()
}

#[test]
fn the_scene_file_reference_lists_exactly_the_keys_the_parser_takes() {
    let documented = documented();
    let doc = read(&root().join("docs/scene-file.md"));
    let is_array = |t: &str| doc.contains(&format!("### `[[{t}]]`"));
    let top: BTreeSet<String> = documented
        .keys()
        .filter(|t| !t.contains('.'))
        .cloned()
        .collect();
    assert_eq!(top, parsed_keys("", false), "the top-level tables");
    for (table, keys) in &documented {
        // A table's keys are its rows and the tables documented inside it.
        let inner: BTreeSet<String> = documented
            .keys()
            .filter_map(|t| t.strip_prefix(&format!("{table}.")))
            .filter(|t| !t.contains('.'))
            .map(str::to_string)
            .collect();
        let listed: BTreeSet<String> = keys.union(&inner).cloned().collect();
        assert_eq!(
            listed,
            parsed_keys(table, is_array(table)),
            "docs/scene-file.md, table `{table}`"
        );
    }
}

/// The Markdown files of the repository (not the fuzz corpus or build output).
fn markdown() -> Vec<PathBuf> {
    let mut files = vec![root().join("README.md"), root().join("ARCHITECTURE.md")];
    let mut dirs = vec![root().join("docs"), root().join("crates")];
    while let Some(dir) = dirs.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() && !p.ends_with("target") {
                dirs.push(p);
            } else if p.extension().is_some_and(|x| x == "md") {
                files.push(p);
            }
        }
    }
    files.retain(|p| p.is_file());
    files
}

#[test]
fn every_complete_scene_in_the_documentation_parses() {
    let mut scenes = 0;
    for file in markdown() {
        let text = read(&file);
        for block in text.split("```toml").skip(1) {
            let block = block.split("```").next().unwrap_or_default();
            if !block.contains("[camera]") {
                continue;
            }
            scenes += 1;
            if let Err(e) =
                Scene::parse(block, &file.display().to_string(), &root().join("examples"))
            {
                panic!("a scene in {} does not parse: {e}", file.display());
            }
        }
    }
    assert!(scenes >= 1, "the documentation shows a whole scene");
}

#[test]
fn the_readme_is_a_guide_of_at_most_300_lines_with_the_two_commands() {
    let readme = read(&root().join("README.md"));
    assert!(
        readme.lines().count() <= 300,
        "README.md: {} lines",
        readme.lines().count()
    );
    // The commands `.ci/run` and a new user rely on.
    for command in ["cargo run --release -- demo", "bash scripts/test.sh"] {
        assert!(readme.contains(command), "README.md lacks `{command}`");
    }
    let ci = read(&root().join(".ci/run"));
    assert!(
        ci.contains("bash scripts/test.sh"),
        ".ci/run does not run the README's test command"
    );
}

#[test]
fn no_markdown_file_narrates_the_projects_history() {
    // Phrases that tell what happened to the project rather than what it is.
    const HISTORY: &[&str] = &[
        "this round",
        "last round",
        "earlier round",
        "next round",
        "this wave",
        "this session",
        "this issue",
        "issue #",
        "was tried",
        "we tried",
        "previously",
        "used to be",
        "earlier version",
        "up from",
        "down from",
        "before this change",
        "after this change",
        "no longer",
        "new in",
        "has landed",
        "now lands",
    ];
    for file in markdown() {
        let text = read(&file).to_lowercase();
        for (n, line) in text.lines().enumerate() {
            for phrase in HISTORY {
                assert!(
                    !line.contains(phrase),
                    "{}:{}: narrates history (`{phrase}`): {line}",
                    file.display(),
                    n + 1
                );
            }
        }
    }
}
