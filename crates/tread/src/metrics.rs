//! The paper's metrics over many runs (Section V): success rate and normalised cost (over the
//! best any variant found on the problem) over iterations and over time, cost over the lower
//! bound, median time and iterations to the first solution, iterations per second.
//! [`Report::new`] computes them from [`RunRecord`]s as CSV tables.

use std::collections::{BTreeMap, BTreeSet};

use serde::{Deserialize, Serialize};

/// One finished run, as a sweep stores it (one JSON line).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// World label, as the experiment names it.
    pub map: String,
    /// Problem index.
    pub problem: usize,
    /// Variant name.
    pub variant: String,
    /// Planner seed.
    pub seed: u64,
    /// Lower bound on the problem's cost.
    pub lower_bound: f64,
    /// Iterations done.
    pub iterations: u64,
    /// Wall time (s).
    pub secs: f64,
    /// Anytime trace: `[iteration, seconds, best cost]` at every improvement.
    pub trace: Vec<(u64, f64, f64)>,
    /// Final best cost, if solved.
    pub cost: Option<f64>,
    /// On a dynobench problem with its pose goal: whether dynobench's rules accepted the
    /// solution (one they refuse is recorded unsolved).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dynobench_feasible: Option<bool>,
    /// Why the run stopped (records written before it was kept have none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stop: Option<tread_plan::StopReason>,
    /// The most its planner held, by its own count (bytes; 0 in records written before).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub peak_held_bytes: usize,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

impl RunRecord {
    /// The record of one run's output.
    pub fn of(map: &str, problem: usize, variant: &str, out: &crate::RunOutput) -> Self {
        RunRecord {
            map: map.to_owned(),
            problem,
            variant: variant.to_owned(),
            seed: out.config.seed,
            lower_bound: out.lower_bound,
            iterations: out.outcome.iterations,
            secs: out.outcome.elapsed_secs,
            trace: out
                .outcome
                .trace
                .iter()
                .filter(|r| r.best_cost.is_finite())
                .map(|r| (r.iteration, r.time_secs, r.best_cost))
                .collect(),
            cost: out.outcome.solution.as_ref().map(|s| s.cost),
            dynobench_feasible: None,
            stop: Some(out.outcome.stop),
            peak_held_bytes: out.outcome.peak_held_bytes,
        }
    }

    /// Which run: (map, problem, variant, seed).
    pub fn key(&self) -> (String, usize, String, u64) {
        (self.map.clone(), self.problem, self.variant.clone(), self.seed)
    }

    /// Best cost after `it` iterations (∞ if none yet).
    pub fn cost_at_iteration(&self, it: u64) -> f64 {
        self.trace.iter().filter(|r| r.0 <= it && r.2.is_finite()).map(|r| r.2).fold(f64::INFINITY, f64::min)
    }

    /// Best cost after `secs` seconds (∞ if none yet).
    pub fn cost_at_time(&self, secs: f64) -> f64 {
        self.trace.iter().filter(|r| r.1 <= secs && r.2.is_finite()).map(|r| r.2).fold(f64::INFINITY, f64::min)
    }
}

/// The metric tables of a set of runs, as CSV text.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// Per variant, on a log grid of iterations: runs, success, normalised cost, cost / lower bound.
    pub by_iterations: String,
    /// The same on a log grid of seconds.
    pub by_time: String,
    /// Per variant: runs, solved, median first solution (iterations, s), normalised cost, cost /
    /// lower bound, iterations per second.
    pub summary: String,
    /// The summary per map and variant.
    pub summary_by_map: String,
}

/// Points of a log-spaced grid from `lo` to `hi`.
fn log_grid(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n).map(|i| lo * (hi / lo).powf(i as f64 / (n - 1) as f64)).collect()
}

/// Over `runs`, with `at` giving each run's best cost at some point (infinite if unsolved): how
/// many runs, how many solved, and the mean normalised cost and cost / lower bound over the
/// solved ones (NaN when none is).
fn metric(
    runs: &[&RunRecord],
    best: &BTreeMap<(String, usize), f64>,
    at: impl Fn(&RunRecord) -> f64,
) -> (usize, usize, f64, f64) {
    let (mut solved, mut norm, mut lb) = (0usize, 0.0, 0.0);
    for r in runs {
        let c = at(r);
        if c.is_finite() {
            solved += 1;
            norm += c / best[&(r.map.clone(), r.problem)];
            lb += c / r.lower_bound;
        }
    }
    let mean = |x: f64| if solved > 0 { x / solved as f64 } else { f64::NAN };
    (runs.len(), solved, mean(norm), mean(lb))
}

/// A CSV text field (RFC 4180): quoted, with its quotes doubled, when it holds a comma, a quote
/// or a line break (a variant named "RLC, the paper's goal" stays one field).
fn csv_text(s: &str) -> std::borrow::Cow<'_, str> {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\"")).into()
    } else {
        s.into()
    }
}

/// A CSV number: six decimals, or empty when undefined (no solved run).
fn csv_num(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.6}")
    } else {
        String::new()
    }
}

