//! The closed loop end to end: windows, the zero-crossing penalty, direction
//! changes and their penalty, invalid controls, the inputs the controller sees, traces and their largest
//! control difference, and a straight-line re-derivation of docs/model.md
//! §2–4 and §7 to compare against bit for bit.

use std::ops::RangeInclusive;

use codegen::{Controller, Interpreter, Signals};
use gp::sim::params::{Oscillation, SensorKind, ServoParams, TrajectoryKind};
use gp::sim::pid::{Pid, PidGains, best, settling_time_grid, sweep};
use gp::sim::plant::{Plant, stribeck};
use gp::sim::trajectory::Trajectory;
use gp::sim::{
    Scenario, SimError, largest_control_difference, simulate, simulate_traced, write_trace_csv,
};

/// Plays back a fixed list of outputs (then repeats the last) and records its inputs.
struct Script {
    outputs: Vec<f64>,
    seen: Vec<Signals>,
    resets: usize,
}

impl Script {
    fn new(outputs: Vec<f64>) -> Script {
        Script {
            outputs,
            seen: Vec::new(),
            resets: 0,
        }
    }
}

impl Controller for Script {
    fn reset(&mut self) {
        self.seen.clear();
        self.resets += 1;
    }
    fn step(&mut self, inputs: &Signals) -> f64 {
        let k = self.seen.len();
        self.seen.push(*inputs);
        *self
            .outputs
            .get(k)
            .or(self.outputs.last())
            .expect("script has outputs")
    }
}

fn default_scenario() -> Scenario {
    Scenario::new(&ServoParams::default()).unwrap()
}

#[test]
fn learning_window_is_6000_samples_2001_to_10000() {
    let scn = default_scenario();
    assert_eq!(scn.cycles(), 10_000);
    assert_eq!(scn.window_len(), 6000);
    assert_eq!(scn.window_ranges(), &[2001..=5000, 7001..=10_000]);
    assert_eq!(*scn.window_ranges()[0].start(), 2001);
    assert_eq!(*scn.window_ranges()[1].end(), 10_000);
    assert_eq!(scn.reference().len(), 10_001);
}

#[test]
fn zero_control_scores_the_reference_itself() {
    let scn = default_scenario();
    let o = simulate(&scn, &mut Script::new(vec![0.0]));
    // The servo never moves, so J = mean of p_ref² over the window.
    let mut sum = 0.0;
    for k in (2001..=5000).chain(7001..=10_000) {
        let t = k as f64 * 1e-3;
        let r: f64 = if t <= 5.0 { 0.1 * t } else { 0.1 * (10.0 - t) };
        sum += r * r;
    }
    let expected = sum / 6000.0;
    assert!((o.j - expected).abs() < 1e-15, "{} vs {expected}", o.j);
    assert!(o.valid && !o.penalized);
    assert_eq!(o.zero_crossings, 0);
}

#[test]
fn custom_windows_and_the_final_sample() {
    let mut params = ServoParams::default();
    params.trajectory.windows = Some(vec![[0.999, 1.0]]);
    let traj = Trajectory::from_csv_str("t,p\n0,1\n1,1\n", "const").unwrap();
    let scn = Scenario::with_trajectory(&params, traj).unwrap();
    assert_eq!(scn.cycles(), 1000);
    assert_eq!(scn.window_ranges(), &[1000..=1000]);
    assert_eq!(scn.window_len(), 1);
    // Push only in the last cycle: only p_K (after the last cycle) has moved.
    let mut outputs = vec![0.0; 999];
    outputs.push(10.0);
    let o = simulate(&scn, &mut Script::new(outputs));
    let mut plant = Plant::new(&params.plant, 1e-4);
    plant.advance(10.0, 10);
    assert!(plant.state.p > 0.0);
    let expected = (1.0 - plant.state.p) * (1.0 - plant.state.p);
    assert_eq!(o.j, expected);

    // Windows that overlap count each cycle once; windows past the end are errors.
    params.trajectory.windows = Some(vec![[0.0, 0.5], [0.25, 0.75]]);
    let traj = Trajectory::from_csv_str("0,1\n1,1\n", "const").unwrap();
    let scn = Scenario::with_trajectory(&params, traj.clone()).unwrap();
    assert_eq!(scn.window_len(), 750);
    params.trajectory.windows = Some(vec![[0.5, 1.5]]);
    let err = Scenario::with_trajectory(&params, traj).unwrap_err();
    assert!(err.to_string().contains("within the trajectory"), "{err}");
}

