//! A seeded fuzz of the inputs: a few hundred single mutations of the
//! built-in scenario files and of `--set` values, each checked by `neuroquad check` (every
//! validation `run` does before its first step, the reference's burn-in and streaming pass
//! included). Every case must end within its time limit (a timeout kills the child: a hang is a
//! failure, not a slow test), never panic, exit 0 or 2, and when it exits 2 name the mutated
//! key as the user wrote it. Mutations that can only be invalid (a number out of every range,
//! NaN, a wrong type, a misspelt key) must exit 2.

mod common;
use common::Scratch;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use toml::Value;

const LIMIT: Duration = Duration::from_secs(60);

fn splitmix(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Run `neuroquad` with `args` under the time limit: `(exit code, stderr)`.
fn check(args: &[String]) -> (Option<i32>, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_neuroquad"))
        .arg("check")
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        if t0.elapsed() > LIMIT {
            child.kill().unwrap();
            panic!(
                "`neuroquad check {}` hangs (killed after {LIMIT:?})",
                args.join(" ")
            );
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    let out = child.wait_with_output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A leaf of a scenario: its dotted path, its value, and whether its parent is a table.
struct Leaf {
    path: String,
    value: Value,
    in_table: bool,
}

fn leaves(v: &Value, path: &str, in_table: bool, out: &mut Vec<Leaf>) {
    match v {
        Value::Table(t) => {
            for (k, x) in t {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                leaves(x, &p, true, out);
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                leaves(x, &format!("{path}[{i}]"), false, out);
            }
        }
        _ => out.push(Leaf {
            path: path.to_string(),
            value: v.clone(),
            in_table,
        }),
    }
}

/// The container and last key/index of `path` in `root`.
fn parent<'a>(root: &'a mut Value, path: &str) -> (&'a mut Value, String) {
    let mut parts: Vec<String> = Vec::new();
    for seg in path.split('.') {
        let mut it = seg.split('[');
        parts.push(it.next().unwrap().to_string());
        for idx in it {
            parts.push(format!("[{}", idx.trim_end_matches(']')));
        }
    }
    let last = parts.pop().unwrap();
    let mut cur = root;
    for p in parts {
        cur = match p.strip_prefix('[') {
            Some(i) => &mut cur[i.parse::<usize>().unwrap()],
            None => cur.get_mut(&p).unwrap(),
        };
    }
    (cur, last)
}

fn set(root: &mut Value, path: &str, v: Value) {
    let (c, last) = parent(root, path);
    match last.strip_prefix('[') {
        Some(i) => c[i.parse::<usize>().unwrap()] = v,
        None => {
            c.as_table_mut().unwrap().insert(last, v);
        }
    }
}

/// A mutation: the new value (TOML text for `--set`), and whether it must be refused.
fn mutate(leaf: &Leaf, kind: u64) -> Option<(Value, String, bool)> {
    let numeric = matches!(leaf.value, Value::Float(_) | Value::Integer(_));
    Some(match kind {
        0 if numeric => (Value::Float(1e300), "1e300".into(), true),
        1 if numeric => (Value::Float(-1e300), "-1e300".into(), true),
        2 if numeric => (Value::Float(f64::NAN), "nan".into(), true),
        3 => match &leaf.value {
            Value::String(_) => (Value::Float(1.5), "1.5".into(), true),
            Value::Boolean(_) => (Value::Integer(2), "2".into(), true),
            _ => (Value::String("x".into()), "\"x\"".into(), true),
        },
        // Any other number: valid or refused, but never a panic or a hang.
        4 if numeric => (Value::Float(7.0), "7.0".into(), false),
        5 if numeric => (Value::Integer(0), "0".into(), false),
        _ => return None,
    })
}

fn scratch() -> Scratch {
    Scratch::new("neuroquad-fuzz", "run")
}

fn verdict(
    what: &str,
    key: &str,
    must_fail: bool,
    (code, err): (Option<i32>, String),
    n: &mut usize,
) {
    *n += 1;
    assert!(!err.contains("panicked"), "{what}: panic: {err}");
    match code {
        Some(0) => assert!(!must_fail, "{what}: accepted"),
        Some(2) => assert!(
            err.contains(key),
            "{what}: the message does not name `{key}`: {err}"
        ),
        other => panic!("{what}: exit {other:?}: {err}"),
    }
}

#[test]
fn mutated_scenarios_and_settings_exit_0_or_2_naming_the_key() {
    let d = scratch();
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios");
    let mut rng = 0x00f0_220e_u64;
    let mut cases = 0;
    for name in ["rossler", "circle_wind"] {
        let text = std::fs::read_to_string(Path::new(root).join(format!("{name}.toml"))).unwrap();
        let base = Value::Table(toml::from_str(&text).unwrap());
        let mut all = Vec::new();
        leaves(&base, "", true, &mut all);
        // File mutations: a value, a misspelt key, a removed key.
        for i in 0..110 {
            let leaf = &all[(splitmix(&mut rng) % all.len() as u64) as usize];
            let kind = splitmix(&mut rng) % 8;
            let mut v = base.clone();
            let (key, must_fail) = if kind == 6 && leaf.in_table {
                let (c, last) = parent(&mut v, &leaf.path);
                let t = c.as_table_mut().unwrap();
                let x = t.remove(&last).unwrap();
                t.insert(format!("{last}x"), x);
                (format!("{}x", leaf.path), true)
            } else if kind == 7 && leaf.in_table {
                let (c, last) = parent(&mut v, &leaf.path);
                c.as_table_mut().unwrap().remove(&last);
                (leaf.path.clone(), false)
            } else if let Some((x, _, fail)) = mutate(leaf, kind % 6) {
                set(&mut v, &leaf.path, x);
                (leaf.path.clone(), fail)
            } else {
                continue;
            };
            let file = d.join(format!("{name}-{i}.toml"));
            std::fs::write(&file, toml::to_string(&v).unwrap()).unwrap();
            let what = format!("{name} file, {key} (kind {kind})");
            verdict(
                &what,
                &key,
                must_fail,
                check(&[file.display().to_string()]),
                &mut cases,
            );
        }
        // `--set` mutations of the file's own keys.
        for _ in 0..70 {
            let leaf = &all[(splitmix(&mut rng) % all.len() as u64) as usize];
            let kind = splitmix(&mut rng) % 6;
            let Some((_, text, must_fail)) = mutate(leaf, kind) else {
                continue;
            };
            let what = format!("{name} --set {}={text}", leaf.path);
            let args = [
                name.to_string(),
                "--set".into(),
                format!("{}={text}", leaf.path),
            ];
            verdict(&what, &leaf.path, must_fail, check(&args), &mut cases);
        }
        // `--set` on keys the file does not have (tables and elements created by the setting).
        for key in [
            "events[0].t_s",
            "events[1].mass_scale",
            "wind.gusts[0].start_s",
            "wind.turbulence.w20_kt",
            "trajectory.path.burn_in_steps",
            "trajectory.yaw.rate_deg_s",
            "sensors.position_std_m",
            "initial.offset_m[1]",
            "airframe.ts_s",
            "airframe.inertia_kg_m2[2]",
            "limits.max_tilt_deg",
            "plant.substeps",
            "plant.cdd",
            "controller.neural_smc.k1",
            "controller.neural_smc.rate_training.q",
            "controller.neural_smc.warmup_steps",
            "controller.se3.att_wn_rad_s",
            "controller.se3.min_lift_fraction",
        ] {
            for text in ["1e300", "-1e300", "\"x\""] {
                let what = format!("{name} --set {key}={text}");
                let args = [name.to_string(), "--set".into(), format!("{key}={text}")];
                verdict(&what, key, true, check(&args), &mut cases);
            }
        }
    }
    assert!(cases > 300, "only {cases} cases ran");
    let _ = std::fs::remove_dir_all(&d);
}
