//! The keys of `summary.json` are declared once, as the fields of the chapters'
//! `#[derive(Serialize)]` structs in `src/app/experiments/`, each with its doc comment; the
//! book's list of keys (the introduction's *What the binaries write*) is checked against
//! them: a key the book names that no struct has, or a field without its documentation,
//! fails here.

use std::collections::BTreeSet;
use std::path::Path;

/// A field of a summary struct: its file, struct and name, and whether a `///` comment
/// documents it.
struct Field {
    file: String,
    owner: String,
    name: String,
    documented: bool,
}

/// The fields of every `#[derive(..Serialize..)]` struct with named fields in `text`.
fn serialized_fields(file: &str, text: &str) -> Vec<Field> {
    let lines: Vec<&str> = text.lines().collect();
    let mut fields = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        let line = lines[i].trim();
        i += 1;
        if !(line.starts_with("#[derive(") && line.contains("Serialize")) {
            continue;
        }
        // The item the derive is on, after any further attributes
        while i < lines.len() && lines[i].trim().starts_with("#[") {
            i += 1;
        }
        let Some(item) = lines.get(i).map(|l| l.trim()) else {
            break;
        };
        let head = item
            .trim_start_matches("pub ")
            .trim_start_matches("pub(crate) ");
        let Some(rest) = head.strip_prefix("struct ") else {
            continue;
        };
        if !item.ends_with('{') {
            continue;
        }
        let owner: String = rest
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        i += 1;
        let mut documented = false;
        while i < lines.len() && lines[i].trim() != "}" {
            let l = lines[i].trim();
            i += 1;
            if l.starts_with("///") {
                documented = true;
                continue;
            }
            if l.starts_with("#[") || l.starts_with("//") || l.is_empty() {
                continue;
            }
            let l = l
                .trim_start_matches("pub(super) ")
                .trim_start_matches("pub(crate) ")
                .trim_start_matches("pub ");
            if let Some((name, _)) = l.split_once(':')
                && !name.is_empty()
                && name
                    .chars()
                    .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
            {
                fields.push(Field {
                    file: file.into(),
                    owner: owner.clone(),
                    name: name.into(),
                    documented,
                });
            }
            documented = false;
        }
    }
    fields
}

/// Every summary field of the chapters' experiments.
fn summary_fields() -> Vec<Field> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/app/experiments");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "rs"))
        .collect();
    files.sort();
    files
        .iter()
        .flat_map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            serialized_fields(&name, &std::fs::read_to_string(p).unwrap())
        })
        .collect()
}

/// The keys the book's list of `summary.json` keys names (the words in backticks of its
/// bullet in the introduction).
fn book_keys() -> Vec<String> {
    let page = Path::new(env!("CARGO_MANIFEST_DIR")).join("book/pages/intro.md");
    let text = std::fs::read_to_string(page).unwrap();
    let start = text
        .find("- `summary.json`:")
        .expect("the introduction lists the keys of summary.json");
    let bullet = &text[start + 2..];
    let end = bullet.find("\n- ").unwrap_or(bullet.len());
    bullet[..end]
        .split('`')
        .skip(1)
        .step_by(2)
        .filter(|w| {
            !w.is_empty()
                && w.chars()
                    .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
        })
        .map(String::from)
        .collect()
}

#[test]
fn the_parser_finds_the_summary_structs() {
    let fields = summary_fields();
    // One struct of each chapter, by a field it must have
    for (file, name) in [
        ("ch01.rs", "chapter"),
        ("ch02.rs", "strategies"),
        ("ch03.rs", "estimators"),
        ("ch04.rs", "estimators"),
        ("ch05_summary.rs", "integrator"),
        ("ch05_summary.rs", "runs"),
    ] {
        assert!(
            fields.iter().any(|f| f.file == file && f.name == name),
            "no field {name} in {file}"
        );
    }
    // ... and would notice an undocumented field
    let text = "#[derive(Serialize)]\nstruct S {\n    /// Said.\n    a: u64,\n    b: f64,\n}\n";
    let f = serialized_fields("t.rs", text);
    assert_eq!(f.len(), 2);
    assert!(f[0].documented && !f[1].documented);
}

#[test]
fn every_key_the_book_lists_is_a_summary_field() {
    let fields: BTreeSet<String> = summary_fields().into_iter().map(|f| f.name).collect();
    let keys = book_keys();
    assert!(keys.len() >= 20, "only {} keys found: {keys:?}", keys.len());
    let missing: Vec<&String> = keys.iter().filter(|k| !fields.contains(*k)).collect();
    assert!(
        missing.is_empty(),
        "the book lists keys no summary has: {missing:?}"
    );
}

#[test]
fn every_summary_field_is_documented() {
    let undocumented: Vec<String> = summary_fields()
        .iter()
        .filter(|f| !f.documented)
        .map(|f| format!("{}: {}.{}", f.file, f.owner, f.name))
        .collect();
    assert!(
        undocumented.is_empty(),
        "summary fields without a doc comment: {undocumented:?}"
    );
}