#[test]
fn composite_trajectories_default_to_the_whole_run() {
    let mut params = ServoParams::default();
    params.trajectory.kind = TrajectoryKind::CompositeA;
    let scn = Scenario::new(&params).unwrap();
    assert_eq!(scn.cycles(), 16_000);
    assert_eq!(scn.window_ranges(), &[1..=16_000]);
    params.trajectory.kind = TrajectoryKind::CompositeB;
    let scn = Scenario::new(&params).unwrap();
    assert_eq!(scn.window_len(), 10_000);
    assert_eq!(scn.reference()[4000], 0.4);
    assert_eq!(scn.reference()[8000], 0.0);
}

#[test]
fn duration_must_be_whole_periods() {
    let mut params = ServoParams::default();
    params.clock.control_period = 0.003;
    match Scenario::new(&params) {
        Err(SimError::Duration { ratio, .. }) => assert!((ratio - 3333.333).abs() < 1e-2),
        other => panic!("expected a duration error, got {other:?}"),
    }
    params.clock.control_period = 0.002;
    assert_eq!(Scenario::new(&params).unwrap().cycles(), 5000);
    params.clock.control_period = 1e-9;
    params.clock.substeps = 1;
    assert!(matches!(
        Scenario::new(&params),
        Err(SimError::TooManyCycles { .. })
    ));
}

/// `n + 1` outputs alternating in sign give exactly `n` zero crossings.
fn alternating(n: usize) -> Vec<f64> {
    (0..=n)
        .map(|i| if i % 2 == 0 { 0.5 } else { -0.5 })
        .collect()
}

#[test]
fn penalty_applies_above_20_crossings() {
    let scn = default_scenario();
    let o20 = simulate(&scn, &mut Script::new(alternating(20)));
    assert_eq!(o20.zero_crossings, 20);
    assert!(!o20.penalized);
    assert_eq!(o20.j, o20.mse);
    assert!(o20.j < 1.0);

    let o21 = simulate(&scn, &mut Script::new(alternating(21)));
    assert_eq!(o21.zero_crossings, 21);
    assert!(o21.penalized);
    assert_eq!(o21.j, o21.mse + 1e6);

    let mut params = ServoParams::default();
    params.fitness.penalty_enabled = false;
    let o = simulate(
        &Scenario::new(&params).unwrap(),
        &mut Script::new(alternating(21)),
    );
    assert_eq!(o.zero_crossings, 21);
    assert!(!o.penalized);
    assert_eq!(o.j, o.mse);

    params.fitness.penalty_enabled = true;
    params.fitness.zero_crossing_limit = 21;
    let o = simulate(
        &Scenario::new(&params).unwrap(),
        &mut Script::new(alternating(21)),
    );
    assert!(!o.penalized);
}

/// D recomputed from a trace by another route than the loop's running count
/// (docs/model.md §12.3): per window, the signs of the non-zero Δu_k of its
/// control cycles k < K in order, counting neighbours that differ.
fn direction_changes_of(trace: &[gp::sim::TraceRow], windows: &[RangeInclusive<usize>]) -> u32 {
    let cycles = trace.len() - 1;
    let control = |k: usize| if k == 0 { 0.0 } else { trace[k - 1].control };
    let mut d = 0;
    for w in windows {
        let signs: Vec<f64> = w
            .clone()
            .filter(|&k| k < cycles)
            .map(|k| trace[k].control - control(k))
            .filter(|&step| step != 0.0)
            .map(f64::signum)
            .collect();
        d += signs.windows(2).filter(|pair| pair[0] != pair[1]).count() as u32;
    }
    d
}

/// Servo parameters whose direction changes count every sign change of Δu
/// (band 0, the definition [`direction_changes_of`] recounts).
fn without_band() -> ServoParams {
    let mut params = ServoParams::default();
    params.fitness.direction_change_band = 0.0;
    params
}

