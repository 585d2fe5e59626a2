//! `servogp compare` on small real experiments: every champion is scored
//! as `servogp eval` scores it under the paper's fitness (whatever fitness
//! options its variant trained with), the settings each variant changes
//! are named, missing runs are noted, the result does not depend on the
//! number of threads, and every figure, table and the page are written.

use std::path::Path;

use serde_json::Value;

use crate::browser::render_in_chromium;
use crate::common::{csv_rows, eval_j, servogp_ok};

/// A tiny experiment of NA02 × 3 in `dir/NAME` with `extra` settings (about a second).
fn tiny(dir: &Path, name: &str, extra: &[&str]) {
    let mut args = vec![
        "experiment",
        "--configs",
        "NA02",
        "--reps",
        "3",
        "--pop",
        "30",
        "--gens",
        "3",
        "--threads",
        "1",
        "--out",
        name,
    ];
    args.extend_from_slice(extra);
    servogp_ok(&args, dir);
}

#[test]
fn compare_scores_every_champion_as_eval_does_under_the_paper_fitness() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    tiny(d, "base", &[]);
    tiny(d, "dt", &["--set", "gp.parsimony=double-tournament"]);
    // Trained on two slopes with the direction-change penalty: scored on one, with Z alone.
    tiny(
        d,
        "strict",
        &[
            "--set",
            "servo.fitness.oscillation=direction-changes",
            "--set",
            "servo.fitness.direction_change_limit=2",
            "--set",
            "servo.extra_trajectories=[{kind=\"learning\",slope=0.2}]",
        ],
    );
    // One run of `dt` has not finished.
    std::fs::remove_file(d.join("dt/runs/NA02-r002/run.json")).unwrap();

    let out = servogp_ok(
        &[
            "compare",
            "base",
            "dt",
            "strict",
            "--out",
            "c1",
            "--slope-points",
            "5",
            "--threads",
            "1",
            "--json",
        ],
        d,
    );
    let report: Value = serde_json::from_slice(&out.stdout).unwrap();
    let variants = report["variants"].as_array().unwrap();
    assert_eq!(variants.len(), 3);
    assert_eq!(variants[0]["changes"], serde_json::json!([]));
    assert_eq!(
        variants[1]["changes"],
        serde_json::json!(["gp.parsimony = \"double-tournament\""])
    );
    let strict: Vec<&str> = variants[2]["changes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_str().unwrap())
        .collect();
    assert!(
        strict.contains(&"servo.fitness.oscillation = \"direction-changes\""),
        "{strict:?}"
    );
    assert!(
        strict.contains(&"servo.fitness.direction_change_limit = 2"),
        "{strict:?}"
    );
    assert_eq!(
        report["notes"],
        serde_json::json!(["dt: 2 of 3 runs have finished; the others are left out."])
    );

    let c1 = d.join("c1");
    for file in [
        "compare.html",
        "compare.md",
        "compare.json",
        "summary.csv",
        "runs.csv",
        "slopes.csv",
        "fitness.svg",
        "fitness.png",
        "slopes.svg",
        "slopes.png",
        "cost.svg",
        "learning.svg",
        "learning.png",
        "learning.csv",
        "cost.png",
        "below-j-min-pid.svg",
        "below-j-min-pid.png",
        "below-j-min-pid.csv",
    ] {
        assert!(c1.join(file).is_file(), "{file} written");
    }
    let rows = csv_rows(&c1.join("runs.csv"));
    assert_eq!(rows.len(), 3 + 2 + 3);
    for row in &rows {
        let run = format!("{}/runs/NA02-r{:0>3}", row["variant"], row["rep"]);
        let j: f64 = row["j_learning"].parse().unwrap();
        assert_eq!(
            j.to_bits(),
            eval_j(
                &[
                    "--config",
                    "NA02",
                    "--expr-file",
                    &format!("{run}/best.sexp")
                ],
                d
            )
            .to_bits(),
            "{run}: J on learning"
        );
        let a: f64 = row["j_composite_a"].parse().unwrap();
        let a_eval = eval_j(
            &[
                "--config",
                "NA02",
                "--expr-file",
                &format!("{run}/best.sexp"),
                "--trajectory",
                "composite-a",
            ],
            d,
        );
        assert_eq!(a.to_bits(), a_eval.to_bits(), "{run}: J on composite (a)");
        // Of the five slopes 0.1 … 10×, only factor 1 lies within ½ … 2×.
        let zoom: f64 = row["slope_zoom_unpenalized"].parse().unwrap();
        assert_eq!(zoom, if j < 1e6 { 1.0 } else { 0.0 }, "{run}: zoom share");
        assert_eq!(
            row["j_zoom_worst"], row["j_learning"],
            "{run}: zoom worst J"
        );
        let nodes: usize = row["nodes"].parse().unwrap();
        let sexp = std::fs::read_to_string(d.join(&run).join("best.sexp")).unwrap();
        assert_eq!(
            nodes,
            codegen::parse(sexp.trim()).unwrap().len(),
            "{run}: nodes"
        );
    }
    // The slope grid's middle point (factor 1 of 0.1 … 10) is the learning trajectory itself.
    let slopes = csv_rows(&c1.join("slopes.csv"));
    for row in rows.iter().filter(|r| r["variant"] == "strict") {
        let at_one: Vec<_> = slopes
            .iter()
            .filter(|s| s["variant"] == "strict" && s["rep"] == row["rep"] && s["factor"] == "1")
            .collect();
        assert_eq!(at_one.len(), 1);
        assert_eq!(at_one[0]["j"], row["j_learning"]);
    }
    let at_slope_10x: f64 = slopes
        .iter()
        .find(|s| s["variant"] == "base" && s["rep"] == "0" && s["factor"] == "10")
        .unwrap()["j"]
        .parse()
        .unwrap();
    let direct = eval_j(
        &[
            "--config",
            "NA02",
            "--expr-file",
            "base/runs/NA02-r000/best.sexp",
            "--set",
            "servo.trajectory.slope=1",
        ],
        d,
    );
    assert_eq!(
        at_slope_10x.to_bits(),
        direct.to_bits(),
        "J at slope 0.1 × 10"
    );

    // The learning curves are the medians of the runs' best J so far.
    let curves = csv_rows(&c1.join("learning.csv"));
    let best_per_generation: Vec<Vec<f64>> = (0..3)
        .map(|rep| {
            let run = d.join(format!("base/runs/NA02-r{rep:03}/run.json"));
            let record: Value =
                serde_json::from_str(&std::fs::read_to_string(run).unwrap()).unwrap();
            record["per_generation"]
                .as_array()
                .unwrap()
                .iter()
                .map(|g| g["best_j"].as_f64().unwrap())
                .collect()
        })
        .collect();
    for generation in 0..3 {
        let mut so_far: Vec<f64> = best_per_generation
            .iter()
            .map(|js| {
                js[..=generation]
                    .iter()
                    .copied()
                    .fold(f64::INFINITY, f64::min)
            })
            .collect();
        so_far.sort_by(f64::total_cmp);
        let row = curves
            .iter()
            .find(|r| r["variant"] == "base" && r["generation"] == generation.to_string())
            .unwrap();
        assert_eq!(
            row["median_best_so_far_j"].parse::<f64>().unwrap(),
            so_far[1]
        );
        assert_eq!(row["runs"], "3");
    }
    // At the last generation, the best so far is the best of the run.
    let last: Vec<f64> = ["0", "1", "2"]
        .iter()
        .map(|rep| {
            let run = d.join(format!("base/runs/NA02-r00{rep}/run.json"));
            let record: Value =
                serde_json::from_str(&std::fs::read_to_string(run).unwrap()).unwrap();
            record["best"]["j"].as_f64().unwrap()
        })
        .collect();
    for (js, best) in best_per_generation.iter().zip(&last) {
        assert_eq!(js.iter().copied().fold(f64::INFINITY, f64::min), *best);
    }

    // The baseline has no p; the others have one per metric.
    let summary = csv_rows(&c1.join("summary.csv"));
    assert_eq!(summary.len(), 3 * 11);
    for s in &summary {
        assert_eq!(
            s["p_vs_baseline"].is_empty(),
            s["variant"] == "base",
            "{s:?}"
        );
    }
    // Beside each raw p, its corrections over the 2 × 11 tests: never below
    // it, Holm never below Benjamini–Hochberg, and the smallest p times 22 for Holm.
    let tested: Vec<[f64; 3]> = summary
        .iter()
        .filter(|s| !s["p_vs_baseline"].is_empty())
        .map(|s| ["p_vs_baseline", "q_bh", "p_holm"].map(|k| s[k].parse::<f64>().unwrap()))
        .collect();
    assert_eq!(tested.len(), 22);
    for [p, q, h] in &tested {
        assert!(p <= q && q <= h && *h <= 1.0, "p {p}, q {q}, Holm {h}");
    }
    let smallest = tested.iter().min_by(|a, b| a[0].total_cmp(&b[0])).unwrap();
    assert_eq!(smallest[2], (22.0 * smallest[0]).min(1.0));
    // The PID has a column of its own in the strip figures, and every panel of J the paper's J_minPID.
    let classes = crate::common::svg_classes(&c1.join("fitness.svg"));
    for class in ["series-pid", "series-reference", "series-median"] {
        assert!(
            classes.iter().any(|c| c == class),
            "fitness.svg has {class}"
        );
    }
    for figure in ["slopes.svg", "learning.svg"] {
        let text = std::fs::read_to_string(c1.join(figure)).unwrap();
        assert!(text.contains("J_minPID (paper) 9.5e-6"), "{figure}");
    }
    let fitness = std::fs::read_to_string(c1.join("fitness.svg")).unwrap();
    assert!(
        fitness.lines().any(|l| l.trim() == "PID 0.57 s"),
        "the PID's column is named"
    );

    // Another thread count, the same bytes.
    servogp_ok(
        &[
            "compare",
            "base",
            "dt",
            "strict",
            "--out",
            "c2",
            "--slope-points",
            "5",
            "--threads",
            "2",
        ],
        d,
    );
    for file in [
        "summary.csv",
        "runs.csv",
        "slopes.csv",
        "compare.json",
        "compare.md",
    ] {
        assert_eq!(
            std::fs::read(c1.join(file)).unwrap(),
            std::fs::read(d.join("c2").join(file)).unwrap(),
            "{file} differs between 1 and 2 threads"
        );
    }

    // The page is well-formed XML with each figure inline in its <figure>,
    // no script and no network resource, and renders in Chromium.
    let html = std::fs::read_to_string(c1.join("compare.html")).unwrap();
    assert_eq!(html.matches("<svg").count(), 5, "five figures inline");
    let options = roxmltree::ParsingOptions {
        allow_dtd: true,
        ..Default::default()
    };
    let doc = roxmltree::Document::parse_with_options(&html, options)
        .expect("compare.html parses as XML");
    let element = |id: &str| {
        doc.descendants()
            .find(|n| n.attribute("id") == Some(id))
            .unwrap_or_else(|| panic!("the page lacks #{id}"))
    };
    let figures = ["fitness", "slopes", "cost", "learning", "below-j-min-pid"];
    for id in figures {
        let figure = element(id);
        assert_eq!(figure.tag_name().name(), "figure");
        assert!(
            figure.descendants().any(|n| n.tag_name().name() == "svg"),
            "{id} inline"
        );
    }
    for id in [
        "variants-table",
        "below-j-min-pid-table",
        "medians-NA02",
        "ranges-NA02",
    ] {
        assert_eq!(element(id).tag_name().name(), "table");
    }
    assert!(!html.contains("<script") && !html.contains("https://"));
    render_in_chromium(
        &c1.join("compare.html"),
        &figures.map(String::from),
        d,
        "compare-screenshot.png",
    );
    let md = std::fs::read_to_string(c1.join("compare.md")).unwrap();
    assert!(md.contains("## NA02: medians"), "{md}");
    assert!(md.contains("| PID, t_s = 0.57 s |"), "{md}");
    assert!(md.contains("corrected by Benjamini–Hochberg"), "{md}");
    // The share below J_minPID: counted from the champions' J, beside the
    // paper's 38 of 100 for NA02 with its exact interval.
    assert!(
        md.contains("| NA02 | the paper | 38 of 100 (38 %, 95 % CI 28 … 48 %) |"),
        "{md}"
    );
    let shares = csv_rows(&c1.join("below-j-min-pid.csv"));
    for variant in ["base", "dt", "strict"] {
        let below = rows
            .iter()
            .filter(|r| r["variant"] == variant && r["j_learning"].parse::<f64>().unwrap() < 9.5e-6)
            .count();
        let row = shares
            .iter()
            .find(|r| r["variant"] == variant && r["generation"].is_empty())
            .unwrap_or_else(|| panic!("no share of {variant}"));
        assert_eq!(row["below_j_min_pid"], below.to_string(), "{variant}");
        assert_eq!(
            row["runs"],
            rows.iter()
                .filter(|r| r["variant"] == variant)
                .count()
                .to_string()
        );
    }
    let paper = shares.iter().find(|r| r["variant"] == "the paper").unwrap();
    assert_eq!(
        (paper["below_j_min_pid"].as_str(), paper["runs"].as_str()),
        ("38", "100")
    );
}
