//! Stopping and continuing runs on real subprocesses: SIGINT and SIGTERM
//! stop `evolve` after the generation in progress with a checkpoint and a
//! distinct exit code, a second signal quits at once, a resumed run says
//! where it resumes and ends as an uninterrupted one, a finished run goes on
//! for more generations, and without a terminal progress comes as lines.

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::Child;
use std::sync::mpsc;
use std::time::Duration;

use crate::common::{deterministic_part, servogp, servogp_ok, spawn_piped};

/// Starts `servogp args` in `cwd` with stderr piped to a channel of lines.
fn spawn(args: &[&str], cwd: &Path) -> (Child, mpsc::Receiver<String>) {
    let mut child = spawn_piped(args, cwd);
    let stderr = child.stderr.take().expect("stderr is piped");
    let (send, receive) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            if send.send(line).is_err() {
                break;
            }
        }
    });
    (child, receive)
}

/// Waits (up to a minute) for a stderr line containing `needle`; returns the lines read.
fn wait_for(lines: &mpsc::Receiver<String>, needle: &str) -> Vec<String> {
    let mut seen = Vec::new();
    loop {
        match lines.recv_timeout(Duration::from_secs(60)) {
            Ok(line) => {
                let found = line.contains(needle);
                seen.push(line);
                if found {
                    return seen;
                }
            }
            Err(e) => panic!("no line with `{needle}` ({e}); stderr so far: {seen:#?}"),
        }
    }
}

fn signal(child: &Child, sig: libc::c_int) {
    let pid = libc::pid_t::try_from(child.id()).expect("a pid fits");
    // SAFETY: sends a signal to our own child process; no memory is involved.
    assert_eq!(unsafe { libc::kill(pid, sig) }, 0, "kill({pid}, {sig})");
}

const RUN: [&str; 11] = [
    "evolve",
    "--pop",
    "120",
    "--gens",
    "25",
    "--seed",
    "4",
    "--threads",
    "1",
    "--progress-every",
    "0",
];

#[test]
fn sigint_checkpoints_and_the_resumed_run_equals_an_uninterrupted_one() {
    let dir = tempfile::tempdir().unwrap();
    let cwd = dir.path();
    servogp_ok(&[&RUN[..], &["--out", "whole"]].concat(), cwd);

    let args = [&RUN[..], &["--out", "cut", "--checkpoint-every", "0"]].concat();
    let (mut child, lines) = spawn(&args, cwd);
    wait_for(&lines, "3/25 generations");
    signal(&child, libc::SIGINT);
    let status = child.wait().unwrap();
    let rest: Vec<String> = lines.iter().collect();
    let text = rest.join("\n");
    assert_eq!(status.code(), Some(130), "{text}");
    assert!(text.contains("finishing the current generation"), "{text}");
    assert!(
        text.contains("Continue with: servogp evolve --resume cut"),
        "{text}"
    );
    // Stopped between generations: a checkpoint, no result, whatever --checkpoint-every says.
    assert!(cwd.join("cut/checkpoint.ckpt").exists(), "{text}");
    assert!(!cwd.join("cut/run.json").exists());

    let out = servogp_ok(&["evolve", "--resume", "cut", "--progress-every", "0"], cwd);
    let err = String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = err.lines().collect();
    let done: usize = lines[0]
        .strip_prefix("cut: resuming at generation ")
        .and_then(|rest| rest.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("{err}"));
    assert!(lines[0].contains(" of 25 ") && done >= 3, "{err}");
    // The progress counts on from the checkpoint, up to the whole run.
    assert!(
        lines[1].starts_with(&format!("cut: {}/25 generations", done + 1)),
        "{err}"
    );
    assert!(err.contains("25/25 generations"), "{err}");
    assert_eq!(
        deterministic_part(&cwd.join("cut")),
        deterministic_part(&cwd.join("whole"))
    );
}

#[test]
fn sigterm_exits_143_and_a_second_signal_quits_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let cwd = dir.path();
    let (mut child, lines) = spawn(&[&RUN[..], &["--out", "term"]].concat(), cwd);
    wait_for(&lines, "2/25 generations");
    signal(&child, libc::SIGTERM);
    assert_eq!(child.wait().unwrap().code(), Some(143));
    assert!(cwd.join("term/checkpoint.ckpt").exists());

    let (mut child, lines) = spawn(&[&RUN[..], &["--out", "twice"]].concat(), cwd);
    wait_for(&lines, "2/25 generations");
    signal(&child, libc::SIGINT);
    wait_for(&lines, "finishing the current generation");
    signal(&child, libc::SIGINT);
    let status = child.wait().unwrap();
    let text: Vec<String> = lines.iter().collect();
    assert_eq!(status.code(), Some(130), "{text:?}");
    // Either the second signal came first, or the generation ended first:
    // both end the process, and the first shows in the message.
    assert!(
        text.iter()
            .any(|l| l.contains("second signal") || l.contains("checkpoint written")),
        "{text:?}"
    );
}

