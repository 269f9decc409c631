//! Numbers quoted from the data, as an mdBook preprocessor.
//!
//! A sentence about a run quotes its numbers from the `summary.json` the run wrote, so the
//! text cannot drift from the figure beside it:
//!
//! ```text
//! {{#value figures/ch05/compare_glass/summary.json runs[method=mlt,from_equal_time=-1].rmse | 2s}}
//! ```
//!
//! The file is relative to the chapter. The path walks the JSON: `.key` into an object,
//! `[3]` to an array's element, `[key=value,...]` to the one element of an array whose fields
//! have those values (a number matches numerically: `effort=64` matches 64.0; `key!=value`
//! also matches an element without the key). `A / B`
//! divides two such paths of the same file, or a path by a number (`rays / 1e6`); `*`
//! multiplies, left to right. The optional format after `|`:
//!
//! - `.N`: N decimals; `Ns`: N significant digits (both with thousands separators from 10,000 on);
//! - `%N`: a percentage with N decimals, sign included (0.64 gives `64%` for `%0`);
//! - `eN`: N significant digits as TeX, `7.4 \times 10^{-5}`, to use inside `$...$`;
//! - none: an integer with thousands separators, any other number with 3 significant
//!   digits, a string as it is.
//!
//! The comparison's runs stop at a time budget, so which budgets exist depends on the
//! machine: a sentence names such a run by where it stands (`from_equal_time=-1`,
//! `before_last=0`), not by its budget, so that a slower machine cannot break the build.
//!
//! A missing file or key, an ambiguous selector, a value that is not a number where a
//! number is needed, or an unknown format stops the build with the chapter, the line and
//! the directive. `\{{#value ...}}` writes the directive itself.

use crate::chapters::check_chapters;
use anyhow::Result;
use mdbook_preprocessor::book::Book;
use mdbook_preprocessor::{Preprocessor, PreprocessorContext};
use regex::Regex;
use serde_json::Value;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::LazyLock;

/// `{{#value FILE PATH}}` or `{{#value FILE PATH | FORMAT}}`, or an escaped one.
static DIRECTIVE: LazyLock<Regex> = LazyLock::new(|| {
    Regex::new(r"\\\{\{#value[^}]*\}\}|\{\{#value\s+(\S+)\s+([^}|]+?)\s*(?:\|\s*([^}]*?)\s*)?\}\}")
        .expect("valid regex")
});

/// The mdBook preprocessor that replaces `{{#value}}` directives by the numbers they name.
pub struct ValuePreprocessor;

impl Preprocessor for ValuePreprocessor {
    fn name(&self) -> &str {
        "value"
    }

    fn run(&self, ctx: &PreprocessorContext, mut book: Book) -> Result<Book> {
        let mut files = Files::default();
        let what = "values the data does not have";
        check_chapters(ctx, &mut book, what, |text, page| {
            let (expanded, problems) = expand(text, &page.dir, &mut files);
            *text = expanded;
            problems
        })?;
        Ok(book)
    }
}

/// The JSON files read so far, by path.
#[derive(Default)]
pub struct Files(HashMap<PathBuf, Result<Value, String>>);

impl Files {
    fn get(&mut self, path: &Path) -> Result<&Value, String> {
        self.0
            .entry(path.to_path_buf())
            .or_insert_with(|| {
                let text =
                    std::fs::read_to_string(path).map_err(|e| format!("cannot read: {e}"))?;
                serde_json::from_str(&text).map_err(|e| format!("not JSON: {e}"))
            })
            .as_ref()
            .map_err(Clone::clone)
    }
}

/// `markdown` with every directive replaced, and the (1-based line, problem) of each that
/// could not be. `dir` is the chapter's folder.
pub fn expand(markdown: &str, dir: &Path, files: &mut Files) -> (String, Vec<(usize, String)>) {
    let mut out = String::with_capacity(markdown.len());
    let mut problems = Vec::new();
    let mut last = 0;
    for found in DIRECTIVE.captures_iter(markdown) {
        let whole = found.get(0).expect("group 0 is the match");
        out.push_str(&markdown[last..whole.start()]);
        last = whole.end();
        let (Some(file), Some(path)) = (found.get(1), found.get(2)) else {
            out.push_str(&whole.as_str()[1..]); // escaped: the directive as text
            continue;
        };
        let format = found.get(3).map_or("", |m| m.as_str());
        match value(dir, file.as_str(), path.as_str(), format, files) {
            Ok(text) => out.push_str(&text),
            Err(e) => {
                let line = 1 + markdown[..whole.start()].matches('\n').count();
                problems.push((line, format!("`{}`: {e}", whole.as_str())));
                out.push_str(whole.as_str());
            }
        }
    }
    out.push_str(&markdown[last..]);
    (out, problems)
}

