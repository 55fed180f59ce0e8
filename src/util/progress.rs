//! Progress of long jobs: a progress bar when stderr is a terminal, and otherwise (CI, output
//! redirected to a log) a plain line every [`PLAIN_INTERVAL`]: `done/total`, elapsed time and
//! the estimated time left. `indicatif` hides its bar when stderr is not a terminal, so without
//! the plain lines a long job would print nothing for hours.

use std::io::{IsTerminal, Write};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

/// Interval of the plain progress lines.
pub const PLAIN_INTERVAL: Duration = Duration::from_secs(10);

/// How progress is shown.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Display {
    /// Nothing (e.g. `--quiet`).
    Hidden,
    /// A bar on a terminal, plain lines otherwise.
    Auto,
}

struct Plain {
    what: String,
    unit: String,
    total: u64,
    done: AtomicU64,
    skipped: AtomicU64,
    start: Instant,
    stop: Mutex<bool>,
    wake: Condvar,
    sink: Mutex<Box<dyn Write + Send>>,
    printed: AtomicU64,
}

impl Plain {
    fn line(&self) -> String {
        plain_line_skipped(
            &self.what,
            self.done.load(Ordering::Relaxed),
            self.skipped.load(Ordering::Relaxed),
            self.total,
            &self.unit,
            self.start.elapsed(),
        )
    }

    fn print(&self) {
        let line = self.line();
        if let Ok(mut w) = self.sink.lock() {
            let _ = writeln!(w, "{line}");
            let _ = w.flush();
        }
        self.printed.fetch_add(1, Ordering::Relaxed);
    }
}

/// A progress display over `total` units of work; [`Progress::inc`] may be called from any
/// thread. Dropping it (or [`Progress::finish`]) clears the bar or stops the plain lines.
pub struct Progress {
    bar: Option<indicatif::ProgressBar>,
    plain: Option<Arc<Plain>>,
    ticker: Option<std::thread::JoinHandle<()>>,
}

