//! `servogp track`, `sensitivity` and `pid --sweep --plot`: every promised
//! file is written, the SVGs parse and hold their series, and the numbers
//! beside the figures are those `servogp eval` and `servogp pid` report.

use std::path::Path;

use serde_json::Value;

use crate::common::{csv_rows, servogp, servogp_json, servogp_ok, svg_classes};

/// A small controller that tracks the ramp (and crosses zero rarely).
const EXPR: &str = "(+ (* 600 (- R P)) (* 40 (- (U P) P)))";

fn j_of(v: &Value) -> f64 {
    v["j"].as_f64().expect("a finite J")
}

fn assert_png(path: &Path) {
    let bytes = std::fs::read(path).expect("the PNG exists");
    assert!(
        bytes.starts_with(b"\x89PNG\r\n\x1a\n"),
        "{} is a PNG",
        path.display()
    );
    assert!(
        bytes.len() > 5_000,
        "{} has a picture in it",
        path.display()
    );
}

#[test]
fn track_writes_its_figure_and_data_and_agrees_with_eval_and_pid() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let v = servogp_json(
        &[
            "track", "--expr", EXPR, "--pid-ts", "0.57", "--out", "t", "--json",
        ],
        d,
    );
    let runs = v["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 2);
    let eval = servogp_json(&["eval", "--expr", EXPR, "--json"], d);
    let pid = servogp_json(&["pid", "--ts", "0.57", "--json"], d);
    assert_eq!(j_of(&runs[0]), j_of(&eval), "the controller's J is eval's");
    assert_eq!(j_of(&runs[1]), j_of(&pid), "the PID's J is pid's");
    assert_eq!(runs[0]["zero_crossings"], eval["zero_crossings"]);

    let classes = svg_classes(&d.join("t/track.svg"));
    for class in ["series-gp", "series-pid", "series-span"] {
        assert!(classes.iter().any(|c| c == class), "track.svg has {class}");
    }
    assert!(!classes.iter().any(|c| c == "series-pid_gp"));
    assert_png(&d.join("t/track.png"));

    // The CSV's trace is eval's trace, cycle by cycle.
    servogp_ok(&["eval", "--expr", EXPR, "--trace", "eval.csv"], d);
    let tracked = csv_rows(&d.join("t/track.csv"));
    let evaluated = csv_rows(&d.join("eval.csv"));
    assert_eq!(tracked.len(), evaluated.len());
    for (a, b) in tracked.iter().zip(&evaluated) {
        assert_eq!(a["t"], b["t"]);
        assert_eq!(a["gp_error"], b["error"]);
        assert_eq!(a["gp_control"], b["control"]);
    }
}

#[test]
fn switching_over_everything_is_the_pid_and_over_nothing_the_controller() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let run = |switch: &str| {
        let v = servogp_json(
            &[
                "track",
                "--expr",
                EXPR,
                "--pid-ts",
                "0.57",
                "--switch-pid",
                switch,
                "--out",
                "s",
                "--json",
            ],
            d,
        );
        let runs = v["runs"].as_array().unwrap().clone();
        assert_eq!(runs.len(), 3);
        assert_eq!(runs[2]["driver"], "pid_gp");
        (j_of(&runs[0]), j_of(&runs[1]), j_of(&runs[2]))
    };
    let (gp, pid, switched) = run("0:1000");
    assert_eq!(switched.to_bits(), pid.to_bits());
    assert_ne!(gp, pid, "the test needs two different controllers");
    let (gp, _, switched) = run("");
    assert_eq!(switched.to_bits(), gp.to_bits());
    // Part of the time each: neither one's J in general, and the figure shows all three.
    let (gp, pid, switched) = run("0:3,7:8");
    assert!(switched != gp && switched != pid);
    let classes = svg_classes(&d.join("s/track.svg"));
    assert!(classes.iter().any(|c| c == "series-pid_gp"));
    let rows = csv_rows(&d.join("s/track.csv"));
    assert_eq!(rows[0]["pid_drives"], "true");
    assert_eq!(rows[5000]["pid_drives"], "false");
}