/// The text of one directive.
fn value(
    dir: &Path,
    file: &str,
    path: &str,
    format: &str,
    files: &mut Files,
) -> Result<String, String> {
    let json = files
        .get(&dir.join(file))
        .map_err(|e| format!("{file}: {e}"))?;
    // Operands between ` / ` and ` * `, applied left to right
    let mut parts: Vec<&str> = Vec::new();
    let mut divide = vec![false];
    let mut rest = path;
    while let Some(at) = rest.find(" / ").into_iter().chain(rest.find(" * ")).min() {
        parts.push(rest[..at].trim());
        divide.push(&rest[at..at + 3] == " / ");
        rest = &rest[at + 3..];
    }
    parts.push(rest.trim());
    // A part that is a number is that number (`seconds / 1e6`)
    let literals: Vec<Value> = parts
        .iter()
        .map(|p| p.parse::<f64>().map_or(Value::Null, Value::from))
        .collect();
    let found = parts
        .iter()
        .zip(&literals)
        .map(|(p, lit)| match lit {
            Value::Null => lookup(json, p).map_err(|e| format!("{file}: {e}")),
            number => Ok(number),
        })
        .collect::<Result<Vec<&Value>, String>>()?;
    if let [single] = found.as_slice()
        && let Value::String(s) = single
    {
        return if format.is_empty() {
            Ok(s.clone())
        } else {
            Err(format!(
                "`{path}` is the text \"{s}\", which takes no format"
            ))
        };
    }
    let numbers = found
        .iter()
        .zip(&parts)
        .map(|(v, p)| {
            v.as_f64()
                .ok_or_else(|| format!("`{p}` is {v}, not a number"))
        })
        .collect::<Result<Vec<f64>, String>>()?;
    let x = numbers[1..]
        .iter()
        .zip(&divide[1..])
        .fold(numbers[0], |q, (d, &div)| if div { q / d } else { q * d });
    if !x.is_finite() {
        return Err(format!("`{path}` is {x}"));
    }
    let integer = numbers.len() == 1 && (found[0].is_i64() || found[0].is_u64());
    format_number(x, format, integer)
}

/// The value at `path` (as in the module's description) in `json`.
pub fn lookup<'a>(json: &'a Value, path: &str) -> Result<&'a Value, String> {
    let mut at = json;
    let mut walked = String::new();
    let mut rest = path;
    while !rest.is_empty() {
        let (step, tail) = if let Some(r) = rest.strip_prefix('[') {
            let end = r
                .find(']')
                .ok_or_else(|| format!("`{path}`: `[` without `]`"))?;
            (&rest[..end + 2], &r[end + 1..])
        } else {
            let r = rest.strip_prefix('.').unwrap_or(rest);
            let end = r.find(['.', '[']).unwrap_or(r.len());
            (&r[..end], &r[end..])
        };
        rest = tail;
        let place = if walked.is_empty() {
            "the top level".to_string()
        } else {
            format!("`{walked}`")
        };
        at = if let Some(sel) = step.strip_prefix('[').and_then(|s| s.strip_suffix(']')) {
            let items = at
                .as_array()
                .ok_or_else(|| format!("{place} is not an array, for `[{sel}]`"))?;
            select(items, sel).map_err(|e| format!("{place}[{sel}]: {e}"))?
        } else {
            let object = at
                .as_object()
                .ok_or_else(|| format!("{place} is not an object, for `{step}`"))?;
            object.get(step).ok_or_else(|| {
                let keys: Vec<&str> = object.keys().map(String::as_str).collect();
                format!("no key `{step}` in {place} (its keys: {})", keys.join(", "))
            })?
        };
        walked.push_str(if step.starts_with('[') || walked.is_empty() {
            ""
        } else {
            "."
        });
        walked.push_str(step);
    }
    Ok(at)
}

