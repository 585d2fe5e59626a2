//! Progress of GP runs on stderr: a bar with an ETA on a terminal, a plain
//! line every few seconds otherwise (a log file, a batch job).
//!
//! Generations are numbered from 0, the initial population, as in ECJ: a run
//! of 500 generations evaluates generations 0 … 499. The bar counts
//! generations done ("120/500"), and "gen 119" names the last one evaluated.
//!
//! The ETA of a run is its remaining generations at the pace of the last
//! [`PACE_WINDOW`] generations: trees grow during a run, so the pace of the
//! whole run so far would promise too early an end. An experiment's ETA is
//! its remaining generations (over the runs still to do) at the session's
//! average pace, since every run grows its trees anew from generation 0.

use std::collections::VecDeque;
use std::io::IsTerminal;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use gp::engine::{GenerationStats, Individual, Observer};

/// Generations over which a run's recent pace is measured.
pub const PACE_WINDOW: usize = 10;

/// The experiment a run belongs to, for the experiment-wide part of the progress.
#[derive(Clone, Copy, Debug)]
pub struct ExperimentPosition {
    /// Generations of the selected runs still to do when this process started.
    pub total_generations: usize,
    /// Of those, generations done in the runs this process already finished.
    pub done_generations: usize,
    /// When this process started working on the experiment.
    pub started: Instant,
}

/// Shows one run's progress; an [`Observer`] of its engine.
pub struct RunProgress {
    label: String,
    bar: Option<ProgressBar>,
    /// Where the bar draws once the run has started: until its length is
    /// known it is hidden, or it would show a full `0/0`.
    target: Option<ProgressDrawTarget>,
    plain_every: Duration,
    last_line: Instant,
    done: usize,
    total: usize,
    session_start: Instant,
    session_evaluations: u64,
    /// When each of the last generations ended.
    recent: VecDeque<Instant>,
    experiment: Option<ExperimentPosition>,
    /// Generations this run evaluated in this process (for the experiment's pace).
    session_generations: usize,
}

impl RunProgress {
    /// Progress for the run called `label` (e.g. `NA02 seed 1`); on a terminal
    /// a bar, otherwise a plain line at most every `plain_every`.
    pub fn new(label: String, plain_every: Duration) -> RunProgress {
        let target = std::io::stderr()
            .is_terminal()
            .then(ProgressDrawTarget::stderr);
        RunProgress::drawing_to(label, plain_every, target)
    }

    /// [`RunProgress::new`] with the bar drawn on `target` (`None`: plain lines).
    fn drawing_to(
        label: String,
        plain_every: Duration,
        target: Option<ProgressDrawTarget>,
    ) -> RunProgress {
        let bar = target.as_ref().map(|_| {
            let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::hidden());
            bar.set_style(
                ProgressStyle::with_template(
                    "{elapsed_precise} {prefix} [{bar:25}] {pos}/{len} generations {msg}",
                )
                .expect("valid template")
                .progress_chars("=> "),
            );
            bar
        });
        let now = Instant::now();
        RunProgress {
            label,
            bar,
            target,
            plain_every,
            last_line: now,
            done: 0,
            total: 0,
            session_start: now,
            session_evaluations: 0,
            recent: VecDeque::with_capacity(PACE_WINDOW + 1),
            experiment: None,
            session_generations: 0,
        }
    }

    /// Adds the experiment-wide position and ETA to every update.
    pub fn within(mut self, experiment: ExperimentPosition) -> RunProgress {
        self.experiment = Some(experiment);
        self
    }

    /// Generations this run evaluated in this process.
    pub fn session_generations(&self) -> usize {
        self.session_generations
    }

    /// Removes the bar (before the final report is printed).
    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }

    /// Prints a line above the bar, or on its own without one.
    fn say(&self, line: &str) {
        match &self.bar {
            Some(bar) => bar.println(line),
            None => eprintln!("{line}"),
        }
    }

    /// Seconds left in this run at its recent pace; `None` before two generations.
    fn run_eta(&self) -> Option<f64> {
        let (first, last) = (self.recent.front()?, self.recent.back()?);
        let spans = self.recent.len().checked_sub(1).filter(|&n| n > 0)?;
        let per_generation = last.duration_since(*first).as_secs_f64() / spans as f64;
        Some(per_generation * self.total.saturating_sub(self.done) as f64)
    }

    /// Seconds left in the experiment at this process's average pace.
    fn experiment_eta(&self) -> Option<(f64, f64)> {
        let e = self.experiment?;
        let done = e.done_generations + self.session_generations;
        let elapsed = e.started.elapsed().as_secs_f64();
        let remaining = e.total_generations.saturating_sub(done) as f64;
        let share = done as f64 / e.total_generations.max(1) as f64;
        (done > 0).then(|| (elapsed / done as f64 * remaining, share))
    }

    fn eta_text(&self) -> String {
        let run = self
            .run_eta()
            .map_or("ETA …".to_string(), |s| format!("ETA {}", duration(s)));
        match self.experiment_eta() {
            Some((s, share)) => format!(
                "{run}, experiment {:.0} % ETA {}",
                100.0 * share,
                duration(s)
            ),
            None => run,
        }
    }
}