#[test]
fn sensitivity_at_factor_one_is_the_nominal_j_for_every_parameter() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let v = servogp_json(
        &[
            "sensitivity",
            "--expr",
            EXPR,
            "--pid-ts",
            "0.57",
            "--range",
            "0.5:2",
            "--zoom",
            "0.8:1.25",
            "--points",
            "5",
            "--out",
            "s",
            "--json",
        ],
        d,
    );
    let eval = j_of(&servogp_json(&["eval", "--expr", EXPR, "--json"], d));
    let pid = j_of(&servogp_json(&["pid", "--ts", "0.57", "--json"], d));
    let rows = csv_rows(&d.join("s/sensitivity.csv"));
    let at_one: Vec<_> = rows.iter().filter(|r| r["factor"] == "1").collect();
    // Seven parameters on each of the two grids.
    assert_eq!(at_one.len(), 14, "{rows:?}");
    for r in at_one {
        assert_eq!(r["controller_j"].parse::<f64>().unwrap(), eval, "{r:?}");
        assert_eq!(r["pid_j"].parse::<f64>().unwrap(), pid, "{r:?}");
    }
    // Away from 1 the parameters do move J.
    assert!(
        rows.iter()
            .any(|r| r["factor"] != "1" && r["controller_j"].parse::<f64>().unwrap() != eval)
    );
    assert_eq!(v["nominal"]["controller_j"].as_f64().unwrap(), eval);
    assert!(v["depends_on_last_bit"].is_boolean());
    let rounding = csv_rows(&d.join("s/sensitivity-rounding.csv"));
    assert_eq!(rounding.len(), 14);
    let classes = svg_classes(&d.join("s/sensitivity.svg"));
    for p in ["K", "I", "F_s", "F_c", "F_v", "v_s", "slope", "reference"] {
        assert!(
            classes.iter().any(|c| *c == format!("series-{p}")),
            "sensitivity.svg has the curve of {p}"
        );
    }
    assert_png(&d.join("s/sensitivity.png"));
}

#[test]
fn pid_sweep_plot_writes_the_sweep_and_the_responses() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let v = servogp_json(
        &[
            "pid", "--sweep", "--from", "0.3", "--to", "0.7", "--step", "0.1", "--plot", "p",
            "--ts", "0.57,2.0", "--json",
        ],
        d,
    );
    for key in [
        "sweep_svg",
        "sweep_png",
        "sweep_csv",
        "response_svg",
        "response_png",
        "response_csv",
    ] {
        let path = v["plot"][key].as_str().expect("the file is named");
        assert!(d.join(path).is_file(), "{key}: {path}");
    }
    let rows = csv_rows(&d.join("p/pid-sweep.csv"));
    assert_eq!(rows.len(), 5);
    let at = servogp_json(&["pid", "--ts", "0.5", "--json"], d);
    let row = rows
        .iter()
        .find(|r| r["ts"] == "0.5")
        .expect("t_s = 0.5 is on the grid");
    assert_eq!(row["j"].parse::<f64>().unwrap(), j_of(&at));
    let classes = svg_classes(&d.join("p/pid-sweep.svg"));
    assert!(classes.iter().any(|c| c == "series-sweep"));
    assert!(classes.iter().any(|c| c == "series-reference"));
    let classes = svg_classes(&d.join("p/pid-response.svg"));
    for class in ["series-ts0_57", "series-ts2", "series-reference"] {
        assert!(
            classes.iter().any(|c| c == class),
            "pid-response.svg has {class}"
        );
    }
    // p_ref is drawn over the positions: the well-tuned one would hide it.
    let first = |class: &str| classes.iter().position(|c| c == class).unwrap();
    assert!(first("series-reference") > first("series-ts0_57"));
    assert_png(&d.join("p/pid-sweep.png"));
    assert_png(&d.join("p/pid-response.png"));
    let response = csv_rows(&d.join("p/pid-response.csv"));
    assert!(response[0].contains_key("position_ts0.57") && response[0].contains_key("control_ts2"));
}

