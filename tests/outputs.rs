//! Where the reports go: no output over an input, another output, a device or a FIFO's
//! place; no symbolic link followed at a temporary name; a closed pipe is not an error.
//! Every output flag (`--output`, `--html`, `--trace`, `plot --out`, `validate --output`)
//! goes through the same writer, `vmitune::output::write_atomic`.

mod common;
use common::cli::{BIN, root, vmitune};
use common::tempdir::TempDir;

use std::io::Read;
use std::path::Path;
use std::process::{Command, Stdio};

const FIG5: &str = "problems/paper-fig5.json";

/// A quick recommend (seconds) on the shipped small problem.
fn recommend_args<'a>(problem: &'a str, rest: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec![
        "recommend",
        "--problem",
        problem,
        "--grid",
        "6",
        "--samples",
        "0",
        "--quiet",
    ];
    a.extend_from_slice(rest);
    a
}

fn file_type(p: &str) -> std::fs::FileType {
    std::fs::symlink_metadata(p).unwrap().file_type()
}

/// The files of a directory, sorted.
fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn an_output_over_the_problem_file_is_refused_by_identity() {
    let dir = TempDir::new("clobber");
    let text = std::fs::read_to_string(root().join("problems/cubesat-12kg.json")).unwrap();
    let input = dir.write("in.json", &text);
    let dotted = format!("{}/./in.json", dir.0.display());
    let linked = dir.path("link.json");
    std::os::unix::fs::symlink(&input, &linked).unwrap();
    let hard = dir.path("hard.json");
    std::fs::hard_link(&input, &hard).unwrap();
    for out in [&input, &dotted, &linked, &hard] {
        for flag in ["--output", "--html"] {
            let (code, stdout, stderr) = vmitune(&recommend_args(&input, &[flag, out]));
            assert_eq!(code, 2, "{flag} {out}: {stderr}");
            assert!(stdout.is_empty());
            assert!(
                stderr.contains(&format!("{flag} and --problem name the same file")),
                "{stderr}"
            );
            assert_eq!(stderr.lines().count(), 1, "{stderr}");
        }
    }
    assert_eq!(std::fs::read_to_string(&input).unwrap(), text);
    assert!(file_type(&linked).is_symlink());
}

#[test]
fn two_outputs_to_one_file_are_refused() {
    let dir = TempDir::new("twoout");
    let x = dir.path("x");
    let x2 = format!(
        "{}/../{}/x",
        dir.0.display(),
        dir.0.file_name().unwrap().to_string_lossy()
    );
    // Neither exists yet: compared by directory and name.
    let (code, _, stderr) = vmitune(&recommend_args(FIG5, &["--output", &x, "--html", &x2]));
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("--html and --output name the same file"),
        "{stderr}"
    );
    assert!(!Path::new(&x).exists(), "nothing is written");
    // An existing file too.
    dir.write("x", "old");
    let (code, _, stderr) = vmitune(&recommend_args(FIG5, &["--output", &x, "--html", &x]));
    assert_eq!(code, 2, "{stderr}");
    assert_eq!(std::fs::read_to_string(&x).unwrap(), "old");
    // validate reads a report back: writing over it is refused too.
    let report = dir.path("r.json");
    assert_eq!(vmitune(&recommend_args(FIG5, &["--output", &report])).0, 0);
    let (code, _, stderr) = vmitune(&[
        "validate",
        "--report",
        &report,
        "--output",
        &report,
        "--samples",
        "3",
        "--quiet",
    ]);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("--output and --report name the same file"),
        "{stderr}"
    );
    // simulate's trace over its problem file.
    let input = dir.write(
        "p.json",
        &std::fs::read_to_string(root().join(FIG5)).unwrap(),
    );
    let (code, _, stderr) = vmitune(&["simulate", "--problem", &input, "--trace", &input]);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("--trace and --problem name the same file"),
        "{stderr}"
    );
}

#[test]
fn distinct_outputs_are_written_and_no_temporary_file_is_left() {
    let dir = TempDir::new("distinct");
    let json = dir.path("r.json");
    let html = dir.path("r.html");
    let (code, _, stderr) = vmitune(&recommend_args(FIG5, &["--output", &json, "--html", &html]));
    assert_eq!(code, 0, "{stderr}");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(report["schema"], "vmitune.recommend/1");
    assert!(
        std::fs::read_to_string(&html)
            .unwrap()
            .starts_with("<!DOCTYPE html>")
    );
    assert_eq!(listing(&dir.0), ["r.html", "r.json"]);
}

