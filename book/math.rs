//! TeX formulas to MathML, as an mdBook preprocessor.
//!
//! Chapters write formulas as LaTeX does: `$...$` inside a sentence and `$$...$$` for a
//! displayed equation, which may span several lines. Before mdBook renders the Markdown,
//! each formula is converted to MathML by the `pulldown-latex` crate. Every current browser
//! draws MathML by itself, so the book shows its equations with no JavaScript and no network.
//!
//! Dollar signs inside code spans and code blocks are left alone, and `\$` writes a literal
//! dollar. As in Pandoc, an inline formula may not start or end with a space, so that a price
//! such as "$5 and $10" is an error rather than a formula. A formula that does not parse, or
//! a `$` that is never closed, stops the build with the chapter file, the line and the formula.
//!
//! The conversion runs before mdBook expands `{{#include}}`, so that error lines match the
//! chapter files; text pulled in by an include (code, in this book) is not searched for math.

use crate::chapters::check_chapters;
use anyhow::Result;
use mdbook_markdown::pulldown_cmark::{Event, Tag};
use mdbook_markdown::{MarkdownOptions, new_cmark_parser};
use mdbook_preprocessor::book::Book;
use mdbook_preprocessor::{Preprocessor, PreprocessorContext};
use pulldown_latex::config::DisplayMode;
use pulldown_latex::{Parser, RenderConfig, Storage, push_mathml};
use std::fmt::{self, Write};
use std::ops::Range;

/// The mdBook preprocessor that replaces TeX formulas by MathML.
pub struct MathPreprocessor;

impl Preprocessor for MathPreprocessor {
    fn name(&self) -> &str {
        "math"
    }

    fn run(&self, ctx: &PreprocessorContext, mut book: Book) -> Result<Book> {
        check_chapters(
            ctx,
            &mut book,
            "bad math in the book",
            |text, _| match convert(text) {
                Ok(converted) => {
                    *text = converted;
                    Vec::new()
                }
                Err(e) => vec![(e.line, e.message)],
            },
        )?;
        Ok(book)
    }
}

/// A formula that could not be converted, with the line of the chapter it starts on.
#[derive(Debug, PartialEq)]
pub struct MathError {
    /// 1-based line of the opening `$`.
    pub line: usize,
    /// What is wrong, quoting the formula.
    pub message: String,
}

impl fmt::Display for MathError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.line, self.message)
    }
}

/// Replaces every `$...$` and `$$...$$` formula of a Markdown text by MathML.
pub fn convert(markdown: &str) -> Result<String, MathError> {
    let mut out = String::with_capacity(markdown.len());
    let mut start = 0;
    // Step 1: code is copied verbatim; only the prose between code is searched for math.
    for code in code_ranges(markdown) {
        if code.start < start {
            continue; // nested inside a range already copied
        }
        convert_prose(markdown, start..code.start, &mut out)?;
        out.push_str(&markdown[code.clone()]);
        start = code.end;
    }
    convert_prose(markdown, start..markdown.len(), &mut out)?;
    Ok(out)
}

/// Byte ranges of the code spans and code blocks, found with the Markdown parser mdBook uses.
fn code_ranges(markdown: &str) -> Vec<Range<usize>> {
    new_cmark_parser(markdown, &MarkdownOptions::default())
        .into_offset_iter()
        .filter_map(|(event, range)| match event {
            Event::Code(_) | Event::Start(Tag::CodeBlock(_)) => Some(range),
            _ => None,
        })
        .collect()
}

/// Converts the formulas in `markdown[range]` (which holds no code) and appends to `out`.
fn convert_prose(markdown: &str, range: Range<usize>, out: &mut String) -> Result<(), MathError> {
    let bytes = markdown.as_bytes();
    let line_of = |at: usize| 1 + bytes[..at].iter().filter(|&&b| b == b'\n').count();
    let mut copied = range.start; // everything before this is already in `out`
    let mut i = range.start;
    while i < range.end {
        match bytes[i] {
            // A Markdown escape such as `\$` or `\\` stays as it is; Markdown removes the `\`.
            b'\\' if i + 1 < range.end && bytes[i + 1].is_ascii_punctuation() => i += 2,
            b'$' => {
                // Step 2: find the closing delimiter; `$$` opens a displayed equation.
                let display = i + 1 < range.end && bytes[i + 1] == b'$';
                let delimiter = if display { "$$" } else { "$" };
                let body = i + delimiter.len();
                let Some(len) = closing(&markdown[body..range.end], display) else {
                    return Err(MathError {
                        line: line_of(i),
                        message: format!(
                            "unclosed `{delimiter}` (formulas end in the same paragraph; \
                             write `\\$` for a literal dollar)"
                        ),
                    });
                };
                let tex = &markdown[body..body + len];
                // As in Pandoc, `$ x $` is no inline formula: this catches "$5 and $10".
                if !display
                    && (tex.starts_with(char::is_whitespace) || tex.ends_with(char::is_whitespace))
                {
                    return Err(MathError {
                        line: line_of(i),
                        message: format!(
                            "`${tex}$` starts or ends with a space: write `$x$` for a formula \
                             or `\\$` for a literal dollar"
                        ),
                    });
                }
                // Step 3: convert the TeX and put the MathML in its place.
                let mathml = to_mathml(tex, display).map_err(|e| MathError {
                    line: line_of(i),
                    message: format!("TeX error in `{delimiter}{tex}{delimiter}`: {e}"),
                })?;
                out.push_str(&markdown[copied..i]);
                out.push_str(&mathml);
                i = body + len + delimiter.len();
                copied = i;
            }
            _ => i += 1,
        }
    }
    out.push_str(&markdown[copied..range.end]);
    Ok(())
}

