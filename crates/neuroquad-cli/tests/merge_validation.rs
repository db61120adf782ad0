//! `neuroquad merge` validates everything it reads: each edit of a shard
//! below, found by a fault-injection pass, used to panic (index out of bounds), abort
//! (allocation failure) or be accepted (edited metrics or seeds, `completed = maybe`); each now
//! exits 2 with a message naming the file, and writes nothing.

mod common;
use common::Scratch;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_neuroquad"))
}

fn scratch(name: &str) -> Scratch {
    Scratch::new("neuroquad-mergeval", name)
}

/// Two shards of a 3-run, 2-controller sweep of a 6 s circle.
fn shards(d: &Path) -> [PathBuf; 2] {
    let mk = |i: usize| {
        let out = d.join(format!("s{i}"));
        let o = bin()
            .args([
                "sweep",
                "circle_wind",
                "--set",
                "duration_s=6",
                "--set",
                "settle_s=2",
            ])
            .args([
                "--runs",
                "3",
                "--vary",
                "plant.cd=0.01..0.1",
                "--no-figures",
            ])
            .args(["--controller", "se3", "--controller", "neural-smc"])
            .args(["--shard", &format!("{i}/2"), "--out"])
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        out
    };
    [mk(0), mk(1)]
}

/// Merge copies of the two shards after `edit` changed the first; the stderr of a refusal.
fn refused(d: &Path, name: &str, edit: &dyn Fn(&Path)) -> String {
    let [s0, s1] = shards_cached(d);
    let case = d.join(name);
    let c0 = case.join("s0");
    std::fs::create_dir_all(&c0).unwrap();
    for f in ["shard.json", "sweep.csv", "sweep.json", "timing.json"] {
        std::fs::copy(s0.join(f), c0.join(f)).unwrap();
    }
    edit(&c0);
    let out = case.join("merged");
    let o = bin()
        .arg("merge")
        .arg(&c0)
        .arg(&s1)
        .arg("--no-figures")
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "{name}: {err}");
    assert!(!err.contains("panicked"), "{name}: {err}");
    assert!(!out.exists(), "{name}: a refused merge must write nothing");
    err
}

fn shards_cached(d: &Path) -> [PathBuf; 2] {
    let (s0, s1) = (d.join("s0"), d.join("s1"));
    if !s1.join("shard.json").exists() {
        return shards(d);
    }
    [s0, s1]
}

fn edit_json(dir: &Path, f: impl Fn(&mut Value)) {
    let p = dir.join("shard.json");
    let mut v: Value = serde_json::from_slice(&std::fs::read(&p).unwrap()).unwrap();
    f(&mut v);
    std::fs::write(&p, serde_json::to_vec_pretty(&v).unwrap()).unwrap();
}

fn edit_csv(dir: &Path, f: impl Fn(String) -> String) {
    let p = dir.join("sweep.csv");
    let text = std::fs::read_to_string(&p).unwrap();
    std::fs::write(&p, f(text)).unwrap();
}

/// Replace field `col` of data row `row` (0-based, after the header).
fn set_field(text: String, row: usize, col: usize, value: &str) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut f: Vec<String> = lines[row + 1].split(',').map(str::to_string).collect();
    f[col] = value.to_string();
    lines[row + 1] = f.join(",");
    lines.join("\n") + "\n"
}

