//! The documentation cannot drift from the binaries: every command line shown in README.md,
//! CONTRIBUTING.md and docs/ that runs `glad`, `glad-collect` or `glad-train` goes through that
//! binary's argument parser, so a renamed subcommand or flag, or a value that no longer parses,
//! fails here.
//!
//! Command lines are taken from fenced blocks tagged `sh` or `bash` (and the `sh -c "…"` strings
//! of `yaml` blocks: the Kubernetes recipes). Backslash continuations are joined, `# comments`
//! dropped, a line is split at `&&`, `||`, `;` and `|`, leading `NAME=value` assignments and
//! redirections are removed, and shell variables read as `0` (an array index). Each command then
//! runs with `--help` appended: clap parses every argument before it, and prints the help (exit 0)
//! only when all of them are known and their values parse. Nothing is executed beyond parsing.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The binaries the documentation shows.
const BINARIES: [&str; 3] = ["glad", "glad-collect", "glad-train"];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The path of a workspace binary: `glad` is this package's, the other two are built beside it by
/// `cargo test --workspace`.
fn binary_file(name: &str) -> PathBuf {
    let glad = PathBuf::from(env!("CARGO_BIN_EXE_glad"));
    let path = glad.with_file_name(name);
    assert!(
        path.exists(),
        "{} is missing: run `cargo test --workspace` (or `cargo build --workspace`) so that all three binaries are built",
        path.display()
    );
    path
}

/// The Markdown files whose command lines are checked.
fn documents() -> Vec<PathBuf> {
    let mut files = vec![root().join("README.md"), root().join("CONTRIBUTING.md")];
    let mut stack = vec![root().join("docs")];
    while let Some(dir) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for entry in entries {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "md") {
                files.push(path);
            }
        }
    }
    files.sort();
    files.into_iter().filter(|f| f.exists()).collect()
}

/// One command line found in a document, with where it was found.
#[derive(Debug)]
struct Shown {
    file: PathBuf,
    line: usize,
    text: String,
}

/// The shell lines of a document: the lines of its `sh`/`bash` blocks (continuations joined) and
/// the `sh -c` strings of its `yaml` blocks, each with its line number.
fn shell_lines(file: &Path) -> Vec<Shown> {
    let text = std::fs::read_to_string(file).unwrap();
    let mut shown = Vec::new();
    let mut fence: Option<String> = None;
    let mut pending: Option<(usize, String)> = None;
    for (i, raw) in text.lines().enumerate() {
        let line_no = i + 1;
        let trimmed = raw.trim_start();
        if let Some(rest) = trimmed.strip_prefix("```") {
            fence = match fence {
                None => Some(rest.trim().to_lowercase()),
                Some(_) => None,
            };
            continue;
        }
        let Some(lang) = fence.as_deref() else {
            continue;
        };
        match lang {
            "sh" | "bash" | "shell" => {
                let (start, mut joined) = pending.take().unwrap_or((line_no, String::new()));
                let body = strip_comment(raw);
                if let Some(head) = body.trim_end().strip_suffix('\\') {
                    joined.push_str(head);
                    joined.push(' ');
                    pending = Some((start, joined));
                } else {
                    joined.push_str(&body);
                    shown.push(Shown {
                        file: file.to_path_buf(),
                        line: start,
                        text: joined,
                    });
                }
            }
            "yaml" | "yml" => {
                if let Some(at) = raw.find("\"-c\", \"") {
                    let rest = &raw[at + "\"-c\", \"".len()..];
                    if let Some(end) = rest.find('"') {
                        shown.push(Shown {
                            file: file.to_path_buf(),
                            line: line_no,
                            text: rest[..end].to_string(),
                        });
                    }
                }
            }
            _ => {}
        }
    }
    shown
}

/// The line without a trailing `# comment` (a `#` at the start or after whitespace, outside quotes).
fn strip_comment(line: &str) -> String {
    let mut quote: Option<char> = None;
    let mut previous = ' ';
    for (at, c) in line.char_indices() {
        match quote {
            Some(q) if c == q => quote = None,
            Some(_) => {}
            None if c == '\'' || c == '"' => quote = Some(c),
            None if c == '#' && previous.is_whitespace() => return line[..at].to_string(),
            None => {}
        }
        previous = c;
    }
    line.to_string()
}

/// Shell words of one simple command, with quotes removed and variables read as `0`.
fn words(command: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut word = String::new();
    let mut in_word = false;
    let mut quote: Option<char> = None;
    let mut chars = command.chars().peekable();
    while let Some(c) = chars.next() {
        match (quote, c) {
            (Some(q), c) if c == q => quote = None,
            (None, '\'' | '"') => {
                quote = Some(c);
                in_word = true;
            }
            (q, '$') if q != Some('\'') => {
                // ${NAME} or $NAME: an index or a path component in the recipes; 0 parses as both.
                if chars.peek() == Some(&'{') {
                    for d in chars.by_ref() {
                        if d == '}' {
                            break;
                        }
                    }
                } else {
                    while chars
                        .peek()
                        .is_some_and(|d| d.is_ascii_alphanumeric() || *d == '_')
                    {
                        chars.next();
                    }
                }
                word.push('0');
                in_word = true;
            }
            (None, c) if c.is_whitespace() => {
                if in_word {
                    out.push(std::mem::take(&mut word));
                    in_word = false;
                }
            }
            (_, c) => {
                word.push(c);
                in_word = true;
            }
        }
    }
    if in_word {
        out.push(word);
    }
    out
}

