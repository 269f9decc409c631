//! Builds the book: `cargo run -p book` writes `book/html/index.html`.
//!
//! The book is an mdBook whose pages are in `book/pages/`. This program runs mdBook as a
//! library, so a fresh machine needs nothing but cargo, and adds to it what a textbook needs:
//!
//! 1. [`values::ValuePreprocessor`]: every `{{#value file path}}` becomes the number that
//!    `path` names in the JSON `file` (a figure's `summary.json`); a missing file or key is
//!    an error, so the text cannot quote a number the data does not hold.
//! 2. [`includes::IncludeCheck`]: every `{{#include file:anchor}}` must name a file and an
//!    anchor that exist.
//! 3. [`math::MathPreprocessor`]: `$...$` and `$$...$$` become MathML, which browsers draw
//!    offline; a bad formula is an error.
//! 4. [`listings::ListingCaptions`], mdBook's own `links` (which expands the includes),
//!    [`listings::Dedent`] and mdBook's `index`: each listing is captioned with its file,
//!    dedented, and at most [`listings::MAX_COLUMNS`] wide, or the build fails.
//! 5. [`links::LinkCheck`]: every relative link and image must point to a file of the book.
//!
//! Any warning or error that mdBook itself logs also fails the build, so the book that is
//! published is the book that was written. The program exits non-zero with the list of
//! problems, or prints where the book was written.

mod chapters;
mod includes;
mod links;
mod listings;
mod math;
mod values;

use anyhow::{Result, bail};
use mdbook_driver::MDBook;
use mdbook_driver::builtin_preprocessors::{IndexPreprocessor, LinkPreprocessor};
use mdbook_driver::config::Config;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use tracing::{Event, Level, Subscriber};
use tracing_subscriber::layer::{Context, Layer, SubscriberExt};