#[test]
fn bad_figure_options_are_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cases: &[(&[&str], &str)] = &[
        (
            &["track", "--expr", EXPR, "--out", "x", "--switch-pid", "3:1"],
            "--switch-pid",
        ),
        (
            &["track", "--expr", EXPR, "--out", "x", "--switch-pid", "0-3"],
            "FROM:TO",
        ),
        (
            &["track", "--expr", EXPR, "--out", "x", "--pid-ts", "-1"],
            "--pid-ts",
        ),
        (&["track", "--expr", "(+ R", "--out", "x"], "--expr"),
        (&["track", "--out", "x"], "--expr"),
        (
            &["track", "--expr", EXPR, "--run", "nowhere", "--out", "x"],
            "cannot be used with",
        ),
        (&["track", "--run", "nowhere", "--out", "x"], "--run"),
        (
            &[
                "sensitivity",
                "--expr",
                EXPR,
                "--out",
                "x",
                "--range",
                "0:10",
            ],
            "--range",
        ),
        (
            &["sensitivity", "--expr", EXPR, "--out", "x", "--points", "1"],
            "--points",
        ),
        (
            &["sensitivity", "--expr", EXPR, "--out", "x", "--zoom", "2"],
            "--zoom",
        ),
        (&["pid", "--sweep", "--ts", "0.5"], "--plot"),
        (&["pid", "--ts", "0.5,0.6"], "--ts"),
        (&["pid", "--plot", "x"], "--sweep"),
    ];
    for (args, needle) in cases {
        let out = servogp(args, d);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} is refused");
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
    assert!(!d.join("x/track.svg").exists() && !d.join("x/sensitivity.svg").exists());
}

#[test]
fn a_run_directory_or_an_emitted_module_names_the_controller_and_best_picks_the_sweeps_pid() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    servogp_ok(
        &[
            "evolve", "--pop", "20", "--gens", "2", "--seed", "3", "--out", "r", "--json",
        ],
        d,
    );
    let run: Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("r/run.json")).unwrap()).unwrap();
    let v = servogp_json(
        &[
            "track", "--run", "r", "--pid-ts", "best", "--out", "t", "--json",
        ],
        d,
    );
    assert!(v["controller"].as_str().unwrap().contains("seed 3"), "{v}");
    // The champion's J on its own run's servo is the run's best J.
    assert_eq!(j_of(&v["runs"][0]), run["best"]["j"].as_f64().unwrap());
    // With --pid-ts best the PID is the sweep's best on the same servo.
    let sweep = servogp_json(&["pid", "--sweep", "--json"], d);
    assert_eq!(v["pid"]["from_sweep"], true);
    assert_eq!(v["pid"]["default"], false);
    assert_eq!(v["pid"]["ts"], sweep["best"]["ts"]);
    assert_eq!(j_of(&v["runs"][1]), j_of(&sweep["best"]));

    let module = Path::new(env!("CARGO_MANIFEST_DIR")).join("../generated/src/na02_seed1.rs");
    let module = module.to_str().unwrap();
    let v = servogp_json(
        &[
            "track",
            "--expr-file",
            module,
            "--pid-ts",
            "0.57",
            "--out",
            "m",
            "--json",
        ],
        d,
    );
    let eval = servogp_json(&["eval", "--expr-file", module, "--json"], d);
    assert_eq!(j_of(&v["runs"][0]), j_of(&eval));
}

