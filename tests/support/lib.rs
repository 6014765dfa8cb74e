//! Support for the integration tests in `tests/`: they start the real binaries, as a user
//! would, and check what those print, write and exit with.

pub mod fuzz;
pub mod netns;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// The workspace root.
pub fn workspace() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The directory the test binary was built into (`target/debug`, `target/release`, ...): the
/// binaries under test are built there too, with the same profile.
fn profile_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test binary path");
    // target/<profile>/deps/<test>
    exe.parent()
        .and_then(Path::parent)
        .expect("test binary lives in target/<profile>/deps")
        .to_owned()
}

/// What `cargo test` sets for the package whose test runs (besides `CARGO`, which is kept).
const PACKAGE_VARIABLE_PREFIXES: [&str; 4] = [
    "CARGO_PKG_",
    "CARGO_MANIFEST_",
    "CARGO_CRATE_",
    "CARGO_BIN_",
];
const PACKAGE_VARIABLES: [&str; 4] = [
    "CARGO_PRIMARY_PACKAGE",
    "CARGO_TARGET_TMPDIR",
    "CARGO_RUSTC_CURRENT_DIR",
    "OUT_DIR",
];

/// Builds every binary of the workspace once per test process, in the tests' profile, with every
/// package's tests and examples, so that features resolve as `cargo test` (and CI's
/// `--all-targets` lint build) resolved them and the binaries reuse the dependencies already
/// built. The package variables `cargo test` gave this process are taken out of the build's
/// environment: ring's build script reruns when `CARGO_PKG_NAME` or `CARGO_MANIFEST_DIR`
/// changes, so with them a clean clone's first test rebuilt ring, rustls, zenoh and 12 of the
/// workspace's crates.
fn ensure_built() {
    static BUILT: OnceLock<()> = OnceLock::new();
    BUILT.get_or_init(|| {
        let profile = profile_dir()
            .file_name()
            .and_then(|n| n.to_str())
            .map(str::to_owned)
            .expect("profile directory name");
        let profile = if profile == "debug" {
            "dev".to_string()
        } else {
            profile
        };
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_string());
        let mut build = Command::new(cargo);
        for (name, _) in std::env::vars_os() {
            let name = name.to_string_lossy();
            let given_by_cargo_test = PACKAGE_VARIABLE_PREFIXES
                .iter()
                .any(|prefix| name.starts_with(prefix))
                || PACKAGE_VARIABLES.contains(&name.as_ref());
            if given_by_cargo_test {
                build.env_remove(name.as_ref());
            }
        }
        let status = build
            .current_dir(workspace())
            .args([
                "build",
                "--workspace",
                "--bins",
                "--tests",
                "--examples",
                "--profile",
                &profile,
            ])
            .status()
            .expect("cargo runs");
        assert!(status.success(), "building the binaries failed");
    });
}

/// Path of a workspace binary, built if need be.
pub fn bin(name: &str) -> PathBuf {
    ensure_built();
    let path = profile_dir().join(name);
    assert!(path.exists(), "{} was not built", path.display());
    path
}

/// The labels a run's recording holds, in order (a cut-short one read as far as it goes).
pub fn recorded_labels(path: &Path) -> Vec<seeker_frames::LabelFrame> {
    let (rec, _) = seeker_record::Recording::recover(path).expect("the recording reads back");
    rec.frames().expect("labels")
}

/// How long a test waits for something that takes a second on a quiet machine. Tests wait for
/// conditions, never for a fixed time: a slow or loaded machine only makes them take longer.
pub const PATIENCE: Duration = Duration::from_secs(60);

/// Polls `probe` until it gives `Ok`, and returns that. Past [`PATIENCE`] it panics, naming
/// `what` it waited for and the last thing `probe` saw.
pub fn await_condition<T>(what: &str, mut probe: impl FnMut() -> Result<T, String>) -> T {
    let until = Instant::now() + PATIENCE;
    loop {
        match probe() {
            Ok(v) => return v,
            Err(seen) if Instant::now() >= until => {
                panic!("waited {PATIENCE:?} for {what}; last saw: {seen}")
            }
            Err(_) => std::thread::sleep(Duration::from_millis(20)),
        }
    }
}

/// Labels a run still recording has written so far (0 before its first label).
pub fn labelled_so_far(path: &Path) -> usize {
    // Not `recorded_labels`: before the first label the recording has no channel yet.
    seeker_record::Recording::recover(path)
        .ok()
        .and_then(|(rec, _)| rec.frames::<seeker_frames::LabelFrame>().ok())
        .map_or(0, |labels| labels.len())
}

/// Waits until the recording at `path` holds at least `n` labels; returns how many it holds.
pub fn await_labels(path: &Path, n: usize) -> usize {
    await_condition(
        &format!("{n} labels in {}", path.display()),
        || match labelled_so_far(path) {
            k if k >= n => Ok(k),
            k => Err(format!("{k} labels")),
        },
    )
}

