//! The figure and data of `servogp explain`: the applied control against
//! its least-squares fits (whole run, inside the fitness windows, the
//! residuals), the per-cycle CSV and the table of coefficients, and the
//! plain-words summary of the fits that `servogp explain` and the report print.

use std::path::Path;

use crate::analysis::explain::{
    CONDITION_LIMIT, Explanation, Fit, Reading, Regressor, WindowControl,
};
use crate::sim::pid::PidGains;
use crate::sim::scenario::Scenario;

use super::chart::{Axis, Chart, Panel, ReferenceLine, Series, Span};
use super::csv::{Cell, Table};
use super::{FigureError, FigureFiles, PALETTE, save};

/// The files written, for the report.
#[derive(Clone, Debug)]
pub struct Written {
    pub figure: FigureFiles,
    pub csv: std::path::PathBuf,
    pub coefficients: std::path::PathBuf,
}

/// Writes the figure and the two CSV files.
pub fn write(
    x: &Explanation,
    scenario: &Scenario,
    label: &str,
    dir: &Path,
) -> Result<Written, FigureError> {
    let figure = save(&chart(x, scenario, label), dir, "explain")?;

    let mut per_cycle = Table::new(&["t", "u", "fit_all", "fit_windows", "fit_pid", "in_window"]);
    for k in 0..x.cycles {
        per_cycle.push(vec![
            Cell::from(x.t[k]),
            Cell::from(x.control[k]),
            Cell::from(x.all.fitted[k]),
            Cell::from(x.windows.fitted[k]),
            Cell::from(x.pid_only.fitted[k]),
            Cell::from(x.in_window[k]),
        ]);
    }
    let csv = dir.join("explain.csv");
    per_cycle.write(&csv).map_err(|source| FigureError::Write {
        path: csv.clone(),
        source,
    })?;

    // Dropped regressors, and those a fit does not use, are empty cells.
    let cell = |v: Option<f64>| v.map_or(Cell::from(""), Cell::from);
    let mut table = Table::new(&["regressor", "all", "windows", "pid_only"]);
    for r in Regressor::ALL {
        table.push(vec![
            Cell::from(r.name()),
            cell(x.all.coefficient(r)),
            cell(x.windows.coefficient(r)),
            cell(x.pid_only.coefficient(r)),
        ]);
    }
    // One row per figure of a fit, a column per fit.
    let fits = [&x.all, &x.windows, &x.pid_only];
    type Figure = fn(&Fit) -> Cell;
    let rows: [(&str, Figure); 5] = [
        ("r_squared", |f| {
            f.r_squared.map_or(Cell::from(""), Cell::from)
        }),
        ("rms_residual", |f| Cell::from(f.rms_residual)),
        ("rows", |f| Cell::from(f.rows)),
        ("condition_number", |f| Cell::from(f.condition_number)),
        ("ill_conditioned", |f| Cell::from(f.ill_conditioned)),
    ];
    for (name, value) in rows {
        let mut row = vec![Cell::from(name)];
        row.extend(fits.map(value));
        table.push(row);
    }
    let coefficients = dir.join("explain-coefficients.csv");
    table
        .write(&coefficients)
        .map_err(|source| FigureError::Write {
            path: coefficients.clone(),
            source,
        })?;
    Ok(Written {
        figure,
        csv,
        coefficients,
    })
}

