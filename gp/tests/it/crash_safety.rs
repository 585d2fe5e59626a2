//! Crash safety of `servogp evolve`, tested on real subprocesses and real
//! file systems: a run killed with SIGKILL at random moments and resumed from
//! its checkpoints ends with the same `run.json` as an uninterrupted run, and
//! a write that fails (full disk, impossible path) is a clear error with exit
//! code 2 that leaves earlier results intact.

use std::path::Path;
use std::process::{Command, Stdio};

use crate::common::{Delays, deterministic_part, run_maybe_killed, servogp, servogp_ok};

const RUN_ARGS: [&str; 10] = [
    "--pop",
    "40",
    "--gens",
    "30",
    "--seed",
    "11",
    "--threads",
    "1",
    "--checkpoint-every",
    "1",
];

#[test]
fn sigkill_at_random_moments_then_resume_gives_the_uninterrupted_result() {
    let dir = tempfile::tempdir().unwrap();
    let mut fresh: Vec<&str> = vec!["evolve", "--out", "plain"];
    fresh.extend(RUN_ARGS);
    servogp_ok(&fresh, dir.path());
    let plain = dir.path().join("plain");
    assert!(
        !plain.join("checkpoint.ckpt").exists(),
        "a finished run removes its checkpoint"
    );

    let mut delays = Delays::from_env();
    let killed_dir = dir.path().join("killed");
    let mut kills = 0;
    let mut resumes = 0;
    let mut starts = 0;
    while !killed_dir.join("run.json").exists() {
        assert!(starts < 40, "the run never finished");
        starts += 1;
        let mut args: Vec<&str> = Vec::new();
        let resuming = killed_dir.join("checkpoint.ckpt").exists();
        if resuming {
            resumes += 1;
            args.extend(["evolve", "--resume", "killed", "--threads", "1"]);
        } else {
            args.extend(["evolve", "--out", "killed"]);
            args.extend(RUN_ARGS);
        }
        let delay = (kills < 6).then(|| delays.next_ms(40, 350));
        let (status, killed) = run_maybe_killed(&args, dir.path(), delay);
        kills += usize::from(killed);
        if !status.status.success() && status.status.code().is_some() {
            panic!(
                "servogp {args:?} failed: {}",
                String::from_utf8_lossy(&status.stderr)
            );
        }
    }
    eprintln!("{kills} kills, {resumes} resumes, {starts} starts");
    assert!(
        kills >= 1,
        "no run was interrupted; the test proved nothing"
    );
    assert!(resumes >= 1, "no run was resumed; the test proved nothing");
    assert_eq!(deterministic_part(&killed_dir), deterministic_part(&plain));
    assert_eq!(
        std::fs::read(killed_dir.join("best.sexp")).unwrap(),
        std::fs::read(plain.join("best.sexp")).unwrap()
    );
    let leftovers: Vec<_> = std::fs::read_dir(&killed_dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| !["run.json", "best.sexp", "final.ckpt"].contains(&n.as_str()))
        .collect();
    assert!(leftovers.is_empty(), "left behind: {leftovers:?}");

    // Resuming a finished run is a clear error, not a new run.
    let again = servogp(&["evolve", "--resume", "killed"], dir.path());
    assert_eq!(again.status.code(), Some(2));
    let msg = String::from_utf8_lossy(&again.stderr);
    assert!(msg.contains("finished run"), "{msg}");
}

/// A tmpfs mounted on a directory for the life of the value (root only).
struct SmallFs<'a>(&'a Path);
impl SmallFs<'_> {
    fn mount<'a>(dir: &'a Path, size: &str) -> Option<SmallFs<'a>> {
        let ok = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(dir)
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        ok.then_some(SmallFs(dir))
    }
}
impl Drop for SmallFs<'_> {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(self.0).status();
    }
}

/// Fills the file system holding `dir` until a write fails.
fn fill(dir: &Path) {
    use std::io::Write;
    let mut f = std::fs::File::create(dir.join("filler")).unwrap();
    let block = vec![0u8; 4096];
    while f.write_all(&block).is_ok() {}
    let _ = f.sync_all();
}

#[test]
fn a_full_disk_is_an_error_that_keeps_the_earlier_result() {
    let dir = tempfile::tempdir().unwrap();
    let mnt = dir.path().join("mnt");
    std::fs::create_dir(&mnt).unwrap();
    let run_args = [
        "--pop",
        "20",
        "--gens",
        "2",
        "--seed",
        "4",
        "--threads",
        "1",
    ];
    match SmallFs::mount(&mnt, "256k") {
        Some(_guard) => {
            eprintln!("testing on a full 256 KiB tmpfs");
            let mut first = vec!["evolve", "--out", "mnt/r"];
            first.extend(run_args);
            servogp_ok(&first, dir.path());
            let before = std::fs::read(mnt.join("r/run.json")).unwrap();
            let champion = std::fs::read(mnt.join("r/best.sexp")).unwrap();
            fill(&mnt);
            let mut again = vec!["evolve", "--out", "mnt/r", "--force", "--seed", "5"];
            again.extend(&run_args[..4]);
            let out = servogp(&again, dir.path());
            let msg = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{msg}");
            assert!(
                msg.contains("No space left") && msg.contains("cannot write"),
                "{msg}"
            );
            assert!(!msg.contains("panicked"), "{msg}");
            eprintln!("{msg}");
            assert_eq!(std::fs::read(mnt.join("r/run.json")).unwrap(), before);
            assert_eq!(std::fs::read(mnt.join("r/best.sexp")).unwrap(), champion);
        }
        None => {
            // No tmpfs (not root): a run directory under a regular file cannot be created.
            eprintln!("cannot mount a tmpfs; testing a run directory under a regular file");
            let blocker = dir.path().join("blocker");
            std::fs::write(&blocker, b"earlier result\n").unwrap();
            let mut args = vec!["evolve", "--out", "blocker/r"];
            args.extend(run_args);
            let out = servogp(&args, dir.path());
            let msg = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{msg}");
            assert!(
                msg.contains("cannot create") && msg.contains("blocker"),
                "{msg}"
            );
            assert_eq!(std::fs::read(&blocker).unwrap(), b"earlier result\n");
        }
    }
}