/// A count in a JSON report, which must be there.
pub fn count(v: &serde_json::Value, key: &str) -> u64 {
    v[key]
        .as_u64()
        .unwrap_or_else(|| panic!("lacks {key}: {v:#}"))
}

/// Runs `seeker` with `args` in `dir`.
pub fn seeker(dir: &Path, args: &[&str]) -> Output {
    Command::new(bin("seeker"))
        .current_dir(dir)
        .args(args)
        .output()
        .expect("seeker starts")
}

/// Makes `NAME` in `dir`: `seconds` of the `vision` world with its camera frames (what a replay
/// into the tracker needs), from `seed`; returns its path.
pub fn vision_recording(dir: &Path, name: &str, seed: u64, seconds: u32) -> PathBuf {
    let (seed, seconds) = (seed.to_string(), seconds.to_string());
    ok(&seeker(
        dir,
        &[
            "dataset",
            "--source",
            "vision",
            "--seed",
            &seed,
            "--seconds",
            &seconds,
            "--with-vision",
            "--out",
            name,
        ],
    ));
    dir.join(name)
}

/// A labelled recording of `seconds` of game from `source` ("sim" or "vision"), as
/// `seeker dataset` writes it, at `dir/name`.
pub fn dataset(dir: &Path, source: &str, seed: u64, seconds: u32, name: &str) -> PathBuf {
    let (seed, seconds) = (seed.to_string(), seconds.to_string());
    ok(&seeker(
        dir,
        &[
            "dataset",
            "--source",
            source,
            "--seed",
            &seed,
            "--seconds",
            &seconds,
            "--out",
            name,
        ],
    ));
    dir.join(name)
}

/// The process's stdout, asserting that it succeeded.
pub fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "exit {:?}\nstdout:\n{}\nstderr:\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The process's stderr, asserting that it failed cleanly: a non-zero exit, no panic.
pub fn failed(out: &Output) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        !out.status.success(),
        "expected a failure, got success:\n{stderr}"
    );
    assert_eq!(
        out.status.code(),
        Some(1),
        "expected exit code 1:\n{stderr}"
    );
    assert!(
        !stderr.contains("panicked"),
        "a panic, not an error:\n{stderr}"
    );
    stderr
}

/// The real RoboCup log the repository carries (`tests/data/ssl/README.md` says where it comes
/// from). Panics, naming the path, when it is missing: a test never skips for want of it.
pub fn real_log() -> PathBuf {
    let p = workspace().join("tests/data/ssl/robocup2022-kiks-vs-erforce-5s.log");
    assert!(
        p.is_file(),
        "the real SSL log {} is missing: it is part of the repository",
        p.display()
    );
    p
}

/// A file of the real labelled football data (`tests/data/real/`), asserting it is there.
pub fn real_data(name: &str) -> PathBuf {
    let p = workspace().join("tests/data/real").join(name);
    assert!(
        p.is_file(),
        "the real data {} is missing: it is part of the repository",
        p.display()
    );
    p
}

/// Starts the pipeline's supervisor from the workspace root (where its default config and
/// model live) with `args`; the caller waits.
pub fn supervisor(args: &[&str]) -> std::process::Child {
    supervisor_with_config(&workspace().join("deploy/pipeline.toml"), args)
}

/// [`supervisor`] with a config file of the test's own.
pub fn supervisor_with_config(config: &Path, args: &[&str]) -> std::process::Child {
    Command::new(bin("supervisor"))
        .current_dir(workspace())
        .arg("--config")
        .arg(config)
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("supervisor starts")
}

/// The JSON report a `--json` supervisor printed, asserting it succeeded.
pub fn report(child: std::process::Child) -> serde_json::Value {
    let out = child.wait_with_output().expect("supervisor ends");
    let stdout = ok(&out);
    serde_json::from_str(&stdout).unwrap_or_else(|e| {
        panic!(
            "no JSON report ({e}):\n{stdout}\n{}",
            String::from_utf8_lossy(&out.stderr)
        )
    })
}

/// Pids of a process's children (Linux).
pub fn children(pid: u32) -> Vec<(u32, String)> {
    let mut out = Vec::new();
    let Ok(tasks) = std::fs::read_dir(format!("/proc/{pid}/task")) else {
        return out;
    };
    for task in tasks.flatten() {
        let Ok(list) = std::fs::read_to_string(task.path().join("children")) else {
            continue;
        };
        for child in list
            .split_whitespace()
            .filter_map(|c| c.parse::<u32>().ok())
        {
            let name = std::fs::read_to_string(format!("/proc/{child}/comm")).unwrap_or_default();
            out.push((child, name.trim().to_string()));
        }
    }
    out
}

