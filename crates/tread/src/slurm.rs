//! Sweeps on a SLURM cluster: [`write_scripts`] lays an experiment out as a job array whose task
//! K runs shard K of N (`tread bench run --shard K/N`), and a merge job that depends on the whole
//! array (`tread bench report`); [`submit`] hands both to `sbatch`.
//!
//! The tasks and the merge write into one results folder that every node must see (a shared
//! file system, as on any cluster). Each shard has its own results file, locked while it is
//! written, so tasks never share one; a task that is killed and requeued resumes its shard. The
//! merged CSVs are those of a local run with the same seeds (`tests/slurm.rs` checks it on a real
//! single-node cluster).
//!
//! ```no_run
//! use tread::slurm::{self, SlurmOptions};
//! let opts = SlurmOptions::new("city_first_order", "/scratch/city", 32);
//! let scripts = slurm::write_scripts(&opts)?;
//! let jobs = slurm::submit(&scripts)?;
//! println!("array job {}, merge job {}", jobs.array, jobs.merge);
//! # Ok::<(), tread::Error>(())
//! ```

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::experiment::Experiment;
use crate::Error;

/// The most tasks an array may have: SLURM's default `MaxArraySize` (1001) allows indices 0 to
/// 1000.
pub const MAX_ARRAY_TASKS: usize = 1000;

/// The most CPUs a task may ask for (and parallel runs it then makes).
pub const MAX_CPUS_PER_TASK: usize = 256;

/// How an experiment is laid out on the cluster.
#[derive(Debug, Clone)]
pub struct SlurmOptions {
    /// The experiment as `tread bench run` takes it: a built-in name or a TOML file (made
    /// absolute when the scripts are written).
    pub experiment: String,
    /// Its quick variant.
    pub quick: bool,
    /// Overrides of the experiment's seeds, problems per map and time budget (s).
    pub seeds: Option<u64>,
    /// See `seeds`.
    pub problems: Option<usize>,
    /// See `seeds`.
    pub time_secs: Option<f64>,
    /// The results folder; the scripts go to its `slurm/` folder, the logs to `slurm/logs/`.
    pub out: PathBuf,
    /// Array tasks (shards), 1 to [`MAX_ARRAY_TASKS`] and at most the experiment's runs.
    pub array: usize,
    /// CPUs per task; the task runs that many runs at a time.
    pub cpus_per_task: usize,
    /// Propagation threads per run (default one).
    pub threads_per_run: Option<usize>,
    /// The partition (`--partition`), if not the cluster's default.
    pub partition: Option<String>,
    /// Wall-time limit per task and for the merge (`--time`, `[D-]HH:MM:SS`).
    pub time_limit: Option<String>,
    /// Whether the merge job draws the plots (needs the project's venv on the node).
    pub plots: bool,
    /// The `tread` binary the jobs run (default: this process's executable).
    pub tread: Option<PathBuf>,
}

impl SlurmOptions {
    /// `array` tasks of `experiment` into `out`, one CPU each, no partition or time limit, plots on.
    pub fn new(experiment: impl Into<String>, out: impl Into<PathBuf>, array: usize) -> Self {
        SlurmOptions {
            experiment: experiment.into(),
            quick: false,
            seeds: None,
            problems: None,
            time_secs: None,
            out: out.into(),
            array,
            cpus_per_task: 1,
            threads_per_run: None,
            partition: None,
            time_limit: None,
            plots: true,
            tread: None,
        }
    }

    /// The experiment with the quick variant and the overrides applied, validated.
    pub fn experiment(&self) -> Result<Experiment, Error> {
        Experiment::load(&self.experiment, self.quick)?.with_overrides(
            self.seeds,
            self.problems,
            self.time_secs,
            &format!("{} (with the overrides)", self.experiment),
        )
    }