/// The element `sel` (an index, or `key=value,...`) names in `items`.
fn select<'a>(items: &'a [Value], sel: &str) -> Result<&'a Value, String> {
    if let Ok(i) = sel.trim().parse::<usize>() {
        return items
            .get(i)
            .ok_or_else(|| format!("no element {i} of {}", items.len()));
    }
    // `key=value` pairs; a part without `=` continues the value before it (a comma in it)
    // `key!=value` holds also where the key is missing
    let mut tests: Vec<(&str, String, bool)> = Vec::new();
    for part in sel.split(',') {
        match (part.split_once('='), tests.last_mut()) {
            (Some((k, v)), _) => match k.strip_suffix('!') {
                Some(k) => tests.push((k.trim(), v.trim().to_string(), false)),
                None => tests.push((k.trim(), v.trim().to_string(), true)),
            },
            (None, Some((_, v, _))) => {
                v.push(',');
                v.push_str(part.trim_end());
            }
            (None, None) => return Err(format!("`{part}` is not key=value")),
        }
    }
    let matches = |item: &Value| {
        tests.iter().all(|(k, want, equal)| {
            let same = match item.get(*k) {
                Some(Value::String(s)) => s == want,
                Some(Value::Number(n)) => want.parse::<f64>().is_ok_and(|w| n.as_f64() == Some(w)),
                Some(Value::Bool(b)) => want.parse::<bool>() == Ok(*b),
                _ => false,
            };
            same == *equal
        })
    };
    let found: Vec<&Value> = items.iter().filter(|i| matches(i)).collect();
    match found.as_slice() {
        [one] => Ok(one),
        [] => Err(format!("no element of the {} matches", items.len())),
        many => Err(format!("{} elements match, not one", many.len())),
    }
}

/// `x` written in `format` (as in the module's description).
pub fn format_number(x: f64, format: &str, integer: bool) -> Result<String, String> {
    let bad = || format!("unknown format `{format}` (use .N, Ns, %N or eN)");
    let digits = |s: &str| s.parse::<usize>().map_err(|_| bad());
    if format.is_empty() {
        return Ok(if integer {
            separated(&format!("{x:.0}"))
        } else {
            significant(x, 3)
        });
    }
    if let Some(n) = format.strip_prefix('.') {
        return Ok(separated(&format!("{x:.*}", digits(n)?)));
    }
    if let Some(n) = format.strip_prefix('%') {
        return Ok(format!(
            "{}%",
            separated(&format!("{:.*}", digits(n)?, 100.0 * x))
        ));
    }
    if let Some(n) = format.strip_prefix('e') {
        let n = digits(n)?.max(1);
        let text = format!("{x:.*e}", n - 1);
        let (mantissa, exponent) = text.split_once('e').expect("{:e} writes an exponent");
        return Ok(match exponent {
            "0" => mantissa.to_string(),
            e => format!("{mantissa} \\times 10^{{{e}}}"),
        });
    }
    if let Some(n) = format.strip_suffix('s') {
        return Ok(significant(x, digits(n)?.max(1)));
    }
    Err(bad())
}

/// `x` to `n` significant digits, in plain notation with thousands separators.
fn significant(x: f64, n: usize) -> String {
    if x == 0.0 {
        return format!("{:.*}", n.saturating_sub(1), 0.0);
    }
    let magnitude = x.abs().log10().floor() as i32;
    let decimals = (n as i32 - 1 - magnitude).max(0) as usize;
    let scale = 10f64.powi(n as i32 - 1 - magnitude);
    let rounded = (x * scale).round() / scale;
    separated(&format!("{rounded:.decimals$}"))
}