/// Length of the TeX before the closing `$` (or `$$`), or `None` if the paragraph ends first.
fn closing(text: &str, display: bool) -> Option<usize> {
    let bytes = text.as_bytes();
    let mut j = 0;
    while j < bytes.len() {
        match bytes[j] {
            b'\\' => j += 2, // a TeX escape such as `\$` or `\\` does not close the formula
            b'$' if !display || bytes.get(j + 1) == Some(&b'$') => return Some(j),
            b'\n'
                if text[j + 1..]
                    .trim_start_matches([' ', '\t', '\r'])
                    .starts_with('\n') =>
            {
                return None; // a blank line ends the paragraph
            }
            _ => j += 1,
        }
    }
    None
}

/// Converts one TeX formula to a line of MathML that Markdown leaves as it is.
pub fn to_mathml(tex: &str, display: bool) -> Result<String, String> {
    let storage = Storage::new();
    let events: Vec<_> = Parser::new(tex, &storage).collect();
    // pulldown-latex would draw an error box in the page; the book wants a build error.
    if let Some(Err(e)) = events.iter().find(|event| event.is_err()) {
        return Err(e.to_string());
    }
    let config = RenderConfig {
        display_mode: if display {
            DisplayMode::Block
        } else {
            DisplayMode::Inline
        },
        ..RenderConfig::default()
    };
    let mut mathml = String::new();
    push_mathml(&mut mathml, events.into_iter(), config).map_err(|e| e.to_string())?;
    Ok(protect(&join_thousands(&mathml)))
}

/// Writes `4{,}915{,}200` as the one number `4,915,200`.
///
/// TeX's `{,}` is a comma without the space of a separator; pulldown-latex 0.8 makes it a
/// separate operator between the digit groups, which the browser spaces as in a list,
/// `4, 915, 200`. A comma group between two numbers becomes part of one number instead.
fn join_thousands(mathml: &str) -> String {
    mathml.replace("</mn><mrow><mo>,</mo></mrow><mn>", ",")
}

