//! `tread bench slurm` on a real single-node SLURM cluster (Debian's slurm-wlm 22.05 with munge)
//! that the test starts itself with `tests/slurm/cluster.sh`: a quick experiment submitted as a
//! 4-task array and merged by the dependent job gives the CSVs of a local run with the same seeds.
//!
//! Starting the daemons needs root (or passwordless sudo). Without it the test says so on stderr
//! and returns, except under `CI=true`, where it fails: CI must run it.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use tread_e2e::{repo, tread_bin};

/// Stops the cluster when the test ends, passed or not.
struct Cluster {
    dir: PathBuf,
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = Command::new("bash").arg(repo().join("tests/slurm/cluster.sh")).arg("stop").arg(&self.dir).status();
    }
}

fn job_state(conf: &Path, id: &str) -> String {
    let o = Command::new("scontrol")
        .env("SLURM_CONF", conf)
        .args(["show", "job", "-o", id])
        .output()
        .expect("scontrol runs");
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    // an array job shows one line per task: all must have completed
    let states: Vec<&str> = text.split_whitespace().filter_map(|w| w.strip_prefix("JobState=")).collect();
    if states.is_empty() {
        return "UNKNOWN".into();
    }
    if states.iter().all(|s| *s == "COMPLETED") {
        "COMPLETED".into()
    } else if let Some(bad) =
        states.iter().find(|s| !matches!(**s, "COMPLETED" | "PENDING" | "RUNNING" | "CONFIGURING" | "COMPLETING"))
    {
        (*bad).to_owned()
    } else {
        "RUNNING".into()
    }
}

fn logs(dir: &Path) -> String {
    let mut out = String::new();
    for sub in ["cluster/slurm/logs", "slurm-cluster/log"] {
        if let Ok(entries) = std::fs::read_dir(dir.join(sub)) {
            for e in entries.flatten() {
                let text = std::fs::read_to_string(e.path()).unwrap_or_default();
                let tail: Vec<&str> = text.lines().rev().take(15).collect();
                out +=
                    &format!("--- {}\n{}\n", e.path().display(), tail.into_iter().rev().collect::<Vec<_>>().join("\n"));
            }
        }
    }
    out
}

/// The CSV with the columns that measure wall time blanked (they differ between any two runs).
fn without_wall_time(csv: &str) -> String {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let wall: Vec<usize> = header
        .iter()
        .enumerate()
        .filter(|(_, h)| matches!(**h, "median_first_solution_secs" | "iterations_per_sec"))
        .map(|(i, _)| i)
        .collect();
    assert_eq!(wall.len(), 2, "the summary names its wall-time columns: {header:?}");
    let mut out = header.join(",") + "\n";
    for line in lines {
        // no field of these CSVs holds a comma except a quoted variant name, which the
        // experiment here does not have
        let f: Vec<&str> = line.split(',').enumerate().map(|(i, v)| if wall.contains(&i) { "-" } else { v }).collect();
        out += &(f.join(",") + "\n");
    }
    out
}

/// Waits (up to 15 min) until job `id` has completed; any other end fails with the cluster's logs.
fn wait_until_completed(conf: &Path, id: &str, base: &Path, what: &str) {
    let start = Instant::now();
    loop {
        match job_state(conf, id).as_str() {
            "COMPLETED" => return,
            "RUNNING" | "PENDING" | "UNKNOWN" if start.elapsed() < Duration::from_secs(900) => {
                std::thread::sleep(Duration::from_millis(500))
            }
            s => panic!("{what} {id}: {s} after {:?}\n{}", start.elapsed(), logs(base)),
        }
    }
}

/// The commands of the README's ```` ```sh cluster ```` block, comment lines left out.
fn readme_cluster_block() -> Vec<String> {
    let text = std::fs::read_to_string(repo().join("README.md")).expect("the README");
    let fence = "```sh cluster\n";
    let start = text.find(fence).expect("the README has a ```sh cluster block") + fence.len();
    let end = start + text[start..].find("```").expect("the block ends");
    text[start..end].lines().map(str::trim).filter(|l| !l.is_empty() && !l.starts_with('#')).map(String::from).collect()
}

/// Runs one command of the README as a user of the cluster would: `tread` on the PATH, the shared
/// folder in `$SHARED`, `$USER` set.
fn user_sh(cmd: &str, shared: &Path, conf: &Path) -> std::process::Output {
    let bin_dir = tread_bin().parent().expect("target/<profile>").to_path_buf();
    let path = format!("{}:{}", bin_dir.display(), std::env::var("PATH").unwrap_or_default());
    let user = Command::new("id").arg("-un").output().expect("id runs");
    Command::new("bash")
        .args(["-eo", "pipefail", "-c", cmd])
        .env("SHARED", shared)
        .env("SLURM_CONF", conf)
        .env("PATH", path)
        .env("USER", String::from_utf8_lossy(&user.stdout).trim())
        .env("RUST_LOG", "warn")
        .output()
        .expect("bash runs")
}