#[test]
fn direction_changes_count_within_each_window_from_no_direction() {
    let scn = Scenario::new(&without_band()).unwrap();
    // Windows 2001..=5000 and 7001..=10000; u never goes below 0, so Z = 0.
    let u = |k: usize| match k {
        1500 => 1.0,           // up and down outside: not counted
        2000 => 1.0,           // a rise just before the first window
        2001..=2100 => 0.5,    // a fall: the window's first direction, no change
        2101..=3999 => 2.0,    // a rise after the plateau: 1
        4000..=6999 => 1.8,    // a fall: 2, the first window's last direction
        7000 => 1.0,           // outside
        7001 => 2.0,           // a rise: the second window's first direction, no change
        7002..=7100 => 1.5,    // a fall: 3
        7101 => 1.5 + 1e-12,   // a tiny rise: 4
        7102.. => 1.5 + 2e-12, // still rising, then held: no change
        _ => 0.0,
    };
    let outputs: Vec<f64> = (0..10_000).map(u).collect();
    let (o, trace) = simulate_traced(&scn, &mut Script::new(outputs));
    assert_eq!((o.zero_crossings, o.direction_changes), (0, 4));
    assert_eq!(direction_changes_of(&trace, scn.window_ranges()), 4);
    // The same run scored over the whole run (0, 10]: every change counts.
    let mut params = without_band();
    params.trajectory.windows = Some(vec![[0.0, 10.0]]);
    let whole = Scenario::new(&params).unwrap();
    let outputs: Vec<f64> = (0..10_000).map(u).collect();
    let o = simulate(&whole, &mut Script::new(outputs));
    // 1499→1500 rise, →1501 fall (1), →2000 rise (2), →2001 fall (3), →2101 rise (4),
    // →4000 fall (5), →7000 fall, →7001 rise (6), →7002 fall (7), →7101 rise (8).
    assert_eq!(o.direction_changes, 8);
    // A monotone ramp never changes direction.
    let ramp: Vec<f64> = (0..10_000).map(|k| (k / 7) as f64 * 1e-3).collect();
    let o = simulate(&scn, &mut Script::new(ramp));
    assert_eq!(o.direction_changes, 0);
}

#[test]
fn unipolar_chatter_is_penalized_by_direction_changes_only() {
    // Bang-bang between 0 and u_max with a velocity lead: u never changes sign.
    let tree = codegen::parse("(I (- R (+ P (U V))) 10 0)").unwrap();
    let mut params = ServoParams::default();
    let by_zero_crossings = simulate(
        &Scenario::new(&params).unwrap(),
        &mut Interpreter::new(&tree),
    );
    assert_eq!(by_zero_crossings.zero_crossings, 0);
    assert!(
        by_zero_crossings.direction_changes > 100,
        "{by_zero_crossings:?}"
    );
    assert!(!by_zero_crossings.penalized);
    assert_eq!(by_zero_crossings.j, by_zero_crossings.mse);

    params.fitness.oscillation = Oscillation::DirectionChanges;
    let scn = Scenario::new(&params).unwrap();
    let (o, trace) = simulate_traced(&scn, &mut Interpreter::new(&tree));
    assert!(o.penalized);
    assert_eq!(o.j, o.mse + 1e6);
    assert_eq!(o.mse.to_bits(), by_zero_crossings.mse.to_bits());
    assert_eq!(
        (o.zero_crossings, o.direction_changes),
        (
            by_zero_crossings.zero_crossings,
            by_zero_crossings.direction_changes
        )
    );
    assert_eq!(
        o,
        simulate(&scn, &mut Interpreter::new(&tree)),
        "traced = scalar"
    );
    assert_eq!(
        direction_changes_of(&trace, scn.window_ranges()),
        o.direction_changes
    );

    // The limit is the largest D not penalized; the switch turns every penalty off.
    params.fitness.direction_change_limit = o.direction_changes;
    let at_limit = simulate(
        &Scenario::new(&params).unwrap(),
        &mut Interpreter::new(&tree),
    );
    assert!(!at_limit.penalized);
    params.fitness.direction_change_limit = o.direction_changes - 1;
    assert!(
        simulate(
            &Scenario::new(&params).unwrap(),
            &mut Interpreter::new(&tree)
        )
        .penalized
    );
    params.fitness.penalty_enabled = false;
    assert!(
        !simulate(
            &Scenario::new(&params).unwrap(),
            &mut Interpreter::new(&tree)
        )
        .penalized
    );

    // Direction changes are stricter, not other: a chatter of signs too
    // small for the band (D = 0) is still penalized by its zero crossings.
    let mut params = ServoParams::default();
    params.fitness.oscillation = Oscillation::DirectionChanges;
    params.fitness.direction_change_limit = 1000;
    let o = simulate(
        &Scenario::new(&params).unwrap(),
        &mut Script::new(alternating(21)),
    );
    assert_eq!((o.zero_crossings, o.direction_changes), (21, 0));
    assert!(o.penalized, "{o:?}");
    params.fitness.zero_crossing_limit = 21;
    let o = simulate(
        &Scenario::new(&params).unwrap(),
        &mut Script::new(alternating(21)),
    );
    assert!(!o.penalized, "{o:?}");
}