#[test]
fn a_symlink_planted_at_a_guessable_temporary_name_is_not_followed() {
    let dir = TempDir::new("planted");
    let victim = dir.write("victim", "precious");
    // The old writer used DIR/.NAME.tmp-PID; plant links for the PIDs the child will
    // most likely get, and for the name without a PID.
    let me = std::process::id();
    let mut planted = vec![dir.path(".out.svg.tmp")];
    planted.extend((me..me + 3000).map(|p| dir.path(&format!(".out.svg.tmp-{p}"))));
    for p in &planted {
        std::os::unix::fs::symlink(&victim, p).unwrap();
    }
    let out = dir.path("out.svg");
    let (code, _, stderr) = vmitune(&["plot", "fig5", "--out", &out]);
    assert_eq!(code, 0, "{stderr}");
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
    assert!(std::fs::read_to_string(&out).unwrap().contains("<svg"));
    // Only the planted links, the victim and the output: no temporary file left.
    assert_eq!(listing(&dir.0).len(), planted.len() + 2);
}

#[test]
fn a_dangling_symlink_at_the_output_is_replaced_not_followed() {
    let dir = TempDir::new("dangling");
    let victim = dir.path("never-created");
    let out = dir.path("out.svg");
    std::os::unix::fs::symlink(&victim, &out).unwrap();
    let (code, _, stderr) = vmitune(&["plot", "fig5", "--out", &out]);
    assert_eq!(code, 0, "{stderr}");
    assert!(!Path::new(&victim).exists());
    assert!(file_type(&out).is_file());
}

#[test]
fn a_symlink_to_a_file_keeps_the_link_and_the_file_keeps_its_permissions() {
    use std::os::unix::fs::PermissionsExt;
    let dir = TempDir::new("linked");
    let real = dir.write("real.svg", "old");
    std::fs::set_permissions(&real, std::fs::Permissions::from_mode(0o640)).unwrap();
    let link = dir.path("link.svg");
    std::os::unix::fs::symlink(&real, &link).unwrap();
    let (code, _, stderr) = vmitune(&["plot", "fig5", "--out", &link]);
    assert_eq!(code, 0, "{stderr}");
    assert!(file_type(&link).is_symlink());
    assert!(std::fs::read_to_string(&real).unwrap().contains("<svg"));
    let mode = std::fs::metadata(&real).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode, 0o640);
}

/// A FIFO made in a temp directory (`mkfifo`: skipped where it is not available).
fn fifo(dir: &TempDir) -> Option<String> {
    let p = dir.path("pipe");
    let made = Command::new("mkfifo").arg(&p).status();
    if made.is_ok_and(|s| s.success()) {
        Some(p)
    } else {
        eprintln!("skipped: mkfifo is not available");
        None
    }
}

#[test]
fn a_fifo_is_written_in_place() {
    let dir = TempDir::new("fifo");
    let Some(fifo) = fifo(&dir) else {
        return;
    };
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || {
            let mut s = String::new();
            std::fs::File::open(&fifo)
                .unwrap()
                .read_to_string(&mut s)
                .unwrap();
            s
        })
    };
    let (code, _, stderr) = vmitune(&["plot", "fig5", "--out", &fifo]);
    assert_eq!(code, 0, "{stderr}");
    let got = reader.join().unwrap();
    assert!(
        got.starts_with("<svg") && got.trim_end().ends_with("</svg>"),
        "{got:.80}"
    );
    assert!(std::os::unix::fs::FileTypeExt::is_fifo(&file_type(&fifo)));
}

/// A character device made in a temp directory (`mknod`, root only: skipped otherwise).
fn device(dir: &TempDir, name: &str, major: u32, minor: u32) -> Option<String> {
    let p = dir.path(name);
    let made = Command::new("mknod")
        .args([&p, "c", &major.to_string(), &minor.to_string()])
        .stderr(Stdio::null())
        .status();
    if made.is_ok_and(|s| s.success()) {
        Some(p)
    } else {
        eprintln!("skipped: mknod is not permitted here");
        None
    }
}

#[test]
fn devices_are_written_in_place_and_a_full_one_is_an_error() {
    let dir = TempDir::new("devices");
    let Some(null) = device(&dir, "null", 1, 3) else {
        return;
    };
    let Some(full) = device(&dir, "full", 1, 7) else {
        return;
    };
    let is_char = |p: &str| std::os::unix::fs::FileTypeExt::is_char_device(&file_type(p));
    // Two outputs to one device are not a clobbered file.
    let (code, _, stderr) = vmitune(&recommend_args(FIG5, &["--output", &null, "--html", &null]));
    assert_eq!(code, 0, "{stderr}");
    assert!(is_char(&null));
    for args in [
        recommend_args(FIG5, &["--output", &full]),
        vec!["plot", "fig5", "--out", &full],
        vec!["simulate", "--problem", FIG5, "--trace", &full],
    ] {
        let (code, _, stderr) = vmitune(&args);
        assert_eq!(code, 2, "{args:?}: {stderr}");
        assert_eq!(
            stderr.trim_end(),
            format!("vmitune: cannot write {full}: No space left on device (os error 28)"),
        );
        assert!(
            is_char(&full),
            "{args:?} left the device a {:?}",
            file_type(&full)
        );
    }
    assert_eq!(listing(&dir.0), ["full", "null"]);
}