/// Files of the runs of supervisor `pid` still on the machine: its iceoryx2 shared memory and
/// its run directory (with iceoryx2's bookkeeping inside).
pub fn run_files(pid: u32) -> Vec<PathBuf> {
    let mut found = Vec::new();
    let scan = |dir: &Path, prefix: &str, found: &mut Vec<PathBuf>| {
        for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
            if e.file_name().to_string_lossy().starts_with(prefix) {
                found.push(e.path());
            }
        }
    };
    scan(Path::new("/dev/shm"), &format!("sk{pid}x"), &mut found);
    scan(
        &std::env::temp_dir(),
        &format!("seeker-run-{pid}x"),
        &mut found,
    );
    found
}

/// A supervisor run under test: its services can be found, signalled and watched being
/// restarted, and its report read at the end.
pub struct Run {
    child: std::process::Child,
    pub pid: u32,
}

impl Run {
    /// [`Run::start`] with the wake flags `wake` before `args`.
    pub fn start_with(wake: &[&str], args: &[&str], wait_for: &[&str]) -> Run {
        let all: Vec<&str> = wake.iter().chain(args).copied().collect();
        Run::start(&all, wait_for)
    }

    /// Starts `supervisor --json ARGS` and waits until every service in `wait_for` runs.
    pub fn start(args: &[&str], wait_for: &[&str]) -> Run {
        Run::start_config(&workspace().join("deploy/pipeline.toml"), args, wait_for)
    }

    /// [`Run::start`] with a config file of the test's own.
    pub fn start_config(config: &Path, args: &[&str], wait_for: &[&str]) -> Run {
        let mut all = args.to_vec();
        all.push("--json");
        let child = supervisor_with_config(config, &all);
        let run = Run {
            pid: child.id(),
            child,
        };
        await_condition(&format!("the pipeline to start {wait_for:?}"), || {
            let missing: Vec<&&str> = wait_for
                .iter()
                .filter(|n| run.pid_of(n).is_none())
                .collect();
            if missing.is_empty() {
                Ok(())
            } else {
                Err(format!("not running: {missing:?}"))
            }
        });
        run
    }

    pub fn pid_of(&self, service: &str) -> Option<u32> {
        // /proc's comm holds at most 15 characters.
        let comm: String = service.chars().take(15).collect();
        children(self.pid)
            .into_iter()
            .find(|(_, n)| *n == comm)
            .map(|(p, _)| p)
    }

    /// Sends `signal` to the service and returns its pid.
    pub fn signal(&self, service: &str, signal: i32) -> u32 {
        let pid = self
            .pid_of(service)
            .unwrap_or_else(|| panic!("{service} is not running"));
        // SAFETY: kill(2) of a process this run's supervisor started.
        unsafe { libc::kill(pid as i32, signal) };
        pid
    }

    /// Kills the service with SIGKILL and waits until its restart is running.
    pub fn kill_and_await_restart(&self, service: &str) {
        let old = self.signal(service, libc::SIGKILL);
        await_condition(&format!("{service}'s restart"), || {
            match self.pid_of(service) {
                Some(p) if p != old => Ok(()),
                seen => Err(format!("{service} pid {seen:?}, killed {old}")),
            }
        });
    }

    /// The bus of the run, as a service would be given it (prefix and root).
    pub fn bus(&self) -> (String, PathBuf) {
        let dir = std::fs::read_dir(std::env::temp_dir())
            .expect("temp dir")
            .flatten()
            .map(|e| e.path())
            .find(|p| {
                p.file_name()
                    .and_then(|n| n.to_str())
                    .is_some_and(|n| n.starts_with(&format!("seeker-run-{}x", self.pid)))
            })
            .expect("the run's directory");
        let id = dir
            .file_name()
            .and_then(|n| n.to_str())
            .and_then(|n| n.strip_prefix("seeker-run-"))
            .expect("run id")
            .to_string();
        (format!("sk{id}_"), dir.join("iox2"))
    }

    /// Waits for the supervisor; its JSON report (asserting it exited 0) and its stderr.
    pub fn finish(self) -> (serde_json::Value, String) {
        let out = self.child.wait_with_output().expect("supervisor ends");
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        let stdout = ok(&out);
        let report = serde_json::from_str(&stdout)
            .unwrap_or_else(|e| panic!("no JSON report ({e}):\n{stdout}\n{stderr}"));
        (report, stderr)
    }

    /// Ends a run with no length of its own as Ctrl-C does (SIGINT), then [`Run::finish`].
    pub fn interrupt(self) -> (serde_json::Value, String) {
        // SAFETY: kill(2) of the supervisor this run started.
        unsafe { libc::kill(self.pid as i32, libc::SIGINT) };
        self.finish()
    }

    pub fn kill_supervisor(mut self) -> u32 {
        self.child.kill().expect("kill the supervisor");
        let _ = self.child.wait();
        self.pid
    }
}