impl Observer for RunProgress {
    fn started(&mut self, done: usize, total: usize) {
        self.done = done;
        self.total = total;
        if let Some(bar) = &self.bar {
            bar.set_length(total as u64);
            bar.set_position(done as u64);
            bar.set_prefix(self.label.clone());
            if let Some(target) = self.target.take() {
                bar.set_draw_target(target);
            }
        }
        let line = if done > 0 {
            format!(
                "{}: resuming at generation {done} of {total} (generations 0 … {} are done)",
                self.label,
                done - 1
            )
        } else {
            format!("{}: {total} generations", self.label)
        };
        self.say(&line);
        self.last_line = Instant::now();
    }

    fn generation(&mut self, stats: &GenerationStats, best: &Individual) {
        let now = Instant::now();
        self.done = stats.generation + 1;
        self.session_generations += 1;
        self.session_evaluations += stats.evaluations;
        self.recent.push_back(now);
        if self.recent.len() > PACE_WINDOW + 1 {
            self.recent.pop_front();
        }
        let rate = self.session_evaluations as f64
            / now
                .duration_since(self.session_start)
                .as_secs_f64()
                .max(1e-9);
        let figures = format!(
            "best J {:.3e}  gen {} best {:.3e}  mean size {:.0}  {:.0} evals/s",
            best.fitness, stats.generation, stats.best_j, stats.mean_size, rate
        );
        match &self.bar {
            Some(bar) => {
                bar.set_position(self.done as u64);
                bar.set_message(format!("{}  {figures}", self.eta_text()));
            }
            None => {
                let last = self.done >= self.total;
                if last || now.duration_since(self.last_line) >= self.plain_every {
                    eprintln!(
                        "{}: {}/{} generations, {}; {figures}",
                        self.label,
                        self.done,
                        self.total,
                        self.eta_text()
                    );
                    self.last_line = now;
                }
            }
        }
    }
}

/// A duration in seconds as `1h02m`, `3m05s` or `42s`.
fn duration(seconds: f64) -> String {
    let s = seconds.max(0.0).round() as u64;
    match (s / 3600, s % 3600 / 60, s % 60) {
        (0, 0, sec) => format!("{sec}s"),
        (0, min, sec) => format!("{min}m{sec:02}s"),
        (h, min, _) => format!("{h}h{min:02}m"),
    }
}

/// A bar over a known number of steps (simulations of an analysis), on a
/// terminal only, shown once the work has taken [`STEPS_BAR_AFTER`]: a
/// command that ends sooner prints nothing. Shared by worker threads.
pub struct StepProgress {
    bar: Option<ProgressBar>,
}

/// How long an analysis runs before its bar appears.
pub const STEPS_BAR_AFTER: Duration = Duration::from_secs(1);

impl StepProgress {
    /// A bar for `total` steps of `what` (e.g. "simulations").
    pub fn new(what: &str, total: usize) -> StepProgress {
        let bar = std::io::stderr().is_terminal().then(|| {
            let bar =
                ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::hidden());
            bar.set_style(
                ProgressStyle::with_template(&format!(
                    "{{elapsed_precise}} [{{bar:30}}] {{pos}}/{{len}} {what} ETA {{eta}}"
                ))
                .expect("valid template")
                .progress_chars("=> "),
            );
            bar
        });
        StepProgress { bar }
    }

    /// One step done.
    pub fn step(&self) {
        if let Some(bar) = &self.bar {
            bar.inc(1);
            reveal_late(bar);
        }
    }

    /// `done` steps done in all (work that reports running totals).
    pub fn set_done(&self, done: u64) {
        if let Some(bar) = &self.bar {
            bar.set_position(done);
            reveal_late(bar);
        }
    }

    /// Removes the bar.
    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

/// Shows a hidden bar once its work has taken [`STEPS_BAR_AFTER`].
fn reveal_late(bar: &ProgressBar) {
    if bar.is_hidden() && bar.elapsed() >= STEPS_BAR_AFTER {
        bar.set_draw_target(ProgressDrawTarget::stderr());
    }
}
