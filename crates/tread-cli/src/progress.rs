//! Progress of long commands: an indicatif bar when stderr is a terminal, and otherwise a plain
//! `tracing` line at most every `TREAD_PROGRESS_SECS` seconds (default 15), so a sweep or a long
//! plan written to a log file shows that it is alive, how far it is and how long it has left.

use std::time::{Duration, Instant};

use anyhow::{bail, Result};
use indicatif::{ProgressBar, ProgressStyle};

/// The default interval between plain progress lines.
pub const DEFAULT_EVERY_SECS: f64 = 15.0;

/// The interval between plain progress lines: `TREAD_PROGRESS_SECS`, in (0, 3600] s.
pub fn interval() -> Result<Duration> {
    match std::env::var("TREAD_PROGRESS_SECS") {
        Err(_) => Ok(Duration::from_secs_f64(DEFAULT_EVERY_SECS)),
        Ok(raw) => match raw.trim().parse::<f64>() {
            Ok(v) if v.is_finite() && v > 0.0 && v <= 3600.0 => Ok(Duration::from_secs_f64(v)),
            _ => bail!("TREAD_PROGRESS_SECS: {raw:?} is not a number of seconds in (0, 3600]"),
        },
    }
}

/// `secs` as people read it: `42 s`, `3 min 05 s`, `2 h 10 min`.
pub fn duration(secs: f64) -> String {
    if !secs.is_finite() {
        return "?".into();
    }
    let s = secs.round() as u64;
    if s >= 3600 {
        format!("{} h {:02} min", s / 3600, s % 3600 / 60)
    } else if s >= 60 {
        format!("{} min {:02} s", s / 60, s % 60)
    } else {
        format!("{s} s")
    }
}

/// A count toward a total (which may grow, or be unknown: 0), shown as a bar or as log lines.
pub struct Reporter {
    what: &'static str,
    unit: &'static str,
    bar: Option<ProgressBar>,
    every: Duration,
    start: Instant,
    last_line: Instant,
    done: u64,
    total: u64,
    message: String,
}

impl Reporter {
    /// A reporter for `unit`s of `what`; `template` is the bar's indicatif template on a terminal.
    /// `hidden` shows nothing at all (`--json`).
    pub fn new(what: &'static str, unit: &'static str, total: u64, template: &str, hidden: bool) -> Result<Self> {
        let every = interval()?;
        let terminal = std::io::IsTerminal::is_terminal(&std::io::stderr());
        let bar = (terminal && !hidden).then(|| {
            let b = ProgressBar::new(total);
            b.set_style(ProgressStyle::with_template(template).expect("valid template"));
            b
        });
        let now = Instant::now();
        Ok(Reporter {
            what,
            unit,
            bar,
            every: if hidden || terminal { Duration::MAX } else { every },
            start: now,
            last_line: now,
            done: 0,
            total,
            message: String::new(),
        })
    }

    /// Sets the count, the total (0: unknown) and the message beside them.
    pub fn set(&mut self, done: u64, total: u64, message: Option<String>) {
        self.done = done;
        self.total = total;
        if let Some(m) = message {
            if let Some(b) = &self.bar {
                b.set_message(m.clone());
            }
            self.message = m;
        }
        if let Some(b) = &self.bar {
            b.set_length(total);
            b.set_position(done);
        }
        if self.last_line.elapsed() >= self.every {
            self.last_line = Instant::now();
            tracing::info!("{}", self.line());
        }
    }

    /// Sets the count and, when given, the message; the total stays as it was.
    pub fn advance(&mut self, done: u64, message: Option<String>) {
        self.set(done, self.total, message);
    }

    /// The plain line: count, total, rate, elapsed, time left (when the total is known), message.
    pub fn line(&self) -> String {
        let elapsed = self.start.elapsed().as_secs_f64();
        let rate = if elapsed > 0.0 { self.done as f64 / elapsed } else { 0.0 };
        let mut s = if self.total > 0 {
            let left = if rate > 0.0 { (self.total.saturating_sub(self.done)) as f64 / rate } else { f64::INFINITY };
            format!(
                "{}: {}/{} {} ({:.0}%), {} {}/s, {} elapsed, {} left",
                self.what,
                self.done,
                self.total,
                self.unit,
                100.0 * self.done as f64 / self.total as f64,
                rate_text(rate),
                self.unit,
                duration(elapsed),
                duration(left)
            )
        } else {
            format!(
                "{}: {} {}, {} {}/s, {} elapsed",
                self.what,
                self.done,
                self.unit,
                rate_text(rate),
                self.unit,
                duration(elapsed)
            )
        };
        if !self.message.is_empty() {
            s += "; ";
            s += &self.message;
        }
        s
    }

    /// Ends the bar (cleared from the terminal).
    pub fn finish(&mut self) {
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
    }
}

fn rate_text(rate: f64) -> String {
    if rate >= 100.0 {
        format!("{rate:.0}")
    } else {
        format!("{rate:.2}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn durations_read_plainly() {
        assert_eq!(duration(5.2), "5 s");
        assert_eq!(duration(125.0), "2 min 05 s");
        assert_eq!(duration(3.0 * 3600.0 + 61.0), "3 h 01 min");
        assert_eq!(duration(f64::INFINITY), "?");
    }

    #[test]
    fn the_line_says_count_rate_and_time_left() {
        let mut r = Reporter::new("sweep", "runs", 10, "{pos}", true).unwrap();
        r.start = Instant::now() - Duration::from_secs(20);
        r.set(4, 10, Some("last p1 s2".into()));
        let line = r.line();
        assert!(line.starts_with("sweep: 4/10 runs (40%), 0.20 runs/s, 20 s elapsed, 30 s left; last p1 s2"), "{line}");
        r.set(4, 0, None);
        assert!(r.line().starts_with("sweep: 4 runs, 0.20 runs/s, 20 s elapsed; last"), "{}", r.line());
    }
}