/// `hh:mm:ss`.
fn hms(d: Duration) -> String {
    let s = d.as_secs();
    format!("{:02}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
}

/// One plain progress line, e.g. `sweep: 12/150 runs, 00:01:40 elapsed, eta 00:19:10`; the eta
/// extrapolates the mean time per finished unit and is `?` before the first one.
pub fn plain_line(what: &str, done: u64, total: u64, unit: &str, elapsed: Duration) -> String {
    plain_line_skipped(what, done, 0, total, unit, elapsed)
}

/// [`plain_line`] where `skipped` of the `done` units took no time (a sweep's stored results,
/// reused): the eta extrapolates the mean time per unit actually worked on, and the line says
/// how many were reused.
pub fn plain_line_skipped(
    what: &str,
    done: u64,
    skipped: u64,
    total: u64,
    unit: &str,
    elapsed: Duration,
) -> String {
    let worked = done.saturating_sub(skipped);
    let eta = if total <= done {
        hms(Duration::ZERO)
    } else if worked == 0 {
        "?".to_string()
    } else {
        hms(elapsed.mul_f64(total.saturating_sub(done) as f64 / worked as f64))
    };
    let reused = if skipped > 0 {
        format!(" ({skipped} reused)")
    } else {
        String::new()
    };
    format!(
        "{what}: {done}/{total} {unit}{reused}, {} elapsed, eta {eta}",
        hms(elapsed)
    )
}

impl Progress {
    /// Progress over `total` `unit`s (e.g. `runs`) of the job `what` (the plain lines' prefix),
    /// drawn with the `indicatif` template `template` on a terminal.
    pub fn new(what: &str, total: u64, unit: &str, template: &str, display: Display) -> Progress {
        if display == Display::Hidden {
            return Progress {
                bar: None,
                plain: None,
                ticker: None,
            };
        }
        if std::io::stderr().is_terminal() {
            let b = indicatif::ProgressBar::new(total);
            b.set_style(
                indicatif::ProgressStyle::with_template(template)
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            return Progress {
                bar: Some(b),
                plain: None,
                ticker: None,
            };
        }
        Progress::plain(
            what,
            total,
            unit,
            PLAIN_INTERVAL,
            Box::new(std::io::stderr()),
        )
    }

    /// Plain lines only, every `interval`, into `sink` (what [`Progress::new`] does when stderr
    /// is not a terminal).
    pub fn plain(
        what: &str,
        total: u64,
        unit: &str,
        interval: Duration,
        sink: Box<dyn Write + Send>,
    ) -> Progress {
        let plain = Arc::new(Plain {
            what: what.to_string(),
            unit: unit.to_string(),
            total,
            done: AtomicU64::new(0),
            skipped: AtomicU64::new(0),
            start: Instant::now(),
            stop: Mutex::new(false),
            wake: Condvar::new(),
            sink: Mutex::new(sink),
            printed: AtomicU64::new(0),
        });
        let p = Arc::clone(&plain);
        let ticker = std::thread::spawn(move || {
            let mut next = interval;
            let Ok(mut stop) = p.stop.lock() else { return };
            loop {
                // a stop that came before this thread first took the lock sent no wake-up
                if *stop {
                    return;
                }
                let left = next.saturating_sub(p.start.elapsed());
                let Ok((s, _)) = p.wake.wait_timeout(stop, left) else {
                    return;
                };
                stop = s;
                if *stop {
                    return;
                }
                if p.start.elapsed() >= next {
                    p.print();
                    next += interval;
                }
            }
        });
        Progress {
            bar: None,
            plain: Some(plain),
            ticker: Some(ticker),
        }
    }

    /// `n` more units done.
    pub fn inc(&self, n: u64) {
        if let Some(b) = &self.bar {
            b.inc(n);
        }
        if let Some(p) = &self.plain {
            p.done.fetch_add(n, Ordering::Relaxed);
        }
    }

    /// `n` more units done that took no time (reused results): counted as done, left out of
    /// the eta's rate.
    pub fn skip(&self, n: u64) {
        if let Some(b) = &self.bar {
            b.inc(n);
            // indicatif's eta comes from its own rate; restart it from the reused position
            b.reset_eta();
        }
        if let Some(p) = &self.plain {
            p.done.fetch_add(n, Ordering::Relaxed);
            p.skipped.fetch_add(n, Ordering::Relaxed);
        }
    }

    /// Print `line` on stderr without breaking the bar.
    pub fn note(&self, line: &str) {
        match &self.bar {
            Some(b) => b.println(line),
            None => eprintln!("{line}"),
        }
    }

    /// Stop: clear the bar, or stop the plain lines, printing a last one if any was printed
    /// (a job shorter than one interval stays silent).
    pub fn finish(mut self) {
        self.stop();
    }

    fn stop(&mut self) {
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
        if let Some(p) = self.plain.take() {
            if let Ok(mut s) = p.stop.lock() {
                *s = true;
            }
            p.wake.notify_all();
            if let Some(t) = self.ticker.take() {
                let _ = t.join();
            }
            if p.printed.load(Ordering::Relaxed) > 0 {
                p.print();
            }
        }
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        self.stop();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plain_line_counts_and_extrapolates() {
        assert_eq!(
            plain_line("sweep", 0, 150, "runs", Duration::from_secs(5)),
            "sweep: 0/150 runs, 00:00:05 elapsed, eta ?"
        );
        assert_eq!(
            plain_line("sweep", 12, 150, "runs", Duration::from_secs(100)),
            "sweep: 12/150 runs, 00:01:40 elapsed, eta 00:19:10"
        );
        assert_eq!(
            plain_line("x", 3, 3, "runs", Duration::from_secs(3725)),
            "x: 3/3 runs, 01:02:05 elapsed, eta 00:00:00"
        );
        // 100 reused in no time, 10 worked on in 100 s: 40 left take 400 s
        assert_eq!(
            plain_line_skipped("sweep", 110, 100, 150, "runs", Duration::from_secs(100)),
            "sweep: 110/150 runs (100 reused), 00:01:40 elapsed, eta 00:06:40"
        );
        assert_eq!(
            plain_line_skipped("sweep", 100, 100, 150, "runs", Duration::from_secs(1)),
            "sweep: 100/150 runs (100 reused), 00:00:01 elapsed, eta ?"
        );
    }

    #[derive(Clone, Default)]
    struct Buf(Arc<Mutex<Vec<u8>>>);
    impl Write for Buf {
        fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
            self.0.lock().expect("buffer").extend_from_slice(b);
            Ok(b.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn plain_lines_come_at_a_steady_rate_and_stop() {
        let buf = Buf::default();
        let p = Progress::plain(
            "job",
            4,
            "runs",
            Duration::from_millis(40),
            Box::new(buf.clone()),
        );
        p.inc(1);
        std::thread::sleep(Duration::from_millis(150));
        p.inc(3);
        p.finish();
        let text = String::from_utf8(buf.0.lock().expect("buffer").clone()).expect("utf8");
        let lines: Vec<&str> = text.lines().collect();
        assert!(lines.len() >= 3, "{text}");
        assert!(lines[0].starts_with("job: 1/4 runs, "), "{text}");
        assert!(
            lines.last().is_some_and(|l| l.starts_with("job: 4/4 runs")),
            "{text}"
        );
        // a job shorter than one interval prints nothing
        let quiet = Buf::default();
        let p = Progress::plain(
            "job",
            1,
            "runs",
            Duration::from_secs(60),
            Box::new(quiet.clone()),
        );
        p.inc(1);
        drop(p);
        assert!(quiet.0.lock().expect("buffer").is_empty());
    }
}