    /// Checks every option against its limit (and the array against the experiment's runs).
    pub fn validate(&self) -> Result<Experiment, Error> {
        let exp = self.experiment()?;
        let runs = exp.runs().len();
        let most = runs.min(MAX_ARRAY_TASKS);
        if !(1..=most).contains(&self.array) {
            return Err(Error::config(
                "array",
                format!(
                    "is {}; need 1 to {most} (the experiment has {runs} runs, and SLURM's default MaxArraySize allows {MAX_ARRAY_TASKS} tasks)",
                    self.array
                ),
            ));
        }
        if !(1..=MAX_CPUS_PER_TASK).contains(&self.cpus_per_task) {
            return Err(Error::config(
                "cpus_per_task",
                format!("is {}; need 1 to {MAX_CPUS_PER_TASK}", self.cpus_per_task),
            ));
        }
        crate::experiment::SweepOptions { threads_per_run: self.threads_per_run, ..Default::default() }.validate()?;
        if let Some(p) = &self.partition {
            let ok = !p.is_empty()
                && p.len() <= 64
                && p.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'));
            if !ok {
                return Err(Error::config(
                    "partition",
                    format!("is {p:?}; need 1 to 64 letters, digits, '_', '-' or '.'"),
                ));
            }
        }
        if let Some(t) = &self.time_limit {
            check_time_limit(t)?;
        }
        Ok(exp)
    }
}

/// Checks a wall-time limit: `HH:MM:SS` or `D-HH:MM:SS`, minutes and seconds below 60, hours
/// below 24 with days, and not zero.
pub fn check_time_limit(t: &str) -> Result<(), Error> {
    let bad = || Error::config("time", format!("is {t:?}; need HH:MM:SS or D-HH:MM:SS (e.g. 02:00:00), not zero"));
    let (days, hms) = match t.split_once('-') {
        Some((d, rest)) => (Some(d), rest),
        None => (None, t),
    };
    let num = |s: &str, max_digits: usize| -> Option<u64> {
        (!s.is_empty() && s.len() <= max_digits && s.bytes().all(|b| b.is_ascii_digit())).then(|| s.parse().ok())?
    };
    let d = match days {
        Some(d) => num(d, 3).ok_or_else(bad)?,
        None => 0,
    };
    let parts: Vec<&str> = hms.split(':').collect();
    let [h, m, s] = parts.as_slice() else { return Err(bad()) };
    let (h, m, s) = (num(h, 4).ok_or_else(bad)?, num(m, 2).ok_or_else(bad)?, num(s, 2).ok_or_else(bad)?);
    if m >= 60 || s >= 60 || (days.is_some() && h >= 24) || d + h + m + s == 0 {
        return Err(bad());
    }
    Ok(())
}

/// The scripts [`write_scripts`] wrote.
#[derive(Debug, Clone)]
pub struct SlurmScripts {
    /// `slurm/array.sbatch`: one shard per task.
    pub array: PathBuf,
    /// `slurm/merge.sbatch`: `tread bench report` on the results folder.
    pub merge: PathBuf,
    /// `slurm/submit.sh`: submits the array, then the merge with `afterok` on it; writes the two
    /// job ids to `slurm/jobs`.
    pub submit: PathBuf,
    /// `slurm/jobs`, once submitted.
    pub jobs: PathBuf,
}

/// The job ids of a submitted sweep.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SubmittedJobs {
    /// The array job.
    pub array: String,
    /// The merge job (runs when every task of the array succeeded).
    pub merge: String,
}

/// A word quoted for bash: in single quotes, with each `'` written as `'\''`.
pub fn shell_quote(word: &str) -> String {
    format!("'{}'", word.replace('\'', r"'\''"))
}

fn absolute(p: &Path) -> Result<PathBuf, Error> {
    std::path::absolute(p).map_err(|e| Error::io(p, e))
}