#[test]
fn a_finished_run_continues_for_more_generations() {
    let dir = tempfile::tempdir().unwrap();
    let cwd = dir.path();
    let base = ["evolve", "--pop", "40", "--seed", "2", "--threads", "1"];
    servogp_ok(
        &[&base[..], &["--gens", "7", "--out", "seven"]].concat(),
        cwd,
    );
    servogp_ok(
        &[&base[..], &["--gens", "4", "--out", "four"]].concat(),
        cwd,
    );
    assert!(cwd.join("four/final.ckpt").exists());

    // Without --gens there is nothing to resume; in place needs --force.
    let out = servogp(&["evolve", "--resume", "four"], cwd);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("--gens G"), "{err}");
    let out = servogp(&["evolve", "--resume", "four", "--gens", "7"], cwd);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--out NEW_DIR") && err.contains("--force"),
        "{err}"
    );
    let out = servogp(
        &["evolve", "--resume", "four", "--gens", "3", "--out", "x"],
        cwd,
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("more than that"));

    servogp_ok(
        &["evolve", "--resume", "four", "--gens", "7", "--out", "more"],
        cwd,
    );
    assert_eq!(
        deterministic_part(&cwd.join("more")),
        deterministic_part(&cwd.join("seven"))
    );
    // The source is untouched; continued in place it becomes the same run too.
    assert_eq!(
        deterministic_part(&cwd.join("four"))["generations"],
        serde_json::json!(4)
    );
    servogp_ok(
        &["evolve", "--resume", "four", "--gens", "7", "--force"],
        cwd,
    );
    assert_eq!(
        deterministic_part(&cwd.join("four")),
        deterministic_part(&cwd.join("seven"))
    );
}

#[test]
fn without_a_terminal_progress_is_printed_as_lines() {
    let dir = tempfile::tempdir().unwrap();
    let out = servogp_ok(
        &[
            "evolve",
            "--pop",
            "30",
            "--gens",
            "3",
            "--out",
            "r",
            "--progress-every",
            "0",
        ],
        dir.path(),
    );
    let err = String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines[0], "NA02 seed 1: 3 generations", "{err}");
    for (i, line) in lines[1..].iter().enumerate() {
        assert!(
            line.starts_with(&format!("NA02 seed 1: {}/3 generations, ETA ", i + 1))
                && line.contains(&format!("gen {i} best")),
            "{err}"
        );
    }
    assert_eq!(lines.len(), 4, "{err}");
    // The default interval prints the start and the last generation only.
    let out = servogp_ok(
        &["evolve", "--pop", "30", "--gens", "3", "--out", "q"],
        dir.path(),
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.lines().count(), 2, "{err}");
    assert!(err.contains("3/3 generations"), "{err}");
}

/// On a terminal (a pseudo-terminal here) the bar appears once the run's
/// length is known: it never shows a full bar over `0/0` generations first.
#[cfg(target_os = "linux")]
#[test]
fn the_terminal_bar_starts_at_zero_of_the_run() {
    use std::io::Read;
    use std::os::fd::{FromRawFd, OwnedFd};

    let dir = tempfile::tempdir().unwrap();
    let (mut master, mut slave) = (0, 0);
    // SAFETY: openpty writes two new descriptors into the integers given;
    // null name, termios and window size are allowed.
    let rc = unsafe {
        libc::openpty(
            &mut master,
            &mut slave,
            std::ptr::null_mut(),
            std::ptr::null(),
            std::ptr::null(),
        )
    };
    assert_eq!(rc, 0, "openpty: {}", std::io::Error::last_os_error());
    // SAFETY: both descriptors were just opened and nothing else owns them.
    let (master, slave) = unsafe { (OwnedFd::from_raw_fd(master), OwnedFd::from_raw_fd(slave)) };
    let mut child = crate::common::servogp_command()
        .args([
            "evolve", "--pop", "60", "--gens", "12", "--seed", "2", "--out", "r",
        ])
        .current_dir(dir.path())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::from(slave))
        .spawn()
        .expect("servogp starts");
    // Reads until the child's end closes the terminal (EIO, whose bytes are kept).
    let reader = std::thread::spawn(move || {
        let mut bytes = Vec::new();
        let _ = std::fs::File::from(master).read_to_end(&mut bytes);
        bytes
    });
    assert!(child.wait().unwrap().success());
    let text = String::from_utf8_lossy(&reader.join().unwrap()).into_owned();
    assert!(
        text.contains("/12 generations"),
        "the bar was drawn: {text:?}"
    );
    assert!(!text.contains("0/0 generations"), "{text:?}");
}
