//! Running the `vmitune` binary from the crate root under a timeout.
#![allow(dead_code)]

use std::ffi::OsStr;
use std::io::Read;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The binary under test.
pub const BIN: &str = env!("CARGO_BIN_EXE_vmitune");

/// The crate root, where the binary runs (so that `problems/…` paths resolve).
pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// A copy of the shipped problem file `problem` (a path under the repository) without
/// its `grasp` section, written to `dir` as `name`; its path.
pub fn without_grasp(dir: &super::tempdir::TempDir, problem: &str, name: &str) -> String {
    let text = std::fs::read_to_string(root().join(problem)).unwrap();
    let mut file: serde_json::Value = serde_json::from_str(&text).unwrap();
    file.as_object_mut().unwrap().remove("grasp");
    dir.write(name, &file.to_string())
}

/// What one run of the binary did.
#[derive(Debug)]
pub struct Run {
    /// Exit code (`None`: killed by a signal).
    pub code: Option<i32>,
    pub stdout: String,
    pub stderr: String,
    pub elapsed: Duration,
}

/// Runs the binary with `args` from the crate root, with stdin closed; kills it and
/// fails the test if it is still running after `timeout`.
pub fn run_with_timeout<S: AsRef<OsStr> + std::fmt::Debug>(args: &[S], timeout: Duration) -> Run {
    let start = Instant::now();
    let mut child = Command::new(BIN)
        .args(args)
        .current_dir(root())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary starts");
    // Drain both pipes while waiting, so a chatty run cannot block on a full pipe.
    let drain = |mut r: Box<dyn Read + Send>| {
        std::thread::spawn(move || {
            let mut b = Vec::new();
            let _ = r.read_to_end(&mut b);
            String::from_utf8_lossy(&b).into_owned()
        })
    };
    let t_out = drain(Box::new(child.stdout.take().unwrap()));
    let t_err = drain(Box::new(child.stderr.take().unwrap()));
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait on the binary") {
            break s;
        }
        if start.elapsed() > timeout {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{args:?}: still running after {timeout:?}; killed");
        }
        std::thread::sleep(Duration::from_millis(2));
    };
    let elapsed = start.elapsed();
    Run {
        code: status.code(),
        stdout: t_out.join().unwrap(),
        stderr: t_err.join().unwrap(),
        elapsed,
    }
}

/// Longest any single test run of the binary may take before it is killed (a bound
/// against hangs, not a timing target).
pub const DEFAULT_TIMEOUT: Duration = Duration::from_secs(600);

/// Runs the binary from the crate root under [`DEFAULT_TIMEOUT`]: (exit code, or −1 if
/// killed by a signal; stdout; stderr).
pub fn vmitune(args: &[&str]) -> (i32, String, String) {
    let r = run_with_timeout(args, DEFAULT_TIMEOUT);
    (r.code.unwrap_or(-1), r.stdout, r.stderr)
}

/// Runs the binary, which must exit 0, and parses its stdout as JSON.
pub fn json_of(args: &[&str]) -> serde_json::Value {
    let (code, out, err) = vmitune(args);
    assert_eq!(code, 0, "{args:?}: {err}");
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("{args:?}: {e}\n{out}"))
}

/// The value at a dotted `path` (`first_contact.e_r`) of a JSON report; panics naming the
/// missing key.
pub fn at<'a>(v: &'a serde_json::Value, path: &str) -> &'a serde_json::Value {
    path.split('.').fold(v, |v, k| {
        v.get(k)
            .unwrap_or_else(|| panic!("missing key {path} (at {k}) in {v}"))
    })
}

/// The number at a dotted `path` of a JSON report; panics if it is not one.
pub fn num(v: &serde_json::Value, path: &str) -> f64 {
    at(v, path)
        .as_f64()
        .unwrap_or_else(|| panic!("{path} is not a number: {}", at(v, path)))
}
