//! What the preprocessors that check the chapters share: a pass over every chapter that
//! has a file, and a failed build that lists each problem with its file and line.

use anyhow::{Result, bail};
use mdbook_preprocessor::PreprocessorContext;
use mdbook_preprocessor::book::Book;
use std::path::{Path, PathBuf};

/// A chapter's file: its path relative to the book's source folder, and its folder on disk
/// (which the chapter's includes and data files are relative to).
pub struct Page<'a> {
    /// The path relative to the source folder.
    pub path: &'a Path,
    /// The folder the file is in.
    pub dir: PathBuf,
}

/// Calls `check` on the text of every chapter that has a file (it may rewrite the text)
/// and collects the problems it returns as (1-based line, problem); if there are any, the
/// build fails with `what` and one `file:line: problem` a line.
pub fn check_chapters(
    ctx: &PreprocessorContext,
    book: &mut Book,
    what: &str,
    mut check: impl FnMut(&mut String, &Page) -> Vec<(usize, String)>,
) -> Result<()> {
    let src = ctx.root.join(&ctx.config.book.src);
    let mut errors = Vec::new();
    book.for_each_chapter_mut(|chapter| {
        let Some(path) = chapter.source_path.clone() else {
            return; // a draft chapter has no text
        };
        let page = Page {
            path: &path,
            dir: src.join(&path).parent().unwrap_or(&src).to_path_buf(),
        };
        let file = ctx.config.book.src.join(&path);
        for (line, problem) in check(&mut chapter.content, &page) {
            errors.push(format!("{}:{line}: {problem}", file.display()));
        }
    });
    if !errors.is_empty() {
        bail!("{what}:\n{}", errors.join("\n"));
    }
    Ok(())
}