fn main() -> ExitCode {
    // The book's folder is this package's folder, wherever cargo is run from.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    match build(root, None) {
        Ok(html) => {
            println!("book written to {}", html.join("index.html").display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: the book did not build: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// Builds the book whose `book.toml` is in `root` and returns the folder of its HTML.
///
/// `build_dir` replaces the `build-dir` of `book.toml` (tests write to a temporary folder).
pub fn build(root: &Path, build_dir: Option<PathBuf>) -> Result<PathBuf> {
    // Step 1: print mdBook's log on stderr and count its warnings and errors.
    let warnings = Arc::new(AtomicUsize::new(0));
    let log = tracing_subscriber::fmt()
        .without_time()
        .with_target(false)
        .with_writer(std::io::stderr)
        .with_max_level(Level::INFO)
        .finish()
        .with(CountWarnings(Arc::clone(&warnings)));
    let html = tracing::subscriber::with_default(log, || render(root, build_dir))?;
    // Step 2: mdBook goes on after some mistakes (an unreadable include, unbalanced HTML).
    let count = warnings.load(Ordering::Relaxed);
    if count > 0 {
        bail!("mdBook logged {count} warning(s) or error(s), shown above");
    }
    Ok(html)
}

/// Loads the book, sets up the preprocessors in order and renders the HTML.
fn render(root: &Path, build_dir: Option<PathBuf>) -> Result<PathBuf> {
    let mut config = Config::from_disk(root.join("book.toml"))?;
    config.update_from_env()?;
    if let Some(dir) = build_dir {
        config.build.build_dir = dir;
    }
    // mdBook would run `links` and `index` first; the include check must see the directives
    // before `links` replaces them, and the math must be converted while line numbers
    // still match the chapter files. So the whole chain is registered here, in order.
    config.build.use_default_preprocessors = false;
    let mut book = MDBook::load_with_config(root, config)?;
    book.with_preprocessor(values::ValuePreprocessor)
        .with_preprocessor(includes::IncludeCheck)
        .with_preprocessor(math::MathPreprocessor)
        .with_preprocessor(listings::ListingCaptions)
        .with_preprocessor(LinkPreprocessor::new())
        .with_preprocessor(listings::Dedent)
        .with_preprocessor(IndexPreprocessor::new())
        .with_preprocessor(links::LinkCheck);
    book.build()?;
    Ok(book.build_dir_for("html"))
}

/// A log layer that counts events at level WARN or ERROR.
struct CountWarnings(Arc<AtomicUsize>);

impl<S: Subscriber> Layer<S> for CountWarnings {
    fn on_event(&self, event: &Event<'_>, _: Context<'_, S>) {
        // tracing orders levels by verbosity: ERROR < WARN < INFO.
        if *event.metadata().level() <= Level::WARN {
            self.0.fetch_add(1, Ordering::Relaxed);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::fs;

    const BOOK_TOML: &str =
        "[book]\nsrc = \"pages\"\n[build]\nbuild-dir = \"html\"\ncreate-missing = false\n";
    const ACCEPT: &str = r"$$A(x \to x') = \min\left(1, \frac{f(x')}{f(x)}\right)$$";

    /// A small book in a temporary folder: `code.rs` beside `pages/`, and the given pages.
    fn book(pages: &[(&str, &str)]) -> tempfile::TempDir {
        let root = tempfile::tempdir().unwrap();
        let src = root.path().join("pages");
        fs::create_dir_all(&src).unwrap();
        fs::write(root.path().join("book.toml"), BOOK_TOML).unwrap();
        let mut summary = String::from("# Summary\n\n");
        for (file, text) in pages {
            summary.push_str(&format!("- [{file}]({file})\n"));
            fs::write(src.join(file), text).unwrap();
        }
        fs::write(src.join("SUMMARY.md"), summary).unwrap();
        fs::write(
            root.path().join("code.rs"),
            "// ANCHOR: step\nlet a = \"$5\";\n// ANCHOR_END: step\n",
        )
        .unwrap();
        root
    }

    fn build_err(pages: &[(&str, &str)]) -> String {
        let root = book(pages);
        let e = build(root.path(), None).expect_err("the build should fail");
        format!("{e:#}")
    }

    #[test]
    fn the_real_book_builds_with_mathml() {
        let out = tempfile::tempdir().unwrap();
        let html = build(
            Path::new(env!("CARGO_MANIFEST_DIR")),
            Some(out.path().into()),
        )
        .unwrap();
        let index = fs::read_to_string(html.join("index.html")).unwrap();
        assert!(
            index.contains("<math display=\"block\">"),
            "no MathML in index.html"
        );
        assert!(!index.contains("$$"), "a formula was left as TeX");
        assert!(!index.contains("MathJax"), "MathJax must stay off");
    }

    #[test]
    fn a_good_small_book_builds() {
        let text = format!(
            "# One\n\n{ACCEPT}\n\n```rust\n{{{{#include ../code.rs:step}}}}\n```\n\n[two](two.md)\n"
        );
        let root = book(&[("one.md", &text), ("two.md", "# Two $x$\n")]);
        let html = build(root.path(), None).unwrap();
        let one = fs::read_to_string(html.join("one.html")).unwrap();
        assert!(
            one.contains("<mfrac>") && one.contains("let a = \"$5\";"),
            "{one}"
        );
    }

    #[test]
    fn a_missing_include_file_fails() {
        let e = build_err(&[("one.md", "```rust\n{{#include ../gone.rs:step}}\n```\n")]);
        assert!(
            e.contains("pages/one.md:2:") && e.contains("gone.rs"),
            "{e}"
        );
    }

    #[test]
    fn a_missing_nested_include_fails() {
        // The include check sees only the chapter's own directives; mdBook logs an error for
        // one inside an included file, and that error must fail the build too.
        let root = book(&[("one.md", "{{#include part.md}}\n")]);
        fs::write(root.path().join("pages/part.md"), "{{#include gone.rs}}\n").unwrap();
        let e = format!(
            "{:#}",
            build(root.path(), None).expect_err("a nested include")
        );
        assert!(e.contains("mdBook logged 3 warning(s) or error(s)"), "{e}");
    }

    #[test]
    fn a_missing_anchor_fails() {
        let e = build_err(&[("one.md", "```rust\n{{#include ../code.rs:nope}}\n```\n")]);
        assert!(
            e.contains("pages/one.md:2:") && e.contains("ANCHOR: nope"),
            "{e}"
        );
    }

    #[test]
    fn a_broken_link_or_image_fails() {
        let e = build_err(&[("one.md", "[x](three.md)\n\n![f](figures/ch01/x.svg)\n")]);
        assert!(e.contains("pages/one.md:1: `three.md`"), "{e}");
        assert!(e.contains("pages/one.md:3: `figures/ch01/x.svg`"), "{e}");
    }

    #[test]
    fn a_value_the_data_lacks_fails() {
        let root = book(&[(
            "one.md",
            "# One\n\nRMSE {{#value figures/s.json runs[method=mlt].rmse | 2s}}.\n",
        )]);
        fs::create_dir_all(root.path().join("pages/figures")).unwrap();
        let summary = r#"{"runs": [{"method": "mlt", "rmse_at": 0.02}]}"#;
        fs::write(root.path().join("pages/figures/s.json"), summary).unwrap();
        let e = format!("{:#}", build(root.path(), None).expect_err("a missing key"));
        assert!(
            e.contains("pages/one.md:3:") && e.contains("no key `rmse`"),
            "{e}"
        );
        // With the key, the number is in the page
        let summary = r#"{"runs": [{"method": "mlt", "rmse": 0.0201}]}"#;
        fs::write(root.path().join("pages/figures/s.json"), summary).unwrap();
        let html = build(root.path(), None).unwrap();
        let one = fs::read_to_string(html.join("one.html")).unwrap();
        assert!(one.contains("RMSE 0.020."), "{one}");
    }

    #[test]
    fn a_bad_formula_fails() {
        let e = build_err(&[("one.md", "# One\n\n$$\\frac{1}{2$$\n")]);
        assert!(
            e.contains(r"pages/one.md:3: TeX error in `$$\frac{1}{2$$`"),
            "{e}"
        );
    }

    #[test]
    fn a_missing_chapter_fails() {
        let root = book(&[("one.md", "# One\n")]);
        fs::remove_file(root.path().join("pages/one.md")).unwrap();
        let e = format!(
            "{:#}",
            build(root.path(), None).expect_err("no chapter file")
        );
        assert!(e.contains("one.md") && e.contains("No such file"), "{e}");
    }

    #[test]
    fn an_mdbook_warning_fails() {
        // mdBook only warns about HTML it cannot balance; the build must still fail.
        let e = build_err(&[("one.md", "# One\n\ntext </div> more\n")]);
        assert!(e.contains("mdBook logged 1 warning"), "{e}");
    }
}