/// u against the fits: the whole run, the windows, the residuals.
pub fn chart(x: &Explanation, scenario: &Scenario, label: &str) -> Chart {
    let spans: Vec<Span> = scenario
        .window_seconds()
        .iter()
        .map(|&[from, to]| Span { from, to })
        .collect();
    let curve = |values: &[f64]| -> Vec<(f64, f64)> {
        x.t.iter().copied().zip(values.iter().copied()).collect()
    };
    // Outside the windows NaN, which breaks the line.
    let in_windows = |values: &[f64]| -> Vec<f64> {
        values
            .iter()
            .zip(&x.in_window)
            .map(|(&v, &w)| if w { v } else { f64::NAN })
            .collect()
    };
    let residual = |fit: &Fit| -> Vec<f64> {
        x.control
            .iter()
            .zip(&fit.fitted)
            .map(|(u, f)| u - f)
            .collect()
    };
    let control = Series::new("control", "u (applied)", PALETTE[0], curve(&x.control));
    let shaded = |mut panel: Panel| {
        panel.spans = spans.clone();
        panel.span_label = "fitness windows".into();
        panel
    };

    let mut whole = shaded(Panel::new(
        &format!(
            "u and its fits, whole run (R² all {}, PID only {}): {}",
            r_squared(&x.all),
            r_squared(&x.pid_only),
            reading_advice(x.reading())
        ),
        Axis::linear("t (s)"),
        Axis::linear("u (force / K)"),
    ));
    whole.series = vec![
        control.clone(),
        Series::new(
            "fit",
            &format!("fit, all regressors ({})", conditioning(&x.all)),
            PALETTE[1],
            curve(&x.all.fitted),
        )
        .dashed(),
        Series::new(
            "fit-pid",
            &format!("fit, PID only ({})", conditioning(&x.pid_only)),
            PALETTE[2],
            curve(&x.pid_only.fitted),
        )
        .dashed(),
    ];

    let (from, to) = spans
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), s| {
            (a.min(s.from), b.max(s.to))
        });
    let mut zoom = shaded(Panel::new(
        &format!(
            "inside the fitness windows: u and the window fit (R² {})",
            r_squared(&x.windows)
        ),
        Axis::linear("t (s)").over(from, to),
        Axis::linear("u (force / K)"),
    ));
    zoom.series = vec![
        Series::new(
            "control",
            "u (applied)",
            PALETTE[0],
            curve(&in_windows(&x.control)),
        ),
        Series::new(
            "fit-windows",
            &format!("window fit ({})", conditioning(&x.windows)),
            PALETTE[3],
            curve(&x.windows.fitted),
        )
        .dashed(),
    ];
    zoom.references = x
        .window_control
        .iter()
        .map(|w| {
            ReferenceLine::new(
                format!("mean u in ({}, {}] = {}", w.from, w.to, significant(w.mean)),
                w.mean,
            )
        })
        .collect();

    let (all_residual, window_residual) = (residual(&x.all), residual(&x.windows));
    let mut residuals = shaded(Panel::new(
        "residuals u − fit",
        Axis::linear("t (s)"),
        Axis::linear("u − fit (force / K)"),
    ));
    residuals.series = vec![
        Series::new(
            "residual",
            "all regressors",
            PALETTE[4],
            curve(&all_residual),
        ),
        Series::new(
            "residual-windows",
            "window fit",
            PALETTE[5],
            curve(&window_residual),
        ),
    ];

    Chart::new(
        &format!("servogp explain: the control u and its least-squares fits ({label})"),
        vec![whole, zoom, residuals],
    )
}

/// A fit's condition number for a legend: `κ 12`, or `κ 3.1e7 > 100` when ill-conditioned.
pub fn conditioning(fit: &Fit) -> String {
    let kappa = format!("κ {}", Sig2(fit.condition_number));
    if fit.ill_conditioned {
        format!("{kappa} > {CONDITION_LIMIT}")
    } else if fit.condition_number > CONDITION_LIMIT {
        format!("{kappa}, an exact fit")
    } else {
        kappa
    }
}

/// Two significant digits, scientific outside 0.01 … 1000.
struct Sig2(f64);

impl std::fmt::Display for Sig2 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let x = self.0;
        if !x.is_finite() || x == 0.0 {
            write!(f, "{x}")
        } else if (0.01..1000.0).contains(&x.abs()) {
            let decimals = (1 - x.abs().log10().floor() as i32).max(0) as usize;
            write!(f, "{x:.decimals$}")
        } else {
            write!(f, "{x:.1e}")
        }
    }
}

/// Which fit to read, in a few words for the figure.
fn reading_advice(reading: Reading) -> &'static str {
    match reading {
        Reading::All => "read the all-regressor fit's gains",
        Reading::PidOnly => "read the PID-only fit's gains",
        Reading::None => "no fit's gains can be read one by one",
    }
}

/// Which fit's coefficients to read, and why, as a sentence.
fn reading_sentence(x: &Explanation) -> String {
    let trade = |f: &Fit| {
        let pair: Vec<String> = f
            .most_inflated()
            .iter()
            .map(|c| format!("{} = {}", c.regressor, optional(c.value)))
            .collect();
        if pair.len() == 2 {
            format!(", trading {} against {}", pair[0], pair[1])
        } else {
            String::new()
        }
    };
    let ill = |name: &str, f: &Fit| {
        format!(
            "the {name} fit is ill-conditioned (κ = {} > {CONDITION_LIMIT}){}",
            Sig2(f.condition_number),
            trade(f)
        )
    };
    match x.reading() {
        Reading::All if x.all.condition_number > CONDITION_LIMIT => format!(
            "Read the all-regressor fit's coefficients: it fits u exactly, so they hold although κ = {} > {CONDITION_LIMIT}.",
            Sig2(x.all.condition_number)
        ),
        Reading::All => format!(
            "Read the all-regressor fit's coefficients: it is well conditioned (κ = {} ≤ {CONDITION_LIMIT}).",
            Sig2(x.all.condition_number)
        ),
        Reading::PidOnly => format!(
            "Read the PID-only fit's gains (κ = {}): {}, so its coefficients mean nothing one by one (its R² and fitted curve hold).",
            Sig2(x.pid_only.condition_number),
            ill("all-regressor", &x.all)
        ),
        Reading::None => format!(
            "No fit's coefficients can be read one by one: {} and {} (their R² and fitted curves hold).",
            ill("all-regressor", &x.all),
            ill("PID-only", &x.pid_only)
        ),
    }
}