#[test]
fn traced_direction_changes_match_a_recount_for_pids_on_every_sensor() {
    for kind in [SensorKind::Ideal, SensorKind::RealA, SensorKind::RealB] {
        let mut params = without_band();
        params.sensor.kind = kind;
        let scn = Scenario::new(&params).unwrap();
        let mut pid = Pid::new(PidGains::from_settling_time(0.57, &params.plant), 1e-3);
        let (o, trace) = simulate_traced(&scn, &mut pid);
        assert!(o.direction_changes > 0, "{kind:?}");
        // With the default band its smooth ideal-sensor control counts none.
        if kind == SensorKind::Ideal {
            let banded = Scenario::new(&ServoParams::default()).unwrap();
            let mut pid = Pid::new(PidGains::from_settling_time(0.57, &params.plant), 1e-3);
            assert_eq!(simulate(&banded, &mut pid).direction_changes, 0);
        }
        assert_eq!(
            direction_changes_of(&trace, scn.window_ranges()),
            o.direction_changes,
            "{kind:?}"
        );
    }
}

#[test]
fn non_finite_control_invalidates_and_stops() {
    let scn = default_scenario();
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut script = Script::new(vec![1.0, -1.0, 2.0, bad, 0.0]);
        let (o, trace) = simulate_traced(&scn, &mut script);
        assert!(!o.valid);
        assert_eq!(o.j, f64::INFINITY);
        assert!(!o.penalized);
        assert_eq!(o.zero_crossings, 2);
        assert_eq!(script.seen.len(), 4, "the run stops at the bad control");
        assert_eq!(trace.len(), 4);
        assert_eq!(trace[3].control.to_bits(), bad.to_bits());
        let json = serde_json::to_string(&o).unwrap();
        assert!(json.contains(r#""j":null"#), "{json}");
    }
}

#[test]
fn the_largest_control_difference_is_over_the_cycles_both_ran() {
    let scn = default_scenario();
    let traced = |outputs: Vec<f64>| simulate_traced(&scn, &mut Script::new(outputs)).1;
    let a = traced(vec![1.0, -1.0, 2.0, 0.5]);
    // Clamped to 10, so the difference at cycle 3 is 9.5; the tie at
    // cycles 3 and 4 goes to the first.
    let b = traced(vec![1.0, 3.0, 2.0, 20.0]);
    let d = largest_control_difference(&a, &b).unwrap();
    assert_eq!(
        (d.cycle, d.t, d.a, d.b, d.difference),
        (3, 0.003, 0.5, 10.0, 9.5)
    );
    assert_eq!(largest_control_difference(&a, &a).unwrap().difference, 0.0);
    // A run that stopped at a NaN is compared up to its last finite control.
    let stopped = traced(vec![1.0, -5.0, f64::NAN]);
    let d = largest_control_difference(&stopped, &a).unwrap();
    assert_eq!((d.cycle, d.difference), (1, 4.0));
    assert_eq!(
        largest_control_difference(&traced(vec![f64::NAN]), &a),
        None
    );
}

#[test]
fn controller_sees_reference_clamped_previous_control_and_state() {
    let scn = default_scenario();
    let mut script = Script::new(vec![100.0, -3.5, -1e300, 0.25]);
    let (o, trace) = simulate_traced(&scn, &mut script);
    assert!(o.valid);
    assert_eq!(script.resets, 1);
    let seen = &script.seen;
    assert_eq!(seen.len(), 10_000);
    assert_eq!(seen[0], Signals::default());
    assert_eq!(seen[1].c, 10.0);
    assert_eq!(seen[2].c, -3.5);
    assert_eq!(seen[3].c, -10.0);
    assert_eq!(seen[4].c, 0.25);
    assert_eq!(trace[0].control, 10.0);
    assert_eq!(trace[2].control, -10.0);
    for k in [0, 1, 2, 3, 1234, 9999] {
        assert_eq!(seen[k].r, scn.reference()[k]);
        assert_eq!(seen[k].r, trace[k].reference);
        // Ideal sensors: the controller sees the true position.
        assert_eq!(seen[k].p, trace[k].position);
        assert_eq!(trace[k].t, k as f64 * 1e-3);
        assert_eq!(trace[k].error, trace[k].reference - trace[k].position);
    }
    // After one period at u = 10 from rest: v = a·Δ*-ish, A = a of the last sub-step = 7.
    assert_eq!(seen[1].a, 7.0);
    assert!(seen[1].v > 0.0);
    // The last trace row is p_K with the held control.
    assert_eq!(trace.len(), 10_001);
    assert_eq!(trace[10_000].t, 10.0);
    assert_eq!(trace[10_000].control, 0.25);

    let mut csv = Vec::new();
    write_trace_csv(&trace[..2], &mut csv).unwrap();
    let text = String::from_utf8(csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("t,reference,position,measured,error,control")
    );
    assert_eq!(lines.next(), Some("0,0,0,0,0,10"));
    assert_eq!(lines.clone().count(), 1);
}

#[test]
fn real_sensors_feed_quantized_position() {
    let mut params = ServoParams::default();
    params.sensor.kind = SensorKind::RealA;
    let scn = Scenario::new(&params).unwrap();
    let mut script = Script::new(vec![10.0, 10.0, -10.0, 0.0]);
    let (_, trace) = simulate_traced(&scn, &mut script);
    for (k, (row, seen)) in trace.iter().zip(&script.seen).take(50).enumerate() {
        let quantized = (10_000.0 * row.position).floor() / 10_000.0;
        assert_eq!(seen.p, quantized, "k = {k}");
        assert_eq!(row.measured, quantized);
    }
    assert!(script.seen[3].p != trace[3].position);
}

#[test]
fn simulate_is_repeatable_because_it_resets() {
    let scn = default_scenario();
    let tree = codegen::parse("(+ (* 50 (- R P)) (U (* 3 (- R P))))").unwrap();
    let mut interp = Interpreter::new(&tree);
    let a = simulate(&scn, &mut interp);
    let b = simulate(&scn, &mut interp);
    assert_eq!(a, b);
    assert!(a.valid);
}

#[test]
fn proportional_tree_matches_pid_with_only_kp() {
    let scn = default_scenario();
    let tree = codegen::parse("(* 27 (- R P))").unwrap();
    let from_tree = simulate(&scn, &mut Interpreter::new(&tree));
    let gains = PidGains {
        kp: 27.0,
        ki: 0.0,
        kd: 0.0,
    };
    let from_pid = simulate(&scn, &mut Pid::new(gains, 1e-3));
    assert_eq!(from_tree.j.to_bits(), from_pid.j.to_bits());
    assert_eq!(from_tree, from_pid);
}

/// docs/model.md §2–4 and §7 written out again as one straight function, without the
/// crate's types, for a PID on any sensor and trajectory.
fn straight_line_pid_j(params: &ServoParams, traj: &Trajectory, ts: f64) -> f64 {
    let pl = &params.plant;
    let dts = params.clock.control_period;
    let n = params.clock.substeps;
    let dt = dts / n as f64;
    let k_total = (traj.duration() / dts).round() as usize;
    let k = pl.gain / pl.inertia;
    let (kp, ki, kd) = (
        216.0 / (k * (ts * ts)),
        432.0 / (k * (ts * ts * ts)),
        27.0 / (k * ts),
    );
    let windows: Vec<(usize, usize)> = params
        .trajectory
        .windows
        .clone()
        .unwrap_or_else(|| traj.default_windows())
        .iter()
        .map(|w| {
            (
                (w[0] / dts).round() as usize + 1,
                (w[1] / dts).round() as usize,
            )
        })
        .collect();
    let in_w = |k: usize| windows.iter().any(|&(a, b)| a <= k && k <= b);
    let cpu = params.sensor.counts_per_unit;
    let tf = params.sensor.filter_time_constant;
    let pf = (-dts / tf).exp();
    let (mut p, mut v, mut a_prev) = (0.0f64, 0.0f64, 0.0f64);
    let (mut pp, mut pv, mut pa) = (0.0f64, 0.0f64, 0.0f64);
    let (mut integral, mut e_prev, mut u_prev) = (0.0f64, 0.0f64, 0.0f64);
    let (mut sum, mut count, mut z) = (0.0f64, 0usize, 0u32);
    for kk in 0..=k_total {
        let r = traj.reference(kk as f64 * dts);
        if in_w(kk) {
            sum += (r - p) * (r - p);
            count += 1;
        }
        if kk == k_total {
            break;
        }
        let (sp, _sv, _sa) = match params.sensor.kind {
            SensorKind::Ideal => (p, v, a_prev),
            SensorKind::RealA => {
                let q = (cpu * p).floor() / cpu;
                let vv = (q - pp) / dts;
                let aa = (vv - pv) / dts;
                (q, vv, aa)
            }
            SensorKind::RealB => {
                let q = (cpu * p).floor() / cpu;
                let vv = (q - pp) / tf + pf * pv;
                let aa = (vv - pv) / tf + pf * pa;
                (q, vv, aa)
            }
        };
        (pp, pv, pa) = (sp, _sv, _sa);
        let e = r - sp;
        integral += e * dts;
        let raw = kp * e + ki * integral + kd * ((e - e_prev) / dts);
        e_prev = e;
        let u = raw.clamp(pl.control_min, pl.control_max);
        if u_prev * u < 0.0 {
            z += 1;
        }
        u_prev = u;
        let f = pl.gain * u;
        for _ in 0..n {
            let (a, v_next) = if v.abs() < pl.stick_band && f.abs() <= pl.static_friction {
                (0.0, 0.0)
            } else {
                let ffr = if v.abs() < pl.stick_band {
                    pl.static_friction * f.signum()
                } else {
                    stribeck(v, pl)
                };
                let a = (f - ffr) / pl.inertia;
                (a, v + (a_prev + a) * dt / 2.0)
            };
            p += (v + v_next) * dt / 2.0;
            v = v_next;
            a_prev = a;
        }
    }
    let mse = sum / count as f64;
    if params.fitness.penalty_enabled && z > params.fitness.zero_crossing_limit {
        mse + params.fitness.penalty
    } else {
        mse
    }
}

#[test]
fn loop_matches_a_straight_line_rederivation() {
    for (kind, traj_kind, ts) in [
        (SensorKind::Ideal, TrajectoryKind::Learning, 0.57),
        (SensorKind::RealA, TrajectoryKind::Learning, 1.0),
        (SensorKind::RealB, TrajectoryKind::CompositeB, 0.8),
        (SensorKind::RealB, TrajectoryKind::CompositeA, 2.0),
    ] {
        let mut params = ServoParams::default();
        params.sensor.kind = kind;
        params.trajectory.kind = traj_kind;
        let scn = Scenario::new(&params).unwrap();
        let mut pid = Pid::new(PidGains::from_settling_time(ts, &params.plant), 1e-3);
        let o = simulate(&scn, &mut pid);
        let expected = straight_line_pid_j(&params, scn.trajectory(), ts);
        assert_eq!(
            o.j.to_bits(),
            expected.to_bits(),
            "{kind:?} {traj_kind:?} t_s = {ts}: {} vs {expected}",
            o.j
        );
    }
}

#[test]
fn sweep_keeps_order_and_best_is_its_minimum() {
    let scn = default_scenario();
    let grid = settling_time_grid(0.5, 0.6, 0.05);
    assert_eq!(grid.len(), 3);
    let points = sweep(&scn, &grid);
    assert_eq!(points.len(), 3);
    for (p, &ts) in points.iter().zip(&grid) {
        assert_eq!(p.ts, ts);
        let mut pid = Pid::new(PidGains::from_settling_time(ts, &scn.params().plant), 1e-3);
        assert_eq!(p.outcome, simulate(&scn, &mut pid));
    }
    let b = best(&points).unwrap();
    assert!(points.iter().all(|p| b.outcome.j <= p.outcome.j));
}