/// Writes the array, merge and submit scripts into `<out>/slurm/` (creating the folders);
/// validates the options first, so nothing is written for bad ones.
pub fn write_scripts(opts: &SlurmOptions) -> Result<SlurmScripts, Error> {
    let exp = opts.validate()?;
    let out = absolute(&opts.out)?;
    let dir = out.join("slurm");
    let logs = dir.join("logs");
    std::fs::create_dir_all(&logs).map_err(|e| Error::io(&logs, e))?;
    let tread = match &opts.tread {
        Some(t) => absolute(t)?,
        None => std::env::current_exe().map_err(|e| Error::io(Path::new("tread"), e))?,
    };
    let experiment = if Path::new(&opts.experiment).is_file() {
        absolute(Path::new(&opts.experiment))?.display().to_string()
    } else {
        opts.experiment.clone()
    };
    let q = |p: &Path| shell_quote(&p.display().to_string());
    let n = opts.array;

    let mut run = format!(
        "exec {} bench run {} --out {} --shard \"$SLURM_ARRAY_TASK_ID/{n}\" --jobs {} --no-plots",
        q(&tread),
        shell_quote(&experiment),
        q(&out),
        opts.cpus_per_task
    );
    if opts.quick {
        run.push_str(" --quick");
    }
    if let Some(s) = opts.seeds {
        let _ = write!(run, " --seeds {s}");
    }
    if let Some(p) = opts.problems {
        let _ = write!(run, " --problems {p}");
    }
    if let Some(t) = opts.time_secs {
        let _ = write!(run, " --time {t}");
    }
    if let Some(t) = opts.threads_per_run {
        let _ = write!(run, " --threads {t}");
    }
    let header =
        "#!/usr/bin/env bash\n# Written by `tread bench slurm`; submit with submit.sh beside it.\nset -euo pipefail\n";
    let array = format!(
        "{header}# Task K of {n} runs shard K/{n} of {} ({} runs in all).\n{run}\n",
        exp.name,
        exp.runs().len()
    );
    let merge = format!(
        "{header}# Merges every shard's results into the CSVs{}.\nexec {} bench report {}{}\n",
        if opts.plots { " and plots" } else { "" },
        q(&tread),
        q(&out),
        if opts.plots { "" } else { " --no-plots" }
    );
    let mut common = String::new();
    if let Some(p) = &opts.partition {
        let _ = write!(common, " --partition={p}");
    }
    if let Some(t) = &opts.time_limit {
        let _ = write!(common, " --time={t}");
    }
    let mut name = String::from("tread");
    for word in exp.name.split(|c: char| !c.is_ascii_alphanumeric()).filter(|w| !w.is_empty()) {
        name.push('-');
        name.push_str(&word.to_ascii_lowercase());
    }
    let jobs = dir.join("jobs");
    let submit = format!(
        "{header}# Submits the array, then the merge once every task has succeeded.\n\
         array=$(sbatch --parsable --job-name={name} --array=0-{last} --cpus-per-task={cpus}{common} \\\n    \
         --output={array_log} {array_script})\n\
         array=${{array%%;*}}\n\
         merge=$(sbatch --parsable --job-name={name}-merge --dependency=afterok:\"$array\"{common} \\\n    \
         --output={merge_log} {merge_script})\n\
         merge=${{merge%%;*}}\n\
         printf '%s %s\\n' \"$array\" \"$merge\" > {jobs}\n\
         echo \"submitted: array job $array ({n} tasks), merge job $merge; results in {out_text}\"\n",
        last = n - 1,
        cpus = opts.cpus_per_task,
        array_log = q(&logs.join("task-%A_%a.out")),
        array_script = q(&dir.join("array.sbatch")),
        merge_log = q(&logs.join("merge-%j.out")),
        merge_script = q(&dir.join("merge.sbatch")),
        jobs = q(&jobs),
        out_text = out.display().to_string().replace(['"', '$', '`', '\\'], "_"),
    );
    let scripts = SlurmScripts {
        array: dir.join("array.sbatch"),
        merge: dir.join("merge.sbatch"),
        submit: dir.join("submit.sh"),
        jobs,
    };
    for (path, text) in [(&scripts.array, &array), (&scripts.merge, &merge), (&scripts.submit, &submit)] {
        crate::write_atomically(path, text.as_bytes())?;
        set_executable(path)?;
    }
    Ok(scripts)
}

fn set_executable(path: &Path) -> Result<(), Error> {
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o755)).map_err(|e| Error::io(path, e))
}

