//! The bad-input corpus (`tests/bad_inputs/cases.toml`) against the binary the suite builds:
//! every case is refused with its exit code and a message that matches its pattern, and none
//! panics, aborts or hangs.

use std::collections::BTreeMap;
use std::io::Read;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use serde::Deserialize;
use tread_e2e::{repo, tread_bin};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Case {
    name: String,
    args: Vec<String>,
    #[serde(default = "one")]
    exit: i32,
    stderr: String,
    #[serde(default)]
    files: BTreeMap<String, String>,
    #[serde(default)]
    copy: BTreeMap<String, String>,
    mjcf: Option<Mjcf>,
    stdout: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Mjcf {
    from: String,
    replace: Vec<[String; 2]>,
}

fn one() -> i32 {
    1
}

#[derive(Deserialize)]
struct Corpus {
    case: Vec<Case>,
}

const TIMEOUT: Duration = Duration::from_secs(120);

/// Runs one case; `Err` says how it failed.
fn run(case: &Case, dir: &Path) -> Result<(), String> {
    let root = repo();
    let fill = |s: &str| s.replace("{repo}", &root.display().to_string());
    std::fs::create_dir_all(dir).unwrap();
    for (name, text) in &case.files {
        std::fs::write(dir.join(name), fill(text)).unwrap();
    }
    for (name, from) in &case.copy {
        std::fs::copy(root.join(from), dir.join(name)).unwrap();
    }
    if let Some(m) = &case.mjcf {
        let mut xml = std::fs::read_to_string(root.join(format!("mjcf/{}.xml", m.from))).unwrap();
        for [a, b] in &m.replace {
            assert!(xml.contains(a.as_str()), "{}: the MJCF has no {a:?} to replace", case.name);
            xml = xml.replace(a.as_str(), b);
        }
        std::fs::write(dir.join("r.xml"), xml).unwrap();
    }
    let stdout = match case.stdout.as_deref() {
        Some("full") => Stdio::from(std::fs::File::create("/dev/full").unwrap()),
        Some("closed" | "no descriptor") | None => Stdio::piped(),
        Some(other) => panic!("{}: stdout is closed, full or no descriptor, not {other:?}", case.name),
    };
    let args: Vec<String> = case.args.iter().map(|a| fill(a)).collect();
    // "no descriptor": started with its standard output closed (`tread … >&-`), by a shell
    let mut command = if case.stdout.as_deref() == Some("no descriptor") {
        let mut c = Command::new("sh");
        c.arg("-c").arg("exec \"$0\" \"$@\" >&-").arg(tread_bin());
        c
    } else {
        Command::new(tread_bin())
    };
    let mut child = command
        .args(&args)
        .current_dir(dir)
        .env("RUST_LOG", "warn")
        .env("RUST_BACKTRACE", "1")
        .stdin(Stdio::null())
        .stdout(stdout)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut out = child.stdout.take();
    if case.stdout.as_deref() == Some("closed") {
        drop(out.take());
    }
    let mut err_pipe = child.stderr.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut e = String::new();
        let _ = err_pipe.read_to_string(&mut e);
        e
    });
    let drain = std::thread::spawn(move || {
        if let Some(mut o) = out {
            let mut sink = Vec::new();
            let _ = o.read_to_end(&mut sink);
        }
    });
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            return Err(format!("hangs: still running after {} s", TIMEOUT.as_secs()));
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let stderr = reader.join().unwrap();
    drain.join().unwrap();
    let code = status.code().ok_or_else(|| format!("killed by a signal ({status}): an abort; stderr:\n{stderr}"))?;
    if stderr.contains("panicked") {
        return Err(format!("panics: {stderr}"));
    }
    if code != case.exit {
        return Err(format!("exits {code}, expected {}; stderr:\n{stderr}", case.exit));
    }
    let re = regex::Regex::new(&format!("(?s){}", case.stderr)).map_err(|e| format!("bad pattern: {e}"))?;
    if !re.is_match(stderr.trim_end()) {
        return Err(format!("stderr does not match {:?}:\n{stderr}", case.stderr));
    }
    if code == 1 && !stderr.starts_with("error: ") {
        return Err(format!("the message does not start with the headline \"error: \":\n{stderr}"));
    }
    Ok(())
}

#[test]
fn every_bad_input_is_refused_with_a_message_that_names_it() {
    let text = std::fs::read_to_string(repo().join("tests/bad_inputs/cases.toml")).unwrap();
    let corpus: Corpus = toml::from_str(&text).unwrap();
    assert!(corpus.case.len() >= 100, "{} cases", corpus.case.len());
    let base = std::env::temp_dir().join(format!("tread-bad-inputs-{}", std::process::id()));
    let next = std::sync::atomic::AtomicUsize::new(0);
    let failures = std::sync::Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| loop {
                let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                let Some(case) = corpus.case.get(i) else { break };
                if let Err(e) = run(case, &base.join(i.to_string())) {
                    failures.lock().unwrap().push(format!("case {i} ({}): {e}", case.name));
                }
            });
        }
    });
    std::fs::remove_dir_all(&base).ok();
    let failures = failures.into_inner().unwrap();
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n\n{}",
        failures.len(),
        corpus.case.len(),
        failures.join("\n\n")
    );
}