/// Makes MathML safe to paste into Markdown.
///
/// mdBook parses the text between the MathML tags as Markdown, where `*`, `_`, `|` or `'`
/// mean something. Each ASCII punctuation character of that text is written as a numeric
/// character reference (`*` becomes `&#42;`), which Markdown shows as the character itself.
/// This also escapes the bare `<` and `>` that pulldown-latex 0.8 writes for the relations
/// `<` and `>`. Tags and existing references are kept, and newlines become spaces so the
/// formula stays on one line.
fn protect(mathml: &str) -> String {
    let mut out = String::with_capacity(mathml.len() + mathml.len() / 8);
    let mut rest = mathml;
    while let Some(c) = rest.chars().next() {
        let after = &rest[c.len_utf8()..];
        // A tag, from `<` to `>`, or a reference, from `&` to `;`, is copied whole.
        let keep = if c == '<' && after.starts_with(|d: char| d.is_ascii_alphabetic() || d == '/') {
            rest.find('>').map_or(rest.len(), |end| end + 1)
        } else if c == '&'
            && let Some(end) = rest.find(';')
            && end > 1
            && rest[1..end]
                .chars()
                .all(|d| d.is_ascii_alphanumeric() || d == '#')
        {
            end + 1
        } else {
            0
        };
        if keep > 0 {
            out.push_str(&rest[..keep]);
            rest = &rest[keep..];
            continue;
        }
        match c {
            '\n' | '\r' => out.push(' '),
            c if c.is_ascii_punctuation() => {
                let _ = write!(out, "&#{};", u32::from(c));
            }
            c => out.push(c),
        }
        rest = &rest[c.len_utf8()..];
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const ACCEPT: &str =
        r"A(x \to x') = \min\left(1, \frac{f(x')T(x'\to x)}{f(x)T(x\to x')}\right)";

    #[test]
    fn inline_math_becomes_mathml() {
        let out = convert("so $x_i \\sim f_{\\mathrm{pdf}}$ here").unwrap();
        assert!(out.starts_with("so <math display=\"inline\">"), "{out}");
        assert!(out.ends_with("</math> here"), "{out}");
        assert!(out.contains("<msub><mi>x</mi><mi>i</mi></msub>"), "{out}");
        assert!(!out.contains('$'), "{out}");
    }

    #[test]
    fn display_math_may_span_lines() {
        let text = format!("Accept with\n\n$$\n{ACCEPT}\n$$\n\nDone.\n");
        let out = convert(&text).unwrap();
        let start = out
            .find("<math display=\"block\">")
            .expect("a block formula");
        let end = out.find("</math>").expect("a closed formula");
        assert!(
            !out[start..end].contains('\n'),
            "MathML must be one line: {out}"
        );
        assert!(out.contains("<mfrac>"), "{out}");
        assert!(out.starts_with("Accept with\n\n<math") && out.ends_with("</math>\n\nDone.\n"));
    }

    #[test]
    fn our_formulas_convert() {
        for tex in [
            ACCEPT,
            r"\int_\Omega f(x)\,\mathrm{d}x \approx \frac{1}{N}\sum_{i=1}^N \frac{f(x_i)}{p(x_i)}",
            r"r = r_{max}\,\mathrm{e}^{-\ln(r_{max}/r_{min})\xi}",
            r"\begin{aligned} a &= b + c \\ d &= e \end{aligned}",
        ] {
            let out = to_mathml(tex, true).unwrap();
            assert!(out.starts_with("<math display=\"block\">"), "{tex}: {out}");
        }
    }

    #[test]
    fn a_braced_comma_between_digits_is_one_number() {
        let out = to_mathml(r"4{,}915{,}200 - 491{,}520", false).unwrap();
        assert!(out.contains("<mn>4&#44;915&#44;200</mn>"), "{out}");
        assert!(out.contains("<mn>491&#44;520</mn>"), "{out}");
        // A comma as a separator stays one.
        let list = to_mathml("[0, 1]", false).unwrap();
        assert!(
            list.contains("<mn>0</mn><mo>&#44;</mo><mn>1</mn>"),
            "{list}"
        );
    }

    #[test]
    fn code_spans_and_blocks_are_untouched() {
        let text = "Use `$x$` or\n\n```sh\necho \"$HOME costs $5\"\n```\n\n    let s = \"$\";\n";
        assert_eq!(convert(text).unwrap(), text);
    }

    #[test]
    fn math_next_to_code_still_converts() {
        let out = convert("`a$b` and $y$").unwrap();
        assert!(
            out.starts_with("`a$b` and <math display=\"inline\"><mi>y</mi></math>"),
            "{out}"
        );
    }

    #[test]
    fn escaped_dollar_is_literal() {
        let text = r"It costs \$5, or \$6 with tax.";
        assert_eq!(convert(text).unwrap(), text);
        // `\\` is an escaped backslash, so the `$` after it opens a formula.
        assert!(convert(r"a \\$x$").unwrap().starts_with(r"a \\<math"));
        // Inside a formula `\$` is TeX's dollar and does not close it.
        assert!(convert(r"$\$5$").unwrap().starts_with("<math"));
    }

    #[test]
    fn unclosed_dollar_is_an_error() {
        let e = convert("one\nIt costs $5 today.\n").unwrap_err();
        assert_eq!(e.line, 2);
        assert!(e.message.contains("unclosed `$`"), "{}", e.message);
        // A formula does not run on past the end of its paragraph.
        let e = convert("a $x\n\ny$ b").unwrap_err();
        assert_eq!(e.line, 1);
        let e = convert("It costs $5 or $10.").unwrap_err();
        assert!(
            e.message.contains("`$5 or $` starts or ends with a space"),
            "{}",
            e.message
        );
        let e = convert("$$\nx\n\n$$").unwrap_err();
        assert!(e.message.contains("unclosed `$$`"), "{}", e.message);
    }

    #[test]
    fn tex_error_is_reported_with_the_formula() {
        let e = convert("fine $x$\n$$\\frac{1}{2$$\n").unwrap_err();
        assert_eq!(e.line, 2);
        assert!(e.message.contains(r"`$$\frac{1}{2$$`"), "{}", e.message);
        assert!(e.message.contains("TeX error"), "{}", e.message);
        let e = convert(r"$\nosuchcommand x$").unwrap_err();
        assert!(e.message.contains(r"\nosuchcommand"), "{}", e.message);
    }

    #[test]
    fn markdown_characters_are_protected() {
        let out = to_mathml(r"a*b + \text{x_y} + |z| < w", false).unwrap();
        let text: String = out
            .split('<')
            .map(|s| s.split_once('>').map_or(s, |p| p.1))
            .collect();
        assert!(!text.contains(['*', '_', '|', '<', '>']), "{out}");
        assert!(
            out.contains("&#95;") && out.contains("&#124;") && out.contains("&#60;"),
            "{out}"
        );
    }
}
