//! `servogp report` on small real experiments: the tables' numbers on runs
//! whose best J were set by hand (decade boundaries, a penalized and a
//! non-finite run, a configuration with no finished run), the errors on
//! directories that hold no experiment, and the HTML page, checked as XML
//! and, where Chromium is installed, rendered headless (screenshot kept).

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

use crate::browser::render_in_chromium;
use crate::common::{json_of, servogp, servogp_ok};

/// Runs a tiny experiment `e` in `dir` (about a second).
fn tiny_experiment(dir: &Path, configs: &str, reps: &str) -> PathBuf {
    servogp_ok(
        &[
            "experiment",
            "--configs",
            configs,
            "--reps",
            reps,
            "--pop",
            "20",
            "--gens",
            "2",
            "--out",
            "e",
        ],
        dir,
    );
    dir.join("e")
}

/// Sets the best-of-run J in a run's run.json, unpenalized (its MSE the
/// same; `None`: +∞, written as `null`).
fn set_best_j(run_dir: &Path, j: Option<f64>) {
    edit_best(run_dir, |best| {
        best["j"] = j.map_or(Value::Null, |j| serde_json::json!(j));
        best["mse"] = best["j"].clone();
    });
}

/// Edits the `best` record of a run's run.json.
fn edit_best(run_dir: &Path, edit: impl FnOnce(&mut Value)) {
    let path = run_dir.join("run.json");
    let mut record: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    edit(&mut record["best"]);
    std::fs::write(&path, serde_json::to_string_pretty(&record).unwrap()).unwrap();
}