/// One summary line (without the labels) over `runs`.
fn summary_row(runs: &[&RunRecord], best: &BTreeMap<(String, usize), f64>) -> String {
    let mut firsts: Vec<(u64, f64)> = runs.iter().filter_map(|r| r.trace.first().map(|t| (t.0, t.1))).collect();
    firsts.sort_by_key(|a| a.0);
    let med_it = firsts.get(firsts.len() / 2).map_or(f64::NAN, |f| f.0 as f64);
    let mut ts: Vec<f64> = firsts.iter().map(|f| f.1).collect();
    ts.sort_by(f64::total_cmp);
    let med_t = ts.get(ts.len() / 2).copied().unwrap_or(f64::NAN);
    let (_, solved, norm, lb) = metric(runs, best, |r| r.cost.unwrap_or(f64::INFINITY));
    let ips =
        runs.iter().map(|r| r.iterations as f64).sum::<f64>() / runs.iter().map(|r| r.secs).sum::<f64>().max(1e-9);
    format!("{},{solved},{},{},{},{},{ips:.0}", runs.len(), csv_num(med_it), csv_num(med_t), csv_num(norm), csv_num(lb))
}

impl Report {
    /// The tables over `records` (one per run: duplicates of a key are dropped), with the
    /// variants in the order given (`None`: sorted by name).
    pub fn new(records: &[RunRecord], variants: Option<&[String]>) -> Report {
        let mut results: Vec<RunRecord> = records.to_vec();
        results.sort_by_key(RunRecord::key);
        results.dedup_by(|a, b| a.key() == b.key());
        let variants: Vec<String> = match variants {
            Some(v) => v.to_vec(),
            None => results.iter().map(|r| r.variant.clone()).collect::<BTreeSet<_>>().into_iter().collect(),
        };
        // best cost any variant found per problem
        let mut best: BTreeMap<(String, usize), f64> = BTreeMap::new();
        for r in &results {
            if let Some(c) = r.cost {
                let e = best.entry((r.map.clone(), r.problem)).or_insert(f64::INFINITY);
                *e = e.min(c);
            }
        }
        let max_it = results.iter().map(|r| r.iterations).max().unwrap_or(1).max(2) as f64;
        let max_t = results.iter().map(|r| r.secs).fold(0.0, f64::max).max(1e-3);
        let it_grid = log_grid(1.0, max_it, 40);
        let t_grid = log_grid((max_t / 1e3).max(1e-4), max_t, 40);
        let of_variant = |v: &str| -> Vec<&RunRecord> { results.iter().filter(|r| r.variant == v).collect() };
        let mut by_it = String::from("variant,iterations,runs,success,normalised_cost,cost_over_lower_bound\n");
        let mut by_t = String::from("variant,secs,runs,success,normalised_cost,cost_over_lower_bound\n");
        for v in &variants {
            for &g in &it_grid {
                let g = g.round() as u64;
                let (n, solved, c, l) = metric(&of_variant(v), &best, |r| r.cost_at_iteration(g));
                let s = solved as f64 / n.max(1) as f64;
                by_it.push_str(&format!("{},{g},{n},{},{},{}\n", csv_text(v), csv_num(s), csv_num(c), csv_num(l)));
            }
            for &g in &t_grid {
                let (n, solved, c, l) = metric(&of_variant(v), &best, |r| r.cost_at_time(g));
                let s = solved as f64 / n.max(1) as f64;
                by_t.push_str(&format!("{},{g:.6},{n},{},{},{}\n", csv_text(v), csv_num(s), csv_num(c), csv_num(l)));
            }
        }
        let header = "runs,solved,median_first_solution_iteration,median_first_solution_secs,normalised_cost,cost_over_lower_bound,iterations_per_sec";
        let mut summary = format!("variant,{header}\n");
        let mut by_map = format!("map,variant,{header}\n");
        let maps: Vec<String> = results.iter().map(|r| r.map.clone()).collect::<BTreeSet<_>>().into_iter().collect();
        for v in &variants {
            summary.push_str(&format!("{},{}\n", csv_text(v), summary_row(&of_variant(v), &best)));
        }
        for m in &maps {
            for v in &variants {
                let runs: Vec<&RunRecord> = results.iter().filter(|r| &r.variant == v && &r.map == m).collect();
                by_map.push_str(&format!("{},{},{}\n", csv_text(m), csv_text(v), summary_row(&runs, &best)));
            }
        }
        Report { by_iterations: by_it, by_time: by_t, summary, summary_by_map: by_map }
    }

    /// Writes `by_iterations.csv`, `by_time.csv`, `summary.csv` and `summary_by_map.csv` into
    /// `dir`, each atomically.
    ///
    /// # Errors
    /// [`crate::Error::Io`].
    pub fn write(&self, dir: &std::path::Path) -> Result<(), crate::Error> {
        for (name, text) in [
            ("by_iterations.csv", &self.by_iterations),
            ("by_time.csv", &self.by_time),
            ("summary.csv", &self.summary),
            ("summary_by_map.csv", &self.summary_by_map),
        ] {
            crate::solution::write_atomically(&dir.join(name), text.as_bytes())?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn csv_text_keeps_a_field_with_commas_or_quotes_whole() {
        use super::csv_text;
        assert_eq!(csv_text("RLC"), "RLC");
        assert_eq!(csv_text("RLC, the paper's goal"), "\"RLC, the paper's goal\"");
        assert_eq!(csv_text("a \"b\""), "\"a \"\"b\"\"\"");
        assert_eq!(csv_text("two\nlines"), "\"two\nlines\"");
    }
}