/// Runs `submit.sh` (`sbatch` must be on the PATH) and returns the two job ids.
pub fn submit(scripts: &SlurmScripts) -> Result<SubmittedJobs, Error> {
    let out = std::process::Command::new("bash")
        .arg(&scripts.submit)
        .output()
        .map_err(|e| Error::io(&scripts.submit, format!("cannot run bash: {e}")))?;
    if !out.status.success() {
        return Err(Error::io(
            &scripts.submit,
            format!("sbatch failed ({}): {}", out.status, String::from_utf8_lossy(&out.stderr).trim()),
        ));
    }
    let text = std::fs::read_to_string(&scripts.jobs).map_err(|e| Error::io(&scripts.jobs, e))?;
    match text.split_whitespace().collect::<Vec<_>>().as_slice() {
        [a, m] => Ok(SubmittedJobs { array: (*a).to_owned(), merge: (*m).to_owned() }),
        _ => Err(Error::io(&scripts.jobs, format!("expected two job ids, found {text:?}"))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_limits_are_checked() {
        for ok in ["00:30:00", "2:00:00", "1-00:00:00", "100:00:00", "0-00:00:01"] {
            assert!(check_time_limit(ok).is_ok(), "{ok}");
        }
        for bad in ["", "30", "00:60:00", "00:00:60", "1-24:00:00", "00:00:00", "a:b:c", "1:2", "-1:00:00", "1-"] {
            let e = check_time_limit(bad).unwrap_err().to_string();
            assert!(e.contains("time") && e.contains("HH:MM:SS"), "{bad}: {e}");
        }
    }

    #[test]
    fn quoting_survives_quotes_and_spaces() {
        let word = "it's a $dir `x`";
        let out = std::process::Command::new("bash")
            .arg("-c")
            .arg(format!("printf %s {}", shell_quote(word)))
            .output()
            .unwrap();
        assert_eq!(String::from_utf8(out.stdout).unwrap(), word);
    }

    #[test]
    fn bad_options_are_refused_before_anything_is_written() {
        let dir = std::env::temp_dir().join(format!("tread-slurm-unit-{}", std::process::id()));
        let base = SlurmOptions { quick: true, ..SlurmOptions::new("city_first_order", &dir, 4) };
        // the quick variant: 2 maps x 2 problems x 2 seeds x 3 variants
        let runs = base.experiment().unwrap().runs().len();
        assert_eq!(runs, 24);
        let cases: Vec<(SlurmOptions, &str)> = vec![
            (SlurmOptions { array: 0, ..base.clone() }, "array: is 0; need 1 to 24"),
            (SlurmOptions { array: 25, ..base.clone() }, "array: is 25; need 1 to 24"),
            (SlurmOptions { cpus_per_task: 0, ..base.clone() }, "cpus_per_task: is 0"),
            (SlurmOptions { partition: Some("a b".into()), ..base.clone() }, "partition: is \"a b\""),
            (SlurmOptions { partition: Some("x\n#SBATCH".into()), ..base.clone() }, "partition"),
            (SlurmOptions { time_limit: Some("25:61:00".into()), ..base.clone() }, "time: is \"25:61:00\""),
            (SlurmOptions { threads_per_run: Some(0), ..base.clone() }, "threads"),
            (SlurmOptions { seeds: Some(0), ..base.clone() }, "seeds"),
        ];
        for (opts, want) in cases {
            let e = write_scripts(&opts).unwrap_err().to_string();
            assert!(e.contains(want), "{want:?} not in {e:?}");
            assert!(!dir.exists(), "nothing written for {want:?}");
        }
    }

    #[test]
    fn scripts_name_the_shards_and_the_dependency() {
        let dir = std::env::temp_dir().join(format!("tread-slurm-scripts-{}", std::process::id()));
        let opts = SlurmOptions {
            quick: true,
            partition: Some("batch".into()),
            time_limit: Some("01:00:00".into()),
            cpus_per_task: 2,
            plots: false,
            tread: Some("/opt/tread bin/tread".into()),
            ..SlurmOptions::new("city_first_order", &dir, 3)
        };
        let s = write_scripts(&opts).unwrap();
        let array = std::fs::read_to_string(&s.array).unwrap();
        assert!(array.contains("exec '/opt/tread bin/tread' bench run 'city_first_order'"), "{array}");
        assert!(array.contains("--shard \"$SLURM_ARRAY_TASK_ID/3\" --jobs 2 --no-plots --quick"), "{array}");
        let merge = std::fs::read_to_string(&s.merge).unwrap();
        assert!(merge.contains("bench report") && merge.contains("--no-plots"), "{merge}");
        let submit = std::fs::read_to_string(&s.submit).unwrap();
        assert!(submit.contains("--array=0-2 --cpus-per-task=2 --partition=batch --time=01:00:00"), "{submit}");
        assert!(submit.contains("--dependency=afterok:\"$array\""), "{submit}");
        assert!(submit.contains("--job-name=tread-city-maps-first-order-vehicle-quick "), "{submit}");
        // every script is valid bash
        for p in [&s.array, &s.merge, &s.submit] {
            let o = std::process::Command::new("bash").arg("-n").arg(p).output().unwrap();
            assert!(o.status.success(), "{}: {}", p.display(), String::from_utf8_lossy(&o.stderr));
        }
        std::fs::remove_dir_all(&dir).ok();
    }
}
