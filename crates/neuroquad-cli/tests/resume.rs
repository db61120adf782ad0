//! Crash-safe sweeps: a sweep killed with SIGKILL at a random point (seeded:
//! after a random number of journalled rows, at whatever moment of writing that falls) and
//! resumed with `--resume` writes exactly the bytes of an uninterrupted sweep; until then the
//! output folder holds nothing half-written, and a rerun without `--resume` refuses to throw
//! the journal away.

mod common;
use common::Scratch;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_neuroquad"))
}

fn scratch(name: &str) -> Scratch {
    Scratch::new("neuroquad-resume", name)
}

const RUNS: usize = 40;

fn sweep(out: &Path) -> Command {
    let mut c = bin();
    c.args([
        "sweep",
        "circle_wind",
        "--set",
        "duration_s=20",
        "--set",
        "settle_s=5",
    ])
    .args(["--runs", &RUNS.to_string(), "--vary", "plant.cd=0.01..0.1"])
    .args([
        "--vary",
        "wind.mean_speed_m_s=0..4",
        "--no-figures",
        "--out",
    ])
    .arg(out)
    .stdout(Stdio::null())
    .stderr(Stdio::piped());
    c
}

fn journal_lines(out: &Path) -> usize {
    let j = out.parent().unwrap().join(format!(
        ".{}.journal",
        out.file_name().unwrap().to_string_lossy()
    ));
    std::fs::read(j)
        .map(|b| b.iter().filter(|c| **c == b'\n').count())
        .unwrap_or(0)
}

/// SplitMix64: the test's own seeded random points.
fn splitmix(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[test]
fn a_sweep_killed_at_a_random_point_and_resumed_gives_the_uninterrupted_bytes() {
    let d = scratch("kill");
    let whole = d.join("whole");
    let o = sweep(&whole).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut rng = 0x5eed_u64;
    for round in 0..2 {
        let out = d.join(format!("cut{round}"));
        // Kill once the journal holds `k` rows (header + k lines), k in 1..=12.
        let k = 1 + (splitmix(&mut rng) % 12) as usize;
        let mut child = sweep(&out).spawn().unwrap();
        let t0 = Instant::now();
        while journal_lines(&out) < k + 1 {
            assert!(
                t0.elapsed() < Duration::from_secs(120),
                "the sweep never journalled {k} rows"
            );
            std::thread::sleep(Duration::from_millis(1));
        }
        child.kill().unwrap(); // SIGKILL
        let status = child.wait().unwrap();
        assert!(
            !status.success(),
            "round {round}: the sweep finished before the kill"
        );
        let kept = journal_lines(&out).saturating_sub(1);
        assert!(
            kept >= k && kept < RUNS,
            "round {round}: {kept} rows journalled"
        );
        assert!(
            !out.join("sweep.csv").exists(),
            "a half sweep must not look finished"
        );
        // Without --resume the journal is not thrown away.
        let o = sweep(&out).output().unwrap();
        assert_eq!(
            o.status.code(),
            Some(2),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(String::from_utf8_lossy(&o.stderr).contains("--resume"));
        let o = sweep(&out).arg("--resume").output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{err}");
        assert!(err.contains(&format!("resumed: {kept} row(s)")), "{err}");
        for f in ["sweep.csv", "sweep.json"] {
            assert!(
                std::fs::read(whole.join(f)).unwrap() == std::fs::read(out.join(f)).unwrap(),
                "round {round} (killed after {k} rows): {f} differs from the uninterrupted sweep"
            );
        }
        assert_eq!(
            journal_lines(&out),
            0,
            "the journal is removed once the sweep is written"
        );
    }
}

#[test]
fn a_torn_last_journal_line_is_dropped_on_resume() {
    let d = scratch("torn");
    let whole = d.join("whole");
    assert!(sweep(&whole).output().unwrap().status.success());
    let out = d.join("cut");
    let mut child = sweep(&out).spawn().unwrap();
    while journal_lines(&out) < 4 {
        std::thread::sleep(Duration::from_millis(1));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    // Tear the last record in half, as a crash in the middle of an append would.
    let j = d.join(".cut.journal");
    let mut bytes = std::fs::read(&j).unwrap();
    let n = bytes.len();
    bytes.truncate(n - 40);
    std::fs::write(&j, &bytes).unwrap();
    let o = sweep(&out).arg("--resume").output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        std::fs::read(whole.join("sweep.csv")).unwrap(),
        std::fs::read(out.join("sweep.csv")).unwrap()
    );
}
