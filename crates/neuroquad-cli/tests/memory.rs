//! Memory stays bounded for any valid duration : the peak resident set of
//! `neuroquad run` does not grow with the number of steps. The CSV streams to disk, the
//! figure copy is bounded, and the reference is generated as the run goes (a stored table of
//! 88 bytes per step would add 16 MB for the longer run below).
//!
//! The peak is the child's own `ru_maxrss`, read with `wait4` on its pid (not
//! `RUSAGE_CHILDREN`, which other tests' children would pollute). The command that prints
//! the peak for a million steps and writes it into the book is `python/bench/memory.py`
//! (`docs/src/results/speed.md`).

use std::path::Path;
use std::process::Command;

/// Peak RSS in kB of `neuroquad run circle_wind` for `duration_s`, with `extra` flags.
fn peak_kb(out: &Path, duration_s: u32, extra: &[&str]) -> i64 {
    let child = Command::new(env!("CARGO_BIN_EXE_neuroquad"))
        .args(["run", "circle_wind", "--controller", "se3", "--out"])
        .arg(out)
        .args(["--set", &format!("duration_s={duration_s}")])
        .args(extra)
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let pid = child.id() as libc::pid_t;
    let mut status = 0;
    // SAFETY: an all-zero rusage is a valid value for wait4 to overwrite.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: `pid` is our own child, not yet reaped (the `Child` is never waited on).
    let r = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
    assert_eq!(r, pid, "wait4 failed");
    assert!(
        libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0,
        "run failed: {status}"
    );
    std::mem::forget(child);
    usage.ru_maxrss
}

#[test]
fn peak_memory_does_not_grow_with_the_run_length() {
    let d = std::env::temp_dir().join(format!("neuroquad-memory-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    // 20 000 and 200 000 steps, the CSV streamed.
    let flags = ["--no-figures"];
    let short = peak_kb(&d, 400, &flags);
    let long = peak_kb(&d, 4_000, &flags);
    let csv = std::fs::metadata(d.join("circle_wind/timeseries.csv")).unwrap();
    assert!(
        csv.len() > 200_000 * 100,
        "the long run wrote {} bytes",
        csv.len()
    );
    println!("peak RSS: 20 000 steps {short} kB, 200 000 steps {long} kB");
    // Ten times the steps, a few MB at most more (allocator noise); a per-step table of
    // 88 bytes would add 16 MB.
    assert!(
        long - short < 6_000,
        "peak RSS grew from {short} kB to {long} kB"
    );
    let _ = std::fs::remove_dir_all(&d);
}