/// The column of configuration `name` in a table's JSON.
fn column<'a>(table: &'a Value, name: &str) -> &'a Value {
    table["columns"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["config"] == name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

#[test]
fn report_tables_count_edited_runs_exactly() {
    let tmp = tempfile::tempdir().unwrap();
    let e = tiny_experiment(tmp.path(), "NA02,F02a,NA01,F03a", "4");
    let runs = e.join("runs");
    let just_below_1e6 = f64::from_bits(1e-6f64.to_bits() - 1);
    for (rep, j) in [1e-6, just_below_1e6, 1e-22, 0.1].into_iter().enumerate() {
        set_best_j(&runs.join(format!("NA02-r{rep:03}")), Some(j));
    }
    for (rep, j) in [None, None, Some(1e-10), Some(5e-12)]
        .into_iter()
        .enumerate()
    {
        set_best_j(&runs.join(format!("F02a-r{rep:03}")), j);
    }
    // Penalized: J is its MSE plus the penalty.
    edit_best(&runs.join("F02a-r000"), |best| {
        best["j"] = serde_json::json!(1e6 + 0.5);
        best["mse"] = serde_json::json!(0.5);
    });
    // F03a: penalized by the record, not by J ≥ 1e6: a penalty of 5 set in
    // the run's fitness, and an unpenalized J of 2e6 (J = MSE).
    edit_best(&runs.join("F03a-r000"), |best| {
        best["j"] = serde_json::json!(0.25 + 5.0);
        best["mse"] = serde_json::json!(0.25);
    });
    set_best_j(&runs.join("F03a-r001"), Some(2e6));
    // Its other two are missing (a real run of 2 generations may be penalized itself).
    for rep in 2..4 {
        std::fs::remove_file(runs.join(format!("F03a-r{rep:03}/run.json"))).unwrap();
    }
    // NA01 has no finished run: its four are missing.
    for rep in 0..4 {
        std::fs::remove_file(runs.join(format!("NA01-r{rep:03}/run.json"))).unwrap();
    }

    let out = servogp_ok(
        &["report", "e", "--out", "r", "--no-champions", "--json"],
        tmp.path(),
    );
    let summary = json_of(&out);
    assert_eq!(summary["runs_finished"], 10);
    assert_eq!(summary["runs_missing"], 6);
    assert_eq!(summary["champions"], 0);
    let r = tmp.path().join("r");
    let read_json = |name: &str| -> Value {
        serde_json::from_str(&std::fs::read_to_string(r.join(name)).unwrap()).unwrap()
    };

    let t4 = read_json("table4.json");
    let na02 = column(&t4, "NA02");
    assert_eq!(na02["runs_counted"], 4);
    assert_eq!(na02["runs_missing"], 0);
    assert_eq!(na02["j_in_1e-6_1e-5"], 1, "J = 1e-6 opens [1e-6, 1e-5)");
    assert_eq!(na02["j_in_1e-7_1e-6"], 1, "one ulp below 1e-6");
    assert_eq!(na02["j_in_1e-22_1e-21"], 1);
    assert_eq!(na02["j_in_1e-1_1e0"], 1, "J = 0.1 gets its own row");
    assert_eq!(na02["penalized"], 0);
    assert_eq!(na02["better_than_paper_j_min_pid"], 3);
    assert_eq!(
        na02["better_than_pid_ts057"], 1,
        "only 1e-22 beats 3.44e-14"
    );
    assert_eq!(na02["better_than_pid_sweep"], 0);
    assert_eq!(na02["paper_better_than_j_min_pid"], 38);
    assert_eq!(na02["paper_min_j"], 3.94e-22);
    assert_eq!(na02["paper_mean_j"], Value::Null, "the seed lacks it");
    assert_eq!(na02["min_j"], 1e-22);
    let mean = (1e-6 + just_below_1e6 + 1e-22 + 0.1) / 4.0;
    // serde_json's reader may round a digit string by an ulp: compare closely, not bit for bit.
    let ours = na02["mean_j_finite"].as_f64().unwrap();
    assert!((ours - mean).abs() <= 1e-15 * mean, "{ours} vs {mean}");
    let na01 = column(&t4, "NA01");
    assert_eq!(na01["runs_counted"], 0);
    assert_eq!(na01["runs_missing"], 4);
    assert_eq!(na01["min_j"], Value::Null);
    assert!(
        t4["heading"]
            .as_str()
            .unwrap()
            .contains("4 runs counted, 4 missing")
    );
    let decades: Vec<i64> = t4["decades"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d["d"].as_i64().unwrap())
        .collect();
    assert_eq!(
        decades,
        (0..=21).collect::<Vec<_>>(),
        "extended to [1e-1, 1e0)"
    );

    let t5 = read_json("table5.json");
    let f02a = column(&t5, "F02a");
    assert_eq!(f02a["penalized"], 1);
    assert_eq!(f02a["non_finite"], 1);
    assert_eq!(f02a["j_in_1e-10_1e-9"], 1);
    assert_eq!(f02a["j_in_1e-12_1e-11"], 1, "the range extends to the data");
    assert_eq!(f02a["better_than_pid_ts057_nopenalty"], 2);
    assert_eq!(
        f02a["better_than_pid_ts057"], 2,
        "the penalized PID is beaten by the unpenalized runs"
    );
    assert_eq!(f02a["paper_better_than_j_min_pid"], 16);
    assert_eq!(f02a["min_j"], 5e-12);
    assert_eq!(f02a["paper_counts"][0]["runs"], 32, "F02a, [1e-2, 1e-1)");
    // The paper's decade counts stand beside ours, row by row.
    assert_eq!(f02a["paper_j_in_1e-2_1e-1"], 32);
    assert_eq!(f02a["paper_j_in_1e-10_1e-9"], 0, "the paper's ninth row");
    assert_eq!(
        na02["paper_j_in_1e-3_1e-2"],
        Value::Null,
        "NA02's column is incomplete"
    );
    assert_eq!(column(&t4, "NA01")["paper_j_in_1e-22_1e-21"], Value::Null);
    let f03a = column(&t5, "F03a");
    assert_eq!(
        f03a["penalized"], 1,
        "J = MSE + 5: the record says penalized"
    );
    assert_eq!(
        f03a["j_in_1e6_1e7"], 1,
        "an unpenalized J of 2e6 has its decade"
    );
    assert_eq!(f03a["paper_mean_j"], 30.2e-4);
    assert_eq!(
        na02["paper_counts"],
        Value::Null,
        "the seed's NA02 column is incomplete"
    );

    let md4 = std::fs::read_to_string(r.join("table4.md")).unwrap();
    assert!(md4.contains("| J ∈ [1e-6, 1e-5) | 1 | 0 |"), "{md4}");
    assert!(
        md4.contains("its table has no row for J ∈ [1e-1, 1e0), [1e-20, 1e-19)"),
        "{md4}"
    );
    assert!(
        md4.contains("| runs missing (in flight or not started) | 0 | 4 |"),
        "{md4}"
    );
    let md5 = std::fs::read_to_string(r.join("table5.md")).unwrap();
    assert!(
        md5.contains("| penalized (J includes the penalty) | 1 | 1 |"),
        "{md5}"
    );
    assert!(
        md5.contains("| paper: J ∈ [1e-2, 1e-1) | 32 | 43 |"),
        "{md5}"
    );
    assert!(md5.contains("| non-finite J | 1 |"), "{md5}");
    let csv4 = std::fs::read_to_string(r.join("table4.csv")).unwrap();
    assert!(csv4.starts_with("row,NA02,NA01\n"), "{csv4}");
    assert!(
        !csv4.contains("paper_j_in"),
        "no column of this Table 4 has the paper's counts, so no paired row: {csv4}"
    );
    assert!(csv4.contains("\nj_in_1e-22_1e-21,1,0\n"), "{csv4}");
    assert!(csv4.contains("\nruns_missing,0,4\n"), "{csv4}");

    let html = std::fs::read_to_string(r.join("report.html")).unwrap();
    assert!(
        html.contains("10 of 16 runs have finished; 6 are missing"),
        "the partial experiment is said"
    );
    assert!(html.contains("Skipped (<code>--no-champions</code>)"));
    // A decade label never breaks across lines (a no-break space after its comma).
    assert!(
        html.contains("<span class=\"nw\">J ∈ [1e-6, 1e-5)</span>"),
        "decade labels hold together"
    );

    // Figure 15 draws the paper's Table 5 means beside ours, Figure 7 its Table 4 minima.
    let classes = crate::common::svg_classes(&r.join("fig15-strip-real.svg"));
    assert!(
        classes.iter().any(|c| c == "series-paper-mean"),
        "{classes:?}"
    );
    assert!(!classes.iter().any(|c| c == "series-paper-min"));
    let classes = crate::common::svg_classes(&r.join("fig7-strip-ideal.svg"));
    assert!(
        classes.iter().any(|c| c == "series-paper-min"),
        "{classes:?}"
    );
    // Our PID's sweep minimum, 1.8e-32, is marked at the edge, not drawn to scale.
    let svg = std::fs::read_to_string(r.join("fig7-strip-ideal.svg")).unwrap();
    assert!(
        svg.contains("our PID, sweep minimum, right half: 1.76e-32")
            && svg.contains("(off the scale: marks at the bottom)"),
        "the legend says where the sweep minimum is"
    );
}

/// Every local link (`href`) of the page at `html` names a file that exists.
fn assert_links_resolve(html: &Path) {
    let text = std::fs::read_to_string(html).unwrap();
    let dir = html.parent().unwrap();
    let mut checked = 0;
    for part in text.split("href=\"").skip(1) {
        let target = &part[..part.find('"').unwrap()];
        if target.starts_with('#') || target.contains("://") {
            continue;
        }
        assert!(
            dir.join(target).is_file(),
            "{}: the link {target} leads nowhere",
            html.display()
        );
        checked += 1;
    }
    assert!(checked > 0, "the page links its files");
}

#[test]
fn report_without_cycle_data_links_only_what_it_keeps_and_says_how_to_get_the_rest() {
    let tmp = tempfile::tempdir().unwrap();
    let e = tiny_experiment(tmp.path(), "NA02", "1");
    servogp_ok(&["report", "e", "--no-cycle-data", "--json"], tmp.path());
    let report = e.join("report");
    let champion = report.join("champion-ideal");
    for gone in ["track.csv", "composite-a.csv", "explain.csv"] {
        assert!(!champion.join(gone).exists(), "{gone} not kept");
    }
    for kept in ["sensitivity.csv", "explain-coefficients.csv", "track.png"] {
        assert!(champion.join(kept).is_file(), "{kept} kept");
    }
    let html = std::fs::read_to_string(report.join("report.html")).unwrap();
    assert!(html.contains(
        "Its per-cycle data (track.csv) are not kept with this report (--no-cycle-data)"
    ));
    assert!(html.contains("href=\"champion-ideal/explain-coefficients.csv\""));
    assert_links_resolve(&report.join("report.html"));
}

#[test]
fn report_refuses_directories_without_an_experiment() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::create_dir(tmp.path().join("empty")).unwrap();
    std::fs::create_dir(tmp.path().join("foreign")).unwrap();
    std::fs::write(tmp.path().join("foreign/run.json"), "{}").unwrap();
    std::fs::create_dir(tmp.path().join("broken")).unwrap();
    std::fs::write(tmp.path().join("broken/experiment.json"), "not json").unwrap();
    for dir in ["missing", "empty", "foreign", "broken"] {
        let out = servogp(&["report", dir, "--no-champions"], tmp.path());
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{dir}: {stderr}");
        assert!(
            stderr.contains(dir),
            "{dir}: the error names the path: {stderr}"
        );
        assert!(!stderr.contains("panicked"), "{dir}: {stderr}");
        assert!(
            !tmp.path().join(dir).join("report").exists(),
            "{dir}: nothing written"
        );
    }
}

