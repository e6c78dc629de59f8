//! The documentation, checked: README.md and docs/*.md.
//!
//! Every ```console block is run. A line `$ CMD` is run by `sh -c CMD`, with `vmitune` the
//! binary under test first on `PATH`; the lines after it, up to the next `$ ` line or the
//! end of the block, are what it prints (stdout, then stderr). A line `? N` right after the
//! command gives its exit code (default 0). In the shown output `[..]` stands for any text
//! within a line and a line `...` for any number of lines, for what genuinely varies (a
//! timing, a temporary path). The commands of one block share a scratch directory (so a
//! report written by one is read by the next) in which `problems/` is the shipped one and
//! `HOME` points, so nothing is written outside it; `LC_ALL=C` keeps `ls` and the like
//! the same on every machine.
//!
//! `DOCS_BLESS=1 cargo test --release --test docs` rewrites the shown outputs and exit
//! codes from real runs (then put back any wildcard a run needs and review the diff).
//!
//! The other tests keep commands from escaping that check (no `vmitune` line in another
//! kind of block, no inline `vmitune …` that no console block runs), keep numbers in the
//! prose beside a command inside its shown output, hold the README's library snippet to
//! the test below that runs it, hold the Quick start's test command to .ci/run, and check
//! the relative links and that no issue numbers are quoted.

