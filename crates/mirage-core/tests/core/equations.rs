//! The equation table in the crate docs stays true: every file it names exists and carries
//! the equation's tag.
#![allow(clippy::unwrap_used)]

use std::path::Path;

#[test]
fn every_file_in_the_equation_table_carries_its_tag() {
    let crates = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let lib = std::fs::read_to_string(crates.join("mirage-core/src/lib.rs")).unwrap();
    let rows: Vec<&str> = lib
        .lines()
        .filter(|l| l.starts_with("//! | §") || l.starts_with("//! | Eq."))
        .collect();
    assert_eq!(rows.len(), 4, "the table lists §4.2 and Eqs. 4.1–4.3");
    for row in rows {
        let cells: Vec<&str> = row.trim_start_matches("//! ").split('|').collect();
        let tag = cells[1].trim();
        let files: Vec<&str> = cells[3]
            .split(['`', ';'])
            .map(str::trim)
            .filter(|f| f.starts_with("mirage-"))
            .collect();
        assert!(!files.is_empty(), "{tag}: no file");
        for file in files {
            let text = std::fs::read_to_string(crates.join(file))
                .unwrap_or_else(|e| panic!("{tag}: {file}: {e}"));
            assert!(text.contains(tag), "{file} does not mention {tag}");
        }
    }
}