#[test]
fn report_html_with_champions_holds_every_figure_and_renders_in_chromium() {
    let tmp = tempfile::tempdir().unwrap();
    let e = tiny_experiment(tmp.path(), "NA02,F02b", "2");
    let out = servogp_ok(&["report", "e", "--json"], tmp.path());
    let summary = json_of(&out);
    assert_eq!(summary["champions"], 2, "ideal and real-b");
    let report = e.join("report");
    let html_path = report.join("report.html");
    let html = std::fs::read_to_string(&html_path).unwrap();
    let ids: Vec<String> = summary["figures"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["id"].as_str().unwrap().to_string())
        .collect();
    for id in [
        "fig7-strip-ideal",
        "fig15-strip-real",
        "fig8-learning",
        "bloat",
        "timing",
        "champion-ideal-track",
        "champion-ideal-composite-a",
        "champion-ideal-sensitivity",
        "champion-ideal-explain",
        "champion-ideal-tree-raw",
        "champion-real-b-tree-simplified",
    ] {
        assert!(ids.iter().any(|i| i == id), "figure {id} listed: {ids:?}");
    }
    // The page is well-formed XML: every figure is an inline <svg> inside its <figure id>.
    let options = roxmltree::ParsingOptions {
        allow_dtd: true,
        ..Default::default()
    };
    let doc =
        roxmltree::Document::parse_with_options(&html, options).expect("report.html parses as XML");
    for id in &ids {
        let figure = doc
            .descendants()
            .find(|n| n.attribute("id") == Some(id.as_str()))
            .unwrap_or_else(|| panic!("no element with id {id}"));
        assert_eq!(figure.tag_name().name(), "figure");
        assert!(
            figure.descendants().any(|n| n.tag_name().name() == "svg"),
            "figure {id} has its inline SVG"
        );
    }
    for table in ["table4", "table5", "configurations"] {
        assert!(
            doc.descendants().any(|n| n.attribute("id") == Some(table)),
            "{table}"
        );
    }
    assert!(
        html.contains("difference equation"),
        "the simplified forms are shown"
    );
    assert!(!html.contains("<script"), "no JavaScript");
    assert!(!html.contains("http://") || html.contains("http://www.w3.org/2000/svg"));
    assert!(!html.contains("https://"), "no network resource");
    for f in summary["figures"].as_array().unwrap() {
        let svg = PathBuf::from(f["svg"].as_str().unwrap());
        let svg = if svg.is_absolute() {
            svg
        } else {
            tmp.path().join(svg)
        };
        assert!(
            svg.exists() && svg.with_extension("png").exists(),
            "{svg:?}"
        );
    }

    assert_links_resolve(&html_path);
    render_in_chromium(&html_path, &ids, tmp.path(), "report-screenshot.png");
}