#[test]
fn a_missing_directory_is_named() {
    let dir = TempDir::new("nodir");
    let out = dir.path("missing/out.svg");
    let (code, _, stderr) = vmitune(&["plot", "fig5", "--out", &out]);
    assert_eq!(code, 2);
    assert_eq!(
        stderr.trim_end(),
        format!("vmitune: cannot write {out}: No such file or directory (os error 2)")
    );
}

#[test]
fn a_closed_pipe_ends_quietly_with_success() {
    // A long CSV, so that the writes meet the closed pipe whatever the timing.
    let mut child = Command::new(BIN)
        .args([
            "sweep",
            "--problem",
            FIG5,
            "--param",
            "all",
            "--scale",
            "--from",
            "0.5",
            "--to",
            "5",
            "--steps",
            "20000",
            "--csv",
            "--quiet",
        ])
        .current_dir(root())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = [0u8; 16];
    child
        .stdout
        .as_mut()
        .unwrap()
        .read_exact(&mut first)
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert_eq!(String::from_utf8_lossy(&out.stderr), "");
}

#[test]
fn a_full_stdout_is_an_error_of_one_line() {
    let full = std::fs::OpenOptions::new().write(true).open("/dev/full");
    let Ok(full) = full else {
        eprintln!("skipped: no /dev/full");
        return;
    };
    let out = Command::new(BIN)
        .args(["simulate", "--problem", FIG5, "--json"])
        .current_dir(root())
        .stdin(Stdio::null())
        .stdout(full)
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(
        String::from_utf8_lossy(&out.stderr),
        "vmitune: cannot write standard output: No space left on device (os error 28)\n"
    );
}

/// `--trace /dev/stdout > run.txt` wrote the trace into a new file renamed over run.txt,
/// so the summary printed to standard output went to the unlinked old file and was lost;
/// `--trace /dev/stderr 2>> log` replaced the log. The process's own streams are written
/// through the streams: both texts arrive, the log keeps its first line.
#[test]
fn an_output_to_the_process_own_stream_goes_through_the_stream() {
    let dir = TempDir::new("own-stream");
    let out = dir.path("run.txt");
    let status = Command::new(BIN)
        .current_dir(root())
        .args(["simulate", "--problem", FIG5, "--trace", "/dev/stdout"])
        .stdout(std::fs::File::create(&out).unwrap())
        .status()
        .unwrap();
    assert!(status.success());
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.contains("scenario"), "summary lost:\n{text}");
    assert!(
        text.contains("t,x_h,x_t,v_h,v_t,force,in_contact"),
        "trace lost"
    );

    let log = dir.write("log", "first line\n");
    let status = Command::new(BIN)
        .current_dir(root())
        .args(["simulate", "--problem", FIG5, "--trace", "/dev/stderr"])
        .stdout(Stdio::null())
        .stderr(std::fs::OpenOptions::new().append(true).open(&log).unwrap())
        .status()
        .unwrap();
    assert!(status.success());
    let text = std::fs::read_to_string(&log).unwrap();
    assert!(
        text.starts_with("first line\nt,x_h,"),
        "log clobbered:\n{text}"
    );
    // Only the log and the run remain: no temporary file was left beside them.
    assert_eq!(listing(&dir.0), ["log", "run.txt"]);
}

/// A file output that is a pipe whose reader has gone (`--trace >(head -1)`,
/// `--out /dev/stdout | head -1`) ends quietly with success too, as stdout does.
#[test]
fn a_closed_pipe_behind_a_file_output_ends_quietly_with_success() {
    let dir = TempDir::new("closed-fifo");
    let Some(fifo) = fifo(&dir) else {
        return;
    };
    // A trace far larger than a pipe's buffer: its writes meet the closed reader.
    let trace = [
        "simulate",
        "--problem",
        FIG5,
        "--trace-step",
        "1e-5",
        "--trace",
    ];
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || {
            let mut first = [0u8; 16];
            std::fs::File::open(&fifo)
                .unwrap()
                .read_exact(&mut first)
                .unwrap();
        })
    };
    let (code, _, stderr) = vmitune(&[&trace[..], &[&fifo]].concat());
    reader.join().unwrap();
    assert_eq!(code, 0, "{stderr}");
    assert_eq!(stderr, "");
    // The process's own stdout named as the file.
    let mut child = Command::new(BIN)
        .args([&trace[..], &["/dev/stdout"]].concat())
        .current_dir(root())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = [0u8; 16];
    (child.stdout.as_mut().unwrap())
        .read_exact(&mut first)
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert_eq!(String::from_utf8_lossy(&out.stderr), "");
}