/// A number with four significant digits (scientific outside 1e-3 … 1e6).
pub fn significant(x: f64) -> String {
    let magnitude = x.abs();
    if x == 0.0 || !x.is_finite() {
        format!("{x}")
    } else if (1e-3..1e6).contains(&magnitude) {
        let decimals = (3 - magnitude.log10().floor() as i32).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.3e}")
    }
}

/// A fit's R² with six decimals, "n/a" when u does not vary.
pub fn r_squared(fit: &Fit) -> String {
    fit.r_squared
        .map_or("n/a".to_string(), |r2| format!("{r2:.6}"))
}

/// The three fits with their report names.
pub fn fits(x: &Explanation) -> [(&'static str, &Fit); 3] {
    [
        ("fit, all regressors", &x.all),
        ("fit, PID regressors only", &x.pid_only),
        ("fit in the windows", &x.windows),
    ]
}

/// The plain-words reading of the fits.
pub fn summary(x: &Explanation, pid: &PidGains, ts: f64) -> String {
    let gains = |f: &Fit| {
        format!(
            "k_p = {}, k_i = {}, k_d = {}",
            optional(f.gains.kp),
            optional(f.gains.ki),
            optional(f.gains.kd)
        )
    };
    let pid_part = match x.pid_only.r_squared {
        None => format!(
            "u is constant at {} over the whole run",
            significant(x.control[0])
        ),
        Some(r2) if r2 > 0.9999 => format!(
            "u is a PID law with {} (R² = {})",
            gains(&x.pid_only),
            r_squared(&x.pid_only)
        ),
        Some(r2) => format!(
            "about {} of u's variance is a PID law with {}",
            percent(r2),
            gains(&x.pid_only)
        ),
    };
    let all_part = x.all.r_squared.map_or(String::new(), |r2| {
        format!(
            "; all {} regressors explain {}",
            Regressor::ALL.len(),
            percent(r2)
        )
    });
    let pid_reference = format!(
        " (the PID at t_s = {ts} s has k_p = {}, k_i = {}, k_d = {})",
        significant(pid.kp),
        significant(pid.ki),
        significant(pid.kd)
    );
    let saturation = if x.saturated_cycles > 0 {
        format!(
            " The control range clamps u in {} of the {} cycles ({}).",
            x.saturated_cycles,
            x.cycles,
            percent(x.saturated_cycles as f64 / x.cycles as f64)
        )
    } else {
        String::new()
    };
    format!(
        "{pid_part}{all_part}{pid_reference}. {} {}{saturation}",
        reading_sentence(x),
        windows_sentence(&x.window_control, &x.windows)
    )
}

/// What the control does inside the fitness windows.
fn windows_sentence(windows: &[WindowControl], fit: &Fit) -> String {
    let at = |w: &WindowControl| format!("{} in ({}, {}]", significant(w.mean), w.from, w.to);
    let levels: Vec<String> = windows.iter().map(at).collect();
    // "Nearly constant": its spread is under 5 % of its level in every window.
    let steady = windows.iter().all(|w| w.std <= 0.05 * w.mean.abs());
    let fitted = fit.r_squared.map_or(String::new(), |_| {
        let caveat = if fit.ill_conditioned {
            format!(
                " (ill-conditioned, κ = {}: its coefficients mean nothing one by one)",
                Sig2(fit.condition_number)
            )
        } else {
            String::new()
        };
        format!("; the window fit explains {}{caveat}", percent_of(fit))
    });
    if steady {
        format!(
            "Inside the windows u is nearly constant at {}{fitted}.",
            levels.join(" and ")
        )
    } else {
        let spreads: Vec<String> = windows
            .iter()
            .map(|w| {
                format!(
                    "{} ± {} (mean ± std) in ({}, {}]",
                    significant(w.mean),
                    significant(w.std),
                    w.from,
                    w.to
                )
            })
            .collect();
        format!(
            "Inside the windows u is not constant: {}{fitted}.",
            spreads.join(", ")
        )
    }
}

/// A coefficient or gain, "dropped" where the fit left the regressor out.
pub fn optional(x: Option<f64>) -> String {
    x.map_or("dropped".to_string(), significant)
}

/// A fit's R² in per cent.
fn percent_of(fit: &Fit) -> String {
    fit.r_squared.map_or("n/a".to_string(), percent)
}

/// A share as "97.3 %" (more digits near 100 %).
fn percent(share: f64) -> String {
    if share > 0.999 && share < 1.0 {
        format!("{:.4} %", 100.0 * share)
    } else {
        format!("{:.1} %", 100.0 * share)
    }
}