/// A decimal number with commas between thousands of its integer part, from 10,000 on
/// (2026, 10,000).
fn separated(text: &str) -> String {
    let (sign, digits) = text.strip_prefix('-').map_or(("", text), |d| ("-", d));
    let (int, frac) = digits
        .split_once('.')
        .map_or((digits, None), |(i, f)| (i, Some(f)));
    if int.len() < 5 {
        return text.to_string();
    }
    let mut out = String::from(sign);
    for (i, c) in int.chars().enumerate() {
        if i > 0 && (int.len() - i) % 3 == 0 {
            out.push(',');
        }
        out.push(c);
    }
    if let Some(f) = frac {
        out.push('.');
        out.push_str(f);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const SUMMARY: &str = r#"{"seed": 2026, "steps": 10000000, "name": "mix 10/90",
        "runs": [{"method": "path", "effort": 64.0, "rmse": 0.0147},
                 {"method": "exp r 1..16, t 0.01", "effort": 64.0, "rmse": 0.031},
                 {"method": "mlt", "effort": 64.0, "rmse": 0.0386},
                 {"method": "mlt", "effort": 256.0, "rmse": 0.0201}],
        "acceptance_rate": {"lens perturbation": 0.777}}"#;

    fn run(text: &str) -> (String, Vec<(usize, String)>) {
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir_all(dir.path().join("figures")).unwrap();
        std::fs::write(dir.path().join("figures/summary.json"), SUMMARY).unwrap();
        expand(text, dir.path(), &mut Files::default())
    }

    fn one(directive: &str) -> String {
        let (text, problems) = run(directive);
        assert!(problems.is_empty(), "{problems:?}");
        text
    }

    #[test]
    fn values_are_looked_up_and_formatted() {
        let f = "{{#value figures/summary.json";
        assert_eq!(one(&format!("{f} seed}}}}")), "2026");
        assert_eq!(one(&format!("{f} steps}}}}")), "10,000,000");
        assert_eq!(one(&format!("{f} name}}}}")), "mix 10/90");
        assert_eq!(
            one(&format!("{f} runs[method=mlt,effort=256].rmse | 2s}}}}")),
            "0.020"
        );
        assert_eq!(one(&format!("{f} runs[2].rmse | .3}}}}")), "0.039");
        assert_eq!(
            one(&format!("{f} runs[method=exp r 1..16, t 0.01].rmse}}}}")),
            "0.0310"
        );
        assert_eq!(
            one(&format!("{f} acceptance_rate.lens perturbation | %0}}}}")),
            "78%"
        );
        assert_eq!(
            one(&format!(
                "{f} runs[method=mlt,effort=64].rmse / runs[method=path].rmse | 2s}}}}"
            )),
            "2.6"
        );
        assert_eq!(
            one(&format!("{f} runs[0].rmse | e2}}}}")),
            r"1.5 \times 10^{-2}"
        );
        assert_eq!(one(&format!("a {f} seed | .1}}}} b")), "a 2026.0 b");
        assert_eq!(one(&format!("{f} steps / 1e6}}}}")), "10.0");
        assert_eq!(one(&format!("{f} steps / 1e6 * 3}}}}")), "30.0");
        assert_eq!(
            one(&format!("{f} runs[method=mlt,effort!=64].rmse | .4}}}}")),
            "0.0201"
        );
        assert_eq!(
            one(r"\{{#value figures/summary.json seed}}"),
            "{{#value figures/summary.json seed}}"
        );
    }

    #[test]
    fn a_missing_key_fails_naming_the_keys_there_are() {
        let (_, problems) =
            run("one\n{{#value figures/summary.json runs[method=mlt,effort=64].rmsd}}\n");
        assert_eq!(problems.len(), 1);
        let (line, e) = &problems[0];
        assert_eq!(*line, 2);
        assert!(
            e.contains("no key `rmsd` in `runs[method=mlt,effort=64]`"),
            "{e}"
        );
        assert!(e.contains("its keys: effort, method, rmse"), "{e}");
    }

    #[test]
    fn a_missing_file_an_ambiguous_selector_and_a_bad_format_fail() {
        let (_, p) = run("{{#value figures/gone.json seed}}");
        assert!(p[0].1.contains("figures/gone.json: cannot read"), "{p:?}");
        let (_, p) = run("{{#value figures/summary.json runs[method=mlt].rmse}}");
        assert!(p[0].1.contains("2 elements match, not one"), "{p:?}");
        let (_, p) = run("{{#value figures/summary.json runs[method=bdpt].rmse}}");
        assert!(p[0].1.contains("no element of the 4 matches"), "{p:?}");
        let (_, p) = run("{{#value figures/summary.json seed | 3q}}");
        assert!(p[0].1.contains("unknown format `3q`"), "{p:?}");
        let (_, p) = run("{{#value figures/summary.json runs | 2s}}");
        assert!(p[0].1.contains("not a number"), "{p:?}");
    }

    #[test]
    fn significant_digits_round_as_written() {
        assert_eq!(significant(0.0201, 2), "0.020");
        assert_eq!(significant(33.4, 2), "33");
        assert_eq!(significant(1234.0, 2), "1200");
        assert_eq!(significant(12345.0, 2), "12,000");
        assert_eq!(significant(0.00016, 1), "0.0002");
        assert_eq!(significant(-2.56, 2), "-2.6");
    }
}
