//! Checks that every relative link and image of the book points to a file that exists.
//!
//! mdBook renders `[next](ch02.md)` and `![plot](figures/ch01/plot.svg)` whatever they point
//! to, so a renamed figure or chapter would only show up as a broken page. This check runs as
//! the last preprocessor, on the text mdBook is about to render, and fails the build on a
//! target that is missing, lies outside the `pages/` folder (it would not be copied into the
//! book), or is a Markdown file that `SUMMARY.md` does not list (no page is built for it).
//! Links with a scheme (`https:`, `mailto:`) and links within a page (`#section`) are skipped.

use crate::chapters::check_chapters;
use anyhow::Result;
use mdbook_markdown::pulldown_cmark::{Event, Tag};
use mdbook_markdown::{MarkdownOptions, new_cmark_parser};
use mdbook_preprocessor::book::Book;
use mdbook_preprocessor::{Preprocessor, PreprocessorContext};
use regex::Regex;
use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::sync::LazyLock;

/// A link or image target written in raw HTML: `href="..."` or `src="..."`.
static HTML_TARGET: LazyLock<Regex> =
    LazyLock::new(|| Regex::new(r#"\b(?:href|src)\s*=\s*"([^"]*)""#).expect("valid regex"));

/// The mdBook preprocessor that fails the build on a broken relative link or image.
pub struct LinkCheck;

impl Preprocessor for LinkCheck {
    fn name(&self) -> &str {
        "link-check"
    }

    fn run(&self, ctx: &PreprocessorContext, mut book: Book) -> Result<Book> {
        let src = ctx.root.join(&ctx.config.book.src);
        let pages = Pages::new(&src, &book)?;
        check_chapters(ctx, &mut book, "broken links in the book", |text, page| {
            pages.check(text, page.path)
        })?;
        Ok(book)
    }
}

/// The book's source folder and the chapters that `SUMMARY.md` lists.
pub struct Pages {
    /// The source folder (`pages/`), canonical.
    src: PathBuf,
    /// Chapter files relative to `src`.
    chapters: HashSet<PathBuf>,
}

impl Pages {
    /// Collects the chapters of `book`, whose sources are in `src`.
    pub fn new(src: &Path, book: &Book) -> Result<Pages> {
        let src = src
            .canonicalize()
            .map_err(|e| anyhow::anyhow!("cannot open the book's folder {}: {e}", src.display()))?;
        let chapters = book
            .chapters()
            .filter_map(|chapter| chapter.source_path.clone())
            .collect();
        Ok(Pages { src, chapters })
    }

    /// Every broken target in the Markdown of `chapter` (relative to `src`), as (line, problem).
    pub fn check(&self, markdown: &str, chapter: &Path) -> Vec<(usize, String)> {
        let dir = self
            .src
            .join(chapter)
            .parent()
            .unwrap_or(&self.src)
            .to_path_buf();
        let line_of = |at: usize| 1 + markdown[..at].matches('\n').count();
        let mut problems = Vec::new();
        for (event, range) in
            new_cmark_parser(markdown, &MarkdownOptions::default()).into_offset_iter()
        {
            let targets: Vec<String> = match event {
                Event::Start(Tag::Link { dest_url, .. } | Tag::Image { dest_url, .. }) => {
                    vec![dest_url.to_string()]
                }
                Event::Html(html) | Event::InlineHtml(html) => HTML_TARGET
                    .captures_iter(&html)
                    .map(|c| c[1].to_string())
                    .collect(),
                _ => continue,
            };
            for target in targets {
                if let Some(problem) = self.check_target(&target, &dir) {
                    problems.push((line_of(range.start), format!("`{target}` {problem}")));
                }
            }
        }
        problems
    }

    /// What is wrong with one target, seen from the chapter folder `dir`, if anything.
    fn check_target(&self, target: &str, dir: &Path) -> Option<String> {
        let path = target.split(['#', '?']).next().unwrap_or("");
        if path.is_empty() || has_scheme(target) || target.starts_with("//") {
            return None; // within the page, or on another site
        }
        let path = percent_decode(path);
        let file = match path.strip_prefix('/') {
            Some(from_root) => self.src.join(from_root),
            None => dir.join(&path),
        };
        let Ok(file) = file.canonicalize() else {
            return Some(format!("points to a missing file ({})", file.display()));
        };
        let Ok(inside) = file.strip_prefix(&self.src) else {
            return Some(format!(
                "points outside {} ({}), which is not copied into the book",
                self.src.display(),
                file.display()
            ));
        };
        if file.extension().is_some_and(|e| e == "md") && !self.chapters.contains(inside) {
            return Some("is a page that SUMMARY.md does not list, so it is not built".into());
        }
        None
    }
}

/// Whether a URL starts with a scheme such as `https:` or `mailto:`.
fn has_scheme(url: &str) -> bool {
    match url.split_once(':') {
        Some((scheme, _)) => {
            scheme.starts_with(|c: char| c.is_ascii_alphabetic())
                && scheme
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || matches!(c, '+' | '-' | '.'))
        }
        None => false,
    }
}

/// Undoes URL escapes such as `%20`, so `my%20plot.svg` names the file `my plot.svg`.
fn percent_decode(path: &str) -> String {
    let bytes = path.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = path
            .get(i + 1..i + 3)
            .and_then(|h| u8::from_str_radix(h, 16).ok());
        match (bytes[i], hex) {
            (b'%', Some(byte)) => {
                out.push(byte);
                i += 3;
            }
            (byte, _) => {
                out.push(byte);
                i += 1;
            }
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::fs;

    /// A `pages/` folder with two chapters (one unlisted) and a figure, and a file beside it.
    fn pages() -> (tempfile::TempDir, Pages) {
        let root = tempfile::tempdir().unwrap();
        let src = root.path().join("pages");
        fs::create_dir_all(src.join("figures/ch01")).unwrap();
        for file in ["ch01.md", "ch02.md", "draft.md", "figures/ch01/my plot.svg"] {
            fs::write(src.join(file), "x").unwrap();
        }
        fs::write(root.path().join("outside.rs"), "x").unwrap();
        let pages = Pages {
            src: src.canonicalize().unwrap(),
            chapters: ["ch01.md", "ch02.md"].iter().map(PathBuf::from).collect(),
        };
        (root, pages)
    }

    #[test]
    fn good_links_pass() {
        let (_root, pages) = pages();
        let text = "[next](ch02.md#start) ![plot](figures/ch01/my%20plot.svg) [top](#top)\n\
                    [web](https://example.org/x.md) [mail](mailto:a@b.c) [root](/ch01.md)\n\
                    <img src=\"figures/ch01/my plot.svg\">\n\n[ref]: ch01.md\n\nsee [ref]\n";
        assert_eq!(pages.check(text, Path::new("ch01.md")), Vec::new());
    }

    #[test]
    fn broken_links_and_images_are_reported() {
        let (_root, pages) = pages();
        let text = "Intro\n[next](ch03.md) and ![plot](figures/ch01/gone.svg)\n\
                    <img src=\"figures/none.png\">\n[code](../outside.rs) [draft](draft.md)\n\
                    `[in code](nowhere.md)`\n";
        let problems = pages.check(text, Path::new("ch01.md"));
        let summary: Vec<(usize, &str)> = problems
            .iter()
            .map(|(line, p)| (*line, p.split(' ').next().unwrap()))
            .collect();
        assert_eq!(
            summary,
            [
                (2, "`ch03.md`"),
                (2, "`figures/ch01/gone.svg`"),
                (3, "`figures/none.png`"),
                (4, "`../outside.rs`"),
                (4, "`draft.md`"),
            ],
            "{problems:?}"
        );
        assert!(problems[0].1.contains("missing file"), "{problems:?}");
        assert!(
            problems[3].1.contains("not copied into the book"),
            "{problems:?}"
        );
        assert!(
            problems[4].1.contains("SUMMARY.md does not list"),
            "{problems:?}"
        );
    }

    #[test]
    fn links_are_relative_to_the_chapter_folder() {
        let (_root, pages) = pages();
        let ok = pages.check(
            "![p](ch01/my%20plot.svg) [up](../ch01.md)",
            Path::new("figures/x.md"),
        );
        assert_eq!(ok, Vec::new());
        let bad = pages.check("[same](ch01.md)", Path::new("figures/x.md"));
        assert_eq!(bad.len(), 1, "{bad:?}");
    }
}