/// One PID beside a controller in every command: without --pid-ts, the
/// paper's t_s = 0.57 s, said to be the default in each JSON report and
/// in each figure's title; `--pid-ts x` is refused with the flag's name.
#[test]
fn every_command_sets_the_same_default_pid_beside_a_controller() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let commands: [&[&str]; 3] = [
        &["track"],
        &["sensitivity", "--points", "2", "--zoom", "0.9:1.1"],
        &["explain"],
    ];
    for (i, command) in commands.iter().enumerate() {
        let out = format!("o{i}");
        let mut args = command.to_vec();
        args.extend(["--expr", EXPR, "--out", &out, "--json"]);
        let v = servogp_json(&args, d);
        assert_eq!(v["pid"]["ts"], 0.57, "{command:?}: {v}");
        assert_eq!(v["pid"]["default"], true, "{command:?}");
        assert_eq!(v["pid"]["from_sweep"], false, "{command:?}");
        assert!(
            v["pid"]["why"].as_str().unwrap().contains("default"),
            "{command:?}: {v}"
        );
        let svg = std::fs::read_to_string(d.join(v["files"]["svg"].as_str().unwrap())).unwrap();
        if command[0] != "explain" {
            assert!(
                svg.contains("t_s = 0.57 s"),
                "{command:?}: the title names the t_s"
            );
        }
        let mut bad = command.to_vec();
        bad.extend(["--expr", EXPR, "--out", &out, "--pid-ts", "fast"]);
        let refused = servogp(&bad, d);
        let stderr = String::from_utf8_lossy(&refused.stderr);
        assert_eq!(refused.status.code(), Some(2), "{command:?}");
        assert!(
            stderr.contains("--pid-ts") && stderr.contains("`best`"),
            "{command:?}: {stderr}"
        );
    }
}

/// The RGB pixels of a PNG written by servogp, with its width and height.
fn rgb_of(path: &Path) -> (Vec<u8>, usize, usize) {
    let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb, "{}", path.display());
    buf.truncate(info.buffer_size());
    (buf, info.width as usize, info.height as usize)
}

/// A controller named by a 120-character path: the title of every figure
/// that names it (two lines at most, shortened in the middle of the path)
/// stays inside its canvas. The title strip is the top 60 rows; a title
/// that ran off would leave ink in the outermost columns.
#[test]
fn a_long_name_never_pushes_a_title_off_its_canvas() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let name = format!("{}/champion.sexp", "n".repeat(106));
    assert_eq!(name.len(), 120);
    std::fs::create_dir_all(d.join("n".repeat(106))).unwrap();
    std::fs::write(d.join(&name), "(+ (* 600 (- R P)) (I V (U (S V)) 3))").unwrap();
    let figures: [(&[&str], &str); 4] = [
        (&["explain"], "explain.png"),
        (
            &[
                "track",
                "--trajectory",
                "composite-a",
                "--switch-pid",
                "0:3,11:14",
            ],
            "track.png",
        ),
        (
            &["sensitivity", "--points", "2", "--zoom", "0.9:1.1"],
            "sensitivity.png",
        ),
        (&["tree"], "tree-raw.png"),
    ];
    for (i, (command, png)) in figures.iter().enumerate() {
        let out = format!("f{i}");
        let mut args = command.to_vec();
        args.extend(["--expr-file", &name, "--out", &out]);
        servogp_ok(&args, d);
        let (rgb, width, height) = rgb_of(&d.join(&out).join(png));
        let ink = |x: usize, y: usize| rgb[3 * (y * width + x)..][..3].iter().any(|&c| c < 200);
        let strip = 0..60.min(height);
        let inked: Vec<usize> = (0..width)
            .filter(|&x| strip.clone().any(|y| ink(x, y)))
            .collect();
        let (first, last) = (inked[0], inked[inked.len() - 1]);
        assert!(
            first >= 4 && last + 4 < width,
            "{png}: the title spans columns {first} to {last} of {width}"
        );
        assert!(
            last - first > width / 3,
            "{png}: a title is drawn ({first} to {last})"
        );
    }
}