/// Each run records the commit its binary was built from and the CPU it
/// ran on; the report sets the runs' commits (every one, with its count,
/// and the runs that record none) beside the checkout's, and a record
/// written before they were recorded still loads.
#[test]
fn the_report_names_the_commits_the_runs_were_written_at() {
    let tmp = tempfile::tempdir().unwrap();
    let e = tiny_experiment(tmp.path(), "NA02", "3");
    let run = |rep: usize| e.join(format!("runs/NA02-r{rep:03}/run.json"));
    let record: Value = serde_json::from_str(&std::fs::read_to_string(run(0)).unwrap()).unwrap();
    let timing = &record["timing"];
    if cfg!(target_os = "linux") {
        let cpu = timing["cpu"].as_str().expect("the CPU is recorded");
        assert!(
            cpu.contains("AVX-512"),
            "{cpu}: it says whether it has AVX-512"
        );
    }
    // Built in a git checkout: the commit is the checkout's HEAD, `-dirty`
    // when the sources differ from it.
    let head = Command::new("git")
        .args(["rev-parse", "HEAD"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string());
    let built = timing["commit"]
        .as_str()
        .map(|c| c.trim_end_matches("-dirty"));
    if let Some(head) = &head {
        assert_eq!(built, Some(head.as_str()), "{timing}");
    }
    let edit = |rep: usize, commit: Option<&str>| {
        let mut r: Value =
            serde_json::from_str(&std::fs::read_to_string(run(rep)).unwrap()).unwrap();
        let t = r["timing"].as_object_mut().unwrap();
        match commit {
            Some(c) => t.insert("commit".into(), Value::from(c)),
            None => t.remove("commit").and(t.remove("cpu")),
        };
        std::fs::write(run(rep), serde_json::to_string_pretty(&r).unwrap()).unwrap();
    };
    edit(0, Some("1111111"));
    edit(1, None);
    edit(2, Some("1111111"));
    servogp_ok(&["report", "e", "--no-champions"], tmp.path());
    let html = std::fs::read_to_string(e.join("report/report.html")).unwrap();
    let line = html
        .lines()
        .find(|l| l.contains("The runs were written at"))
        .expect("a provenance line");
    assert!(line.contains("1111111 (2 runs)"), "{line}");
    assert!(line.contains("not recorded for 1 run"), "{line}");
    // The experiment lies outside any checkout here, so its commit is unknown.
    assert!(
        line.contains(
            "Commit of the git checkout holding the experiment (when there is one): unknown"
        ),
        "{line}"
    );
}

#[test]
fn the_report_sets_the_same_pid_beside_a_multi_slope_study_as_its_summary() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    servogp_ok(
        &[
            "experiment",
            "--configs",
            "NA02",
            "--reps",
            "1",
            "--pop",
            "10",
            "--gens",
            "1",
            "--set",
            "servo.extra_trajectories=[{kind=\"learning\",slope=0.2}]",
            "--out",
            "e",
        ],
        d,
    );
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("e/summary.json")).unwrap()).unwrap();
    let in_summary = &summary["per_config"]["NA02"]["pid"]["at_paper_ts"];
    assert_eq!(in_summary["ts"], 0.57);
    servogp_ok(
        &["report", "e", "--out", "r", "--no-champions", "--json"],
        d,
    );
    let t4: Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("r/table4.json")).unwrap()).unwrap();
    let references = column(&t4, "NA02")["references"].as_array().unwrap();
    let in_report = references
        .iter()
        .find(|r| r["key"] == "pid_ts057")
        .expect("the PID at t_s = 0.57 s is a reference");
    // The mean over both slopes, not the first slope alone.
    assert_eq!(
        in_report["j"], in_summary["outcome"]["j"],
        "{in_report} vs {in_summary}"
    );
    let first_slope_only = servogp_ok(&["pid", "--ts", "0.57", "--json"], d);
    assert_ne!(json_of(&first_slope_only)["j"], in_report["j"]);
}
