//! Checks the `{{#include}}` directives before mdBook expands them.
//!
//! The book shows code by including it from the crate's sources, for example
//! `{{#include ../../src/mcmc/chain.rs:accept}}` takes the lines between `// ANCHOR: accept` and
//! `// ANCHOR_END: accept`. mdBook's own `links` preprocessor only logs a file it cannot read
//! and keeps going, and quietly includes nothing for an anchor the file lacks. This check runs
//! first and turns both mistakes (and a line range past the end of the file, or a misspelt
//! directive) into build errors naming the chapter, the line and the directive.

use crate::chapters::check_chapters;
use anyhow::Result;
use mdbook_preprocessor::book::Book;
use mdbook_preprocessor::{Preprocessor, PreprocessorContext};
use regex::Regex;
use std::path::Path;
use std::sync::LazyLock;

/// A directive as mdBook finds it: `{{#kind args}}`, or an escaped `\{{#...}}` (no groups).
static DIRECTIVE: LazyLock<Regex> = LazyLock::new(|| {
    Regex::new(r"\\\{\{\#.*\}\}|\{\{\s*\#([a-zA-Z0-9_]+)\s+([^}]+)\}\}").expect("valid regex")
});
/// An anchor line, `ANCHOR: name` or `ANCHOR_END: name`, as mdBook reads them.
static ANCHOR: LazyLock<Regex> =
    LazyLock::new(|| Regex::new(r"ANCHOR(_END)?:\s*([\w-]+)").expect("valid regex"));

/// The mdBook preprocessor that fails the build on an include it cannot satisfy.
pub struct IncludeCheck;

impl Preprocessor for IncludeCheck {
    fn name(&self) -> &str {
        "include-check"
    }

    fn run(&self, ctx: &PreprocessorContext, mut book: Book) -> Result<Book> {
        check_chapters(
            ctx,
            &mut book,
            "broken includes in the book",
            |text, page| check(text, &page.dir),
        )?;
        Ok(book)
    }
}

/// Every directive of `markdown` that cannot be satisfied, as (1-based line, problem).
///
/// `dir` is the folder of the chapter, which include paths are relative to.
pub fn check(markdown: &str, dir: &Path) -> Vec<(usize, String)> {
    let mut problems = Vec::new();
    for found in DIRECTIVE.captures_iter(markdown) {
        let (Some(kind), Some(args)) = (found.get(1), found.get(2)) else {
            continue; // an escaped directive, shown as text
        };
        let whole = &found[0];
        let line = 1 + markdown[..kind.start()].matches('\n').count();
        let mut report = |problem: String| problems.push((line, format!("`{whole}` {problem}")));
        // `title` takes no file; `playground` takes a whole file; the others take `file:part`.
        let target = args.as_str().split_whitespace().next().unwrap_or("");
        let (file, part) = match kind.as_str() {
            "title" => continue,
            "playground" | "playpen" => (target, None),
            "include" | "rustdoc_include" => match target.split_once(':') {
                Some((file, part)) => (file, Some(part)),
                None => (target, None),
            },
            other => {
                report(format!("is not an mdBook directive (`{other}`)"));
                continue;
            }
        };
        let path = dir.join(file);
        let text = match std::fs::read_to_string(&path) {
            Ok(text) => text,
            Err(e) => {
                report(format!("cannot read {}: {e}", path.display()));
                continue;
            }
        };
        if let Some(problem) = part.and_then(|part| check_part(&text, part)) {
            report(format!("{problem} in {}", path.display()));
        }
    }
    problems
}

/// Checks the part after the file name: a line range `start:end` or an anchor name.
fn check_part(text: &str, part: &str) -> Option<String> {
    let first = part.split(':').next().unwrap_or("");
    if first.is_empty() || first.bytes().all(|b| b.is_ascii_digit()) {
        // A line range: it must start inside the file.
        let start: usize = first.parse().unwrap_or(1);
        let lines = text.lines().count();
        return (start > lines).then(|| format!("starts at line {start}, past the {lines} lines"));
    }
    // An anchor: both of its marker lines must be there, start before end.
    let position = |end: bool| {
        ANCHOR
            .captures_iter(text)
            .find(|c| c.get(1).is_some() == end && &c[2] == first)
            .map(|c| c.get(0).map_or(0, |m| m.start()))
    };
    match (position(false), position(true)) {
        (Some(start), Some(end)) if start < end => None,
        (Some(_), Some(_)) => Some(format!(
            "has `ANCHOR_END: {first}` before `ANCHOR: {first}`"
        )),
        (None, _) => Some(format!("names no anchor: there is no `ANCHOR: {first}`")),
        (Some(_), None) => Some(format!(
            "has `ANCHOR: {first}` but no `ANCHOR_END: {first}`"
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::fs;

    const CODE: &str = "fn a() {}\n// ANCHOR: accept\nfn b() {}\n// ANCHOR_END: accept\n\
                        // ANCHOR: open\n";

    fn folder() -> tempfile::TempDir {
        let dir = tempfile::tempdir().unwrap();
        fs::write(dir.path().join("chain.rs"), CODE).unwrap();
        dir
    }

    #[test]
    fn good_includes_pass() {
        let dir = folder();
        let text = "```rust\n{{#include chain.rs:accept}}\n{{#include chain.rs}}\n\
                    {{#include chain.rs:2:3}}\n{{#rustdoc_include chain.rs:accept}}\n```\n\
                    \\{{#include nothing.rs}} {{#title Hello}}";
        assert_eq!(check(text, dir.path()), Vec::new());
    }

    #[test]
    fn missing_file_is_reported() {
        let dir = folder();
        let problems = check("text\n{{#include ../src/missing.rs:accept}}\n", dir.path());
        assert_eq!(problems.len(), 1, "{problems:?}");
        assert_eq!(problems[0].0, 2);
        assert!(
            problems[0].1.contains("missing.rs:accept}}` cannot read"),
            "{problems:?}"
        );
    }

    #[test]
    fn missing_or_open_anchor_is_reported() {
        let dir = folder();
        let problems = check(
            "{{#include chain.rs:acept}} {{#include chain.rs:open}}",
            dir.path(),
        );
        assert_eq!(problems.len(), 2, "{problems:?}");
        assert!(problems[0].1.contains("no `ANCHOR: acept`"), "{problems:?}");
        assert!(
            problems[1].1.contains("no `ANCHOR_END: open`"),
            "{problems:?}"
        );
    }

    #[test]
    fn range_past_the_end_and_typos_are_reported() {
        let dir = folder();
        let problems = check(
            "{{#include chain.rs:40:50}}\n{{#inclde chain.rs}}",
            dir.path(),
        );
        assert_eq!(problems.len(), 2, "{problems:?}");
        assert!(
            problems[0].1.contains("line 40, past the 5 lines"),
            "{problems:?}"
        );
        assert!(
            problems[1].1.contains("not an mdBook directive"),
            "{problems:?}"
        );
    }
}