/// The README's cluster example, verbatim: submit, look at the queue, read the merged CSV.
fn readme_example(base: &Path, conf: &Path) {
    let cmds = readme_cluster_block();
    assert_eq!(cmds.len(), 3, "submit, squeue, the merged CSV: {cmds:?}");
    let shared = base.join("readme-shared");
    std::fs::create_dir_all(&shared).unwrap();
    let o = user_sh(&cmds[0], &shared, conf);
    assert!(
        o.status.success(),
        "{}: {}{}",
        cmds[0],
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    let o = user_sh(&cmds[1], &shared, conf);
    assert!(o.status.success(), "{}: {}", cmds[1], String::from_utf8_lossy(&o.stderr));
    let ids = std::fs::read_to_string(shared.join("city-fo/slurm/jobs")).expect("the job ids");
    let ids: Vec<&str> = ids.split_whitespace().collect();
    assert_eq!(ids.len(), 2, "{ids:?}");
    wait_until_completed(conf, ids[1], base, "the README example's merge job");
    let o = user_sh(&cmds[2], &shared, conf);
    assert!(o.status.success(), "{}: {}", cmds[2], String::from_utf8_lossy(&o.stderr));
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(table.contains("median_first_solution_secs") && table.lines().count() > 2, "{table}");
    assert!(shared.join("city-fo/plots.png").is_file(), "the merge drew the plots");
}

#[test]
fn a_quick_sweep_on_a_single_node_slurm_cluster_merges_to_the_csvs_of_a_local_run() {
    let base = std::env::temp_dir().join(format!("tread-slurm-{}", std::process::id()));
    let cluster_dir = base.join("slurm-cluster");
    std::fs::create_dir_all(&base).unwrap();
    let started = Command::new("bash")
        .arg(repo().join("tests/slurm/cluster.sh"))
        .arg("start")
        .arg(&cluster_dir)
        .status()
        .expect("bash runs");
    let cluster = Cluster { dir: cluster_dir.clone() };
    if started.code() == Some(77) {
        let msg = "the SLURM test needs root or passwordless sudo to start slurmctld, slurmd and munged";
        assert!(std::env::var("CI").as_deref() != Ok("true"), "{msg}, and CI must run it");
        eprintln!("\n*** SKIPPED: {msg}; run it as root (scripts/test under CI=true does) ***\n");
        return;
    }
    assert!(started.success(), "the cluster did not start: {}", logs(&base));
    let conf = cluster_dir.join("slurm.conf");

    // one seed of the first-order city experiment's quick variant: 12 runs of 600 iterations
    let exp = repo().join("crates/tread/experiments/city_first_order.toml");
    let (local, remote) = (base.join("local"), base.join("cluster"));
    let args = |out: &Path| -> Vec<String> {
        vec![
            exp.display().to_string(),
            "--quick".into(),
            "--seeds".into(),
            "1".into(),
            "--out".into(),
            out.display().to_string(),
        ]
    };
    let mut run = vec!["bench".to_owned(), "run".into()];
    run.extend(args(&local));
    run.extend(["--jobs".into(), "2".into(), "--no-plots".into()]);
    let o = Command::new(tread_bin()).args(&run).env("RUST_LOG", "warn").output().unwrap();
    assert!(o.status.success(), "local run: {}", String::from_utf8_lossy(&o.stderr));

    let mut slurm = vec!["bench".to_owned(), "slurm".into()];
    slurm.extend(args(&remote));
    slurm.extend(
        ["--array", "4", "--partition", "tread", "--time", "00:30:00", "--no-plots", "--submit"].map(String::from),
    );
    let o = Command::new(tread_bin()).args(&slurm).env("SLURM_CONF", &conf).env("RUST_LOG", "warn").output().unwrap();
    let said = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(o.status.success(), "submit: {}{}", said, String::from_utf8_lossy(&o.stderr));
    let ids = std::fs::read_to_string(remote.join("slurm/jobs")).unwrap();
    let ids: Vec<&str> = ids.split_whitespace().collect();
    assert_eq!(ids.len(), 2, "{ids:?}");
    assert!(said.contains(&format!("array job {} (4 tasks), merge job {}", ids[0], ids[1])), "{said}");

    wait_until_completed(&conf, ids[1], &base, "merge job");
    assert_eq!(job_state(&conf, ids[0]), "COMPLETED", "every array task completed");
    // four shards, each with its share of the 12 runs, and the merged CSVs
    for k in 0..4 {
        let shard = std::fs::read_to_string(remote.join(format!("runs.shard-{k}-of-4.jsonl"))).unwrap();
        assert_eq!(shard.lines().count(), 3, "shard {k}: runs k, k + 4, k + 8");
    }
    let read = |d: &Path, f: &str| {
        std::fs::read_to_string(d.join(f)).unwrap_or_else(|e| panic!("{}: {e}", d.join(f).display()))
    };
    assert_eq!(read(&remote, "by_iterations.csv"), read(&local, "by_iterations.csv"), "byte-identical");
    assert!(read(&local, "by_iterations.csv").lines().count() > 3);
    for f in ["summary.csv", "summary_by_map.csv"] {
        assert_eq!(without_wall_time(&read(&remote, f)), without_wall_time(&read(&local, f)), "{f}");
    }
    readme_example(&base, &conf);
    // the daemons go before their folder (their pid files are in it)
    drop(cluster);
    std::fs::remove_dir_all(&base).ok();
}