#[test]
fn every_edited_shard_is_refused_with_exit_2() {
    let d = scratch("cases");
    shards(&d);
    let e = refused(&d, "shard5", &|c| edit_json(c, |v| v["shard"] = 5.into()));
    assert!(e.contains("shard.json") && e.contains("5/2"), "{e}");
    let e = refused(&d, "shards0", &|c| edit_json(c, |v| v["shards"] = 0.into()));
    assert!(e.contains("shard.json"), "{e}");
    let e = refused(&d, "shards1e12f", &|c| {
        edit_json(c, |v| v["shards"] = serde_json::json!(1e12))
    });
    assert!(e.contains("shard.json"), "{e}");
    let e = refused(&d, "shards1e12", &|c| {
        edit_json(c, |v| v["shards"] = 1_000_000_000_000u64.into())
    });
    assert!(e.contains("shard.json"), "{e}");
    let e = refused(&d, "indices", &|c| {
        edit_json(c, |v| v["indices"] = serde_json::json!([0, 1]))
    });
    assert!(e.contains("indices"), "{e}");
    let e = refused(&d, "runs", &|c| {
        edit_json(c, |v| v["definition"]["runs"] = 4.into())
    });
    assert!(
        e.contains("definition_hash") || e.contains("indices"),
        "{e}"
    );
    let e = refused(&d, "emptylist", &|c| {
        edit_json(
            c,
            |v| {
                v["definition"]["vary"] =
                    serde_json::json!([{"kind": "list", "key": "plant.cd", "values": []}])
            },
        )
    });
    assert!(e.contains("plant.cd"), "{e}");
    // The header: index, seed, controller, plant.cd, then the metrics (steps, pos_rmse_m, ...).
    let e = refused(&d, "metric", &|c| {
        edit_csv(c, |t| set_field(t, 0, 5, "0.001"))
    });
    assert!(e.contains("sweep.csv") && e.contains("checksum"), "{e}");
    let e = refused(&d, "seed", &|c| {
        edit_csv(c, |t| set_field(t, 1, 1, "12345"))
    });
    assert!(e.contains("sweep.csv"), "{e}");
    let e = refused(&d, "maybe", &|c| {
        edit_csv(c, |t| {
            let n = t.lines().next().unwrap().split(',').count();
            set_field(t, 0, n - 2, "maybe")
        })
    });
    assert!(e.contains("maybe"), "{e}");
    let e = refused(&d, "cut", &|c| {
        edit_csv(c, |t| {
            let cut = t.trim_end().rfind(',').unwrap() - 3;
            t[..cut].to_string()
        })
    });
    assert!(e.contains("sweep.csv"), "{e}");
    let e = refused(&d, "dropped", &|c| {
        edit_csv(c, |t| {
            let mut l: Vec<&str> = t.lines().collect();
            l.pop();
            l.join("\n") + "\n"
        })
    });
    assert!(e.contains("sweep.csv") || e.contains("rows"), "{e}");
    let e = refused(&d, "unknownkey", &|c| {
        edit_json(c, |v| v["extra"] = 1.into())
    });
    assert!(e.contains("extra"), "{e}");
}

#[test]
fn a_pipe_or_a_device_in_place_of_a_shard_file_is_refused_without_waiting_or_reading_it() {
    let d = scratch("special");
    shards(&d);
    // A FIFO nobody writes to: opening it for reading used to wait forever.
    let e = refused(&d, "fifo", &|c| {
        let p = c.join("sweep.csv");
        std::fs::remove_file(&p).unwrap();
        let made = Command::new("mkfifo").arg(&p).status().unwrap();
        assert!(made.success());
    });
    assert!(
        e.contains("sweep.csv") && e.contains("not a regular file"),
        "{e}"
    );
    // /dev/zero has no end: an unbounded read would fill memory.
    for f in ["sweep.csv", "shard.json"] {
        let e = refused(&d, &format!("zero-{f}"), &|c| {
            let p = c.join(f);
            std::fs::remove_file(&p).unwrap();
            std::os::unix::fs::symlink("/dev/zero", &p).unwrap();
        });
        assert!(
            e.contains(f) && e.contains("not a regular file"),
            "{f}: {e}"
        );
    }
    // A sweep.csv far longer than the rows its shard.json promises.
    let e = refused(&d, "long", &|c| {
        let p = c.join("sweep.csv");
        let f = std::fs::OpenOptions::new().append(true).open(&p).unwrap();
        f.set_len(64 << 20).unwrap();
    });
    assert!(e.contains("sweep.csv") && e.contains("accepted"), "{e}");
}