use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// README.md and every docs/*.md, sorted.
fn doc_files() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(root().join("docs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "md"))
        .collect();
    v.sort();
    v.insert(0, root().join("README.md"));
    v
}

fn name(p: &Path) -> String {
    p.strip_prefix(root()).unwrap().display().to_string()
}

/// One fenced block: its info string, the 0-based line of its opening fence and its lines.
struct Block {
    lang: String,
    fence: usize,
    body: Vec<String>,
}

/// The fenced blocks of a Markdown text, and the lines outside them (`None` inside).
fn blocks(text: &str) -> (Vec<Block>, Vec<Option<String>>) {
    let mut out = Vec::new();
    let mut prose = Vec::new();
    let mut open: Option<Block> = None;
    for (i, line) in text.lines().enumerate() {
        let fence = line.trim_start().starts_with("```");
        match open.take() {
            None if fence => {
                open = Some(Block {
                    lang: line.trim_start()[3..].trim().to_string(),
                    fence: i,
                    body: Vec::new(),
                });
                prose.push(None);
            }
            None => prose.push(Some(line.to_string())),
            Some(b) if fence => {
                out.push(b);
                prose.push(None);
            }
            Some(mut b) => {
                b.body.push(line.to_string());
                open = Some(b);
                prose.push(None);
            }
        }
    }
    assert!(open.is_none(), "a fenced block is not closed");
    (out, prose)
}

/// One command of a console block and what the text says it prints.
struct Step {
    cmd: String,
    code: i32,
    shown: Vec<String>,
}

fn steps(b: &Block) -> Vec<Step> {
    let mut v: Vec<Step> = Vec::new();
    for line in &b.body {
        if let Some(cmd) = line.strip_prefix("$ ") {
            v.push(Step {
                cmd: cmd.to_string(),
                code: 0,
                shown: Vec::new(),
            });
            continue;
        }
        let s = v.last_mut().unwrap_or_else(|| {
            panic!(
                "console block at line {}: output before a `$ ` line",
                b.fence + 1
            )
        });
        match line.strip_prefix("? ") {
            Some(code) if s.shown.is_empty() && s.code == 0 => {
                s.code = code.parse().expect("`? N` with N an exit code")
            }
            _ => s.shown.push(line.clone()),
        }
    }
    v
}

/// Whether `line` matches `pattern`, in which `[..]` stands for any text.
fn line_matches(pattern: &str, line: &str) -> bool {
    let parts: Vec<&str> = pattern.split("[..]").collect();
    if parts.len() == 1 {
        return pattern == line;
    }
    let (first, last) = (parts[0], parts[parts.len() - 1]);
    if !line.starts_with(first) || line.len() < first.len() + last.len() || !line.ends_with(last) {
        return false;
    }
    let mut rest = &line[first.len()..line.len() - last.len()];
    for part in &parts[1..parts.len() - 1] {
        match rest.find(part) {
            Some(i) => rest = &rest[i + part.len()..],
            None => return false,
        }
    }
    true
}

/// Whether `lines` match `shown`, in which a line `...` stands for any number of lines.
fn output_matches(shown: &[String], lines: &[String]) -> bool {
    match shown.split_first() {
        None => lines.is_empty(),
        Some((p, rest)) if p == "..." => {
            (0..=lines.len()).any(|k| output_matches(rest, &lines[k..]))
        }
        Some((p, rest)) => lines
            .split_first()
            .is_some_and(|(l, more)| line_matches(p, l) && output_matches(rest, more)),
    }
}

/// What a command did: its exit code and its stdout then stderr, as lines.
struct Ran {
    code: i32,
    lines: Vec<String>,
}

/// Runs the steps of one console block in a fresh scratch directory.
fn run_block(steps: &[Step]) -> Vec<Ran> {
    let dir = tempfile::tempdir().unwrap();
    std::os::unix::fs::symlink(root().join("problems"), dir.path().join("problems")).unwrap();
    let bin = Path::new(env!("CARGO_BIN_EXE_vmitune")).parent().unwrap();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    steps
        .iter()
        .map(|s| {
            let o = Command::new("sh")
                .arg("-c")
                .arg(&s.cmd)
                .current_dir(dir.path())
                .env("PATH", &path)
                .env("HOME", dir.path())
                .env("LC_ALL", "C")
                .stdin(Stdio::null())
                .output()
                .unwrap();
            let text = String::from_utf8_lossy(&o.stdout).into_owned()
                + &String::from_utf8_lossy(&o.stderr);
            Ran {
                code: o.status.code().unwrap_or(-1),
                lines: text.lines().map(str::to_string).collect(),
            }
        })
        .collect()
}

/// The console blocks of every file, run; with `DOCS_BLESS` set, the shown outputs are
/// rewritten from the runs.
#[test]
fn every_console_block_prints_what_it_shows() {
    let start = Instant::now();
    let bless = std::env::var_os("DOCS_BLESS").is_some();
    let mut failures = Vec::new();
    let mut commands = 0;
    for file in doc_files() {
        let text = std::fs::read_to_string(&file).unwrap();
        let (bs, _) = blocks(&text);
        let console: Vec<(&Block, Vec<Step>)> = bs
            .iter()
            .filter(|b| b.lang == "console")
            .map(|b| (b, steps(b)))
            .collect();
        let runs: Vec<Vec<Ran>> = console.par_iter().map(|(_, s)| run_block(s)).collect();
        let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
        // Rewrite from the last block up, so earlier line numbers stay valid.
        for ((b, ss), rs) in console.iter().zip(&runs).rev() {
            let mut body = Vec::new();
            for (s, r) in ss.iter().zip(rs) {
                commands += 1;
                if r.code != s.code || !output_matches(&s.shown, &r.lines) {
                    failures.push(format!(
                        "{}:{}: $ {}\n--- shown (exit {})\n{}\n--- printed (exit {})\n{}\n",
                        name(&file),
                        b.fence + 1,
                        s.cmd,
                        s.code,
                        s.shown.join("\n"),
                        r.code,
                        r.lines.join("\n")
                    ));
                }
                body.push(format!("$ {}", s.cmd));
                if r.code != 0 {
                    body.push(format!("? {}", r.code));
                }
                if output_matches(&s.shown, &r.lines) {
                    body.extend(s.shown.iter().cloned());
                } else {
                    body.extend(r.lines.iter().cloned());
                }
            }
            lines.splice(b.fence + 1..b.fence + 1 + b.body.len(), body);
        }
        if bless {
            std::fs::write(&file, lines.join("\n") + "\n").unwrap();
        }
    }
    assert!(commands >= 10, "only {commands} commands found");
    println!("{commands} documented commands in {:?}", start.elapsed());
    assert!(
        bless || failures.is_empty(),
        "{} documented commands print something else:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// The inline code spans of a prose line.
fn inline_code(line: &str) -> Vec<&str> {
    line.split('`').skip(1).step_by(2).collect()
}

/// No command escapes the check above: a `vmitune` command line stands only in a console
/// block, and an inline `vmitune …` span in the prose is a command some console block runs.
#[test]
fn every_command_is_in_a_console_block() {
    let mut run = Vec::new();
    let mut all = Vec::new();
    for file in doc_files() {
        let text = std::fs::read_to_string(&file).unwrap();
        let (bs, prose) = blocks(&text);
        for b in &bs {
            if b.lang == "console" {
                run.extend(steps(b).into_iter().map(|s| s.cmd));
                continue;
            }
            for (i, l) in b.body.iter().enumerate() {
                let t = l.trim_start();
                assert!(
                    !((t.starts_with("vmitune ") && !t.starts_with("vmitune = "))
                        || t.starts_with("$ vmitune")),
                    "{}:{}: a command outside a console block, so never run: {l}",
                    name(&file),
                    b.fence + 2 + i
                );
            }
        }
        for (i, l) in prose.iter().enumerate() {
            for span in inline_code(l.as_deref().unwrap_or("")) {
                if span.starts_with("vmitune ") {
                    all.push((format!("{}:{}", name(&file), i + 1), span.to_string()));
                }
            }
        }
    }
    let unrun: Vec<String> = all
        .into_iter()
        .filter(|(_, span)| !run.iter().any(|c| c == span))
        .map(|(at, span)| format!("{at}: `{span}`"))
        .collect();
    assert!(
        unrun.is_empty(),
        "quoted as commands, but no console block runs them:\n{}",
        unrun.join("\n")
    );
}

/// The numbers of a text: runs of digits with their decimal point, sign and exponent.
fn numbers(text: &str) -> Vec<String> {
    let c: Vec<char> = text.chars().collect();
    let mut v = Vec::new();
    let mut i = 0;
    while i < c.len() {
        let starts = c[i].is_ascii_digit() && (i == 0 || !c[i - 1].is_alphanumeric());
        if !starts {
            i += 1;
            continue;
        }
        let mut j = i;
        while j < c.len()
            && (c[j].is_ascii_digit()
                || (c[j] == '.' && j + 1 < c.len() && c[j + 1].is_ascii_digit())
                || (c[j] == 'e'
                    && j + 1 < c.len()
                    && (c[j + 1].is_ascii_digit() || c[j + 1] == '-')))
        {
            j += 1;
            if c[j - 1] == 'e' && c[j] == '-' {
                j += 1;
            }
        }
        v.push(c[i..j].iter().collect());
        i = j;
    }
    v
}

/// A number in the paragraph just before or just after a console block is one the block
/// shows (a value quoted about a command is read off its output, not restated): numbers
/// with a decimal point or of two digits or more, as a single digit is a section, a figure
/// or a count.
#[test]
fn numbers_beside_a_command_are_in_its_output() {
    let mut failures = Vec::new();
    for file in doc_files() {
        let text = std::fs::read_to_string(&file).unwrap();
        let (bs, prose) = blocks(&text);
        let paragraph = |from: usize, step: isize| {
            let mut v = Vec::new();
            let mut i = from as isize;
            let inside = |i: isize| i >= 0 && (i as usize) < prose.len();
            while inside(i)
                && prose[i as usize]
                    .as_deref()
                    .is_some_and(|l| l.trim().is_empty())
            {
                i += step;
            }
            while inside(i) {
                match &prose[i as usize] {
                    Some(l) if !l.trim().is_empty() && !l.starts_with('#') => v.push(l.clone()),
                    _ => break,
                }
                i += step;
            }
            v.join(" ")
        };
        for b in bs.iter().filter(|b| b.lang == "console") {
            let shown = b.body.join("\n");
            let end = b.fence + b.body.len() + 1; // the closing fence
            let around = format!(
                "{} {}",
                if b.fence > 0 {
                    paragraph(b.fence - 1, -1)
                } else {
                    String::new()
                },
                paragraph(end + 1, 1)
            );
            for n in numbers(&around) {
                if (n.contains('.') || n.len() >= 2) && !shown.contains(&n) {
                    failures.push(format!("{}:{}: {n}", name(&file), b.fence + 1));
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "numbers in the prose beside a console block that its output does not show:\n{}",
        failures.join("\n")
    );
}

#[test]
fn readme_snippet() {
    use vmitune::{Scenario, SimulationSettings, simulate};

    // The paper's Figs. 5 and 6 case at A = 1 (problems/paper-fig5.json).
    let sim = simulate(&Scenario::paper_fig5(), &SimulationSettings::default()).unwrap();
    let first = &sim.contacts[0];
    println!(
        "e_R = {:.4} over {:.4} s",
        first.e_r.unwrap(),
        first.duration.unwrap()
    );
    assert!((first.e_r.unwrap() + 0.5677).abs() < 5e-5);
}

/// The README's ```rust block is the body of [`readme_snippet`] above, word for word, so
/// the code a reader copies is the code this file compiles and runs.
#[test]
fn the_readme_snippet_is_the_tested_one() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let (bs, _) = blocks(&readme);
    let rust: Vec<&Block> = bs.iter().filter(|b| b.lang == "rust").collect();
    assert_eq!(rust.len(), 1, "one ```rust block in README.md");
    let me = include_str!("docs.rs");
    let body: Vec<String> = me
        .lines()
        .skip_while(|l| *l != "fn readme_snippet() {")
        .skip(1)
        .take_while(|l| *l != "}")
        .map(|l| l.strip_prefix("    ").unwrap_or(l).to_string())
        .collect();
    assert!(!body.is_empty());
    assert_eq!(
        rust[0].body, body,
        "README.md's ```rust block and readme_snippet()"
    );
}

/// The Quick start holds exactly two commands: the main job on a shipped problem (a console
/// block, so it is run above) and the test command, which is the one .ci/run runs.
#[test]
fn the_quick_start_is_the_main_job_and_ci_s_test_command() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let section: String = readme
        .lines()
        .skip_while(|l| *l != "## Quick start")
        .skip(1)
        .take_while(|l| !l.starts_with("## "))
        .collect::<Vec<_>>()
        .join("\n");
    let (bs, _) = blocks(&section);
    let mut commands = Vec::new();
    for b in &bs {
        if b.lang == "console" {
            commands.extend(steps(b).into_iter().map(|s| s.cmd));
        } else {
            commands.extend(b.body.iter().filter(|l| !l.trim().is_empty()).cloned());
        }
    }
    assert_eq!(commands.len(), 2, "{commands:?}");
    let main = commands[0].strip_prefix("vmitune recommend --problem ");
    let file = main.unwrap_or_else(|| panic!("first: recommend on a problem: {}", commands[0]));
    assert!(
        file.starts_with("problems/") && root().join(file).is_file(),
        "{file}"
    );
    let ci = std::fs::read_to_string(root().join(".ci/run")).unwrap();
    let test = ci.lines().find(|l| l.starts_with("cargo test")).unwrap();
    assert_eq!(
        commands[1], test,
        "the Quick start's test command is .ci/run's"
    );
}

/// The anchors of a Markdown file's headings, as GitHub makes them.
fn anchors(text: &str) -> Vec<String> {
    let (_, prose) = blocks(text);
    prose
        .iter()
        .flatten()
        .filter(|l| l.starts_with('#'))
        .map(|l| {
            l.trim_start_matches('#')
                .trim()
                .to_lowercase()
                .chars()
                .filter_map(|c| match c {
                    ' ' => Some('-'),
                    c if c.is_alphanumeric() || c == '-' || c == '_' => Some(c),
                    _ => None,
                })
                .collect()
        })
        .collect()
}

/// Relative links point at files that exist, and at headings that exist in them.
#[test]
fn relative_links_resolve() {
    for file in doc_files() {
        let text = std::fs::read_to_string(&file).unwrap();
        let dir = file.parent().unwrap();
        for part in text.split("](").skip(1) {
            let target = part.split(')').next().unwrap();
            let (path, anchor) = target.split_once('#').unwrap_or((target, ""));
            if path.contains("://") {
                continue;
            }
            let to = if path.is_empty() {
                file.clone()
            } else {
                dir.join(path)
            };
            assert!(to.exists(), "{}: link to {target}", name(&file));
            if !anchor.is_empty() {
                let t = std::fs::read_to_string(&to).unwrap();
                assert!(
                    anchors(&t).iter().any(|a| a == anchor),
                    "{}: link to {target}: no such heading",
                    name(&file)
                );
            }
        }
    }
}

/// The documentation stands on its own: it quotes no issue numbers.
#[test]
fn no_issue_numbers() {
    for file in doc_files() {
        let text = std::fs::read_to_string(&file).unwrap().to_lowercase();
        for (i, line) in text.lines().enumerate() {
            let c: Vec<char> = line.chars().collect();
            for k in 0..c.len() {
                let hash = c[k] == '#' && c.get(k + 1).is_some_and(|d| d.is_ascii_digit());
                let word = line[line.char_indices().nth(k).unwrap().0..].starts_with("issue ")
                    && c.get(k + 6).is_some_and(|d| d.is_ascii_digit());
                assert!(
                    !(hash || word),
                    "{}:{}: an issue number: {line}",
                    name(&file),
                    i + 1
                );
            }
        }
    }
}