/// The invocations of the three binaries in one shell line: (binary, arguments).
fn invocations(line: &str) -> Vec<(&'static str, Vec<String>)> {
    let mut found = Vec::new();
    let separated = strip_comment(line)
        .replace("&&", "\n")
        .replace("||", "\n")
        .replace([';', '|'], "\n");
    for segment in separated.lines() {
        let mut tokens = words(segment).into_iter().peekable();
        // Leading assignments (GLAD_DEVICE=tch) and a `time`, `exec` or `nohup` prefix.
        while tokens.peek().is_some_and(|t| {
            matches!(t.as_str(), "time" | "exec" | "nohup")
                || t.split_once('=').is_some_and(|(name, _)| {
                    !name.is_empty() && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
                })
        }) {
            tokens.next();
        }
        let Some(program) = tokens.next() else {
            continue;
        };
        let base = program.rsplit('/').next().unwrap_or(&program).to_string();
        let Some(binary) = BINARIES.iter().find(|b| **b == base) else {
            continue;
        };
        let mut args = Vec::new();
        while let Some(t) = tokens.next() {
            if matches!(t.as_str(), ">" | ">>" | "<" | "2>" | "2>>" | "&>") {
                tokens.next();
                continue;
            }
            if t.starts_with('>')
                || t.starts_with('<')
                || t.starts_with("2>")
                || t.starts_with("&>")
            {
                continue;
            }
            if t == "&" {
                break;
            }
            args.push(t);
        }
        found.push((*binary, args));
    }
    found
}

/// Runs one invocation through its binary's parser; the error text when it is refused.
fn parse(binary: &str, args: &[String]) -> Result<(), String> {
    let out = Command::new(binary_file(binary))
        .args(args)
        .arg("--help")
        .current_dir(root())
        .output()
        .expect("run the binary");
    if out.status.success() {
        Ok(())
    } else {
        Err(String::from_utf8_lossy(&out.stderr).trim().to_string())
    }
}

#[test]
fn every_documented_command_line_parses() {
    let docs = documents();
    assert!(
        docs.iter().any(|d| d.ends_with("README.md")),
        "README.md not found"
    );
    let mut checked = 0;
    let mut failures = Vec::new();
    for doc in &docs {
        for shown in shell_lines(doc) {
            for (binary, args) in invocations(&shown.text) {
                checked += 1;
                if let Err(e) = parse(binary, &args) {
                    failures.push(format!(
                        "{}:{}: `{binary} {}`: {e}",
                        shown.file.strip_prefix(root()).unwrap().display(),
                        shown.line,
                        args.join(" ")
                    ));
                }
            }
        }
    }
    assert!(
        checked >= 20,
        "only {checked} command lines found in {} documents: the extraction is broken",
        docs.len()
    );
    assert!(
        failures.is_empty(),
        "{} of {checked} documented command lines are refused by their binary:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn a_renamed_flag_or_subcommand_is_caught() {
    // The check itself must be able to fail: what the docs test would see after a rename.
    for line in [
        "glad map --no-such-flag",
        "glad-collect no-such-subcommand datasets/quick.h5",
        "GLAD_DEVICE=tch glad-train curves --features f.h5 --sixths not-a-number",
    ] {
        let calls = invocations(line);
        assert_eq!(calls.len(), 1, "{line}");
        let (binary, args) = &calls[0];
        assert!(parse(binary, args).is_err(), "`{line}` was accepted");
    }
    for line in [
        "glad map --json",
        "glad-collect stats datasets/quick.h5 --json",
    ] {
        let (binary, args) = &invocations(line)[0];
        assert_eq!(parse(binary, args), Ok(()), "`{line}`");
    }
}

#[test]
fn the_extraction_reads_shell_as_the_docs_write_it() {
    let calls = invocations(
        ". scripts/tch-env.sh && GLAD_DEVICE=tch target/release/glad-train pretrain --data 'a b.h5' --out ${RUN}/p > log.txt 2>&1 # note",
    );
    assert_eq!(calls.len(), 1);
    assert_eq!(calls[0].0, "glad-train");
    assert_eq!(calls[0].1, ["pretrain", "--data", "a b.h5", "--out", "0/p"]);
    assert_eq!(strip_comment("glad map # the summary"), "glad map ");
    assert_eq!(
        strip_comment("echo '#not a comment'"),
        "echo '#not a comment'"
    );
    let piped = invocations("glad-collect config --preset paper | head -3; glad map");
    assert_eq!(piped.len(), 2);
    assert_eq!(piped[0].1, ["config", "--preset", "paper"]);
}
