//! A scenario's `description` is the one line `neuroquad scenarios` prints and the suite's page
//! shows; it quotes numbers its keys set. Every number a description quotes must be one the
//! scenario flies, to the digits it is written with, in the unit the description writes after
//! it (`%` of a fraction or of a change of scale, mm, ms, cm, Hz of a rate or a period, m of a
//! length or a full width): a value of the parsed scenario's world (defaults included), the
//! length of a vector or a list, or what a path's keys make (a circle's speed, acceleration and
//! tilt). A key changed without its description fails here, naming the file and the number.

use neuroquad_sim::Scenario;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

/// Every scenario file of the repository (`scenarios/`, its sub-folders too).
fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            files(&p, out);
        } else if p.extension().is_some_and(|e| e == "toml") {
            out.push(p);
        }
    }
}

/// The numbers in `text`, each with the rounding its digits allow and its unit. A number
/// inside a word (`BMI088`), an exponent (`s^2`) or a figure reference (`Figs. 9-11`) is not a
/// quoted value.
fn quoted(text: &str) -> Vec<Quoted> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if !b[i].is_ascii_digit() {
            i += 1;
            continue;
        }
        let start = i;
        while i < b.len()
            && (b[i].is_ascii_digit()
                || (b[i] == b'.' && i + 1 < b.len() && b[i + 1].is_ascii_digit()))
        {
            i += 1;
        }
        let before = text[..start].chars().next_back();
        let in_word = before.is_some_and(|c| c.is_ascii_alphanumeric() || c == '^' || c == '.');
        let figure = {
            let head = text[..start]
                .trim_end_matches(|c: char| c == ' ' || c == '-' || c.is_ascii_digit() || c == ',');
            head.ends_with("Fig.") || head.ends_with("Figs.")
        };
        if in_word || figure {
            continue;
        }
        let s = &text[start..i];
        let decimals = s.split_once('.').map_or(0, |(_, d)| d.len());
        let unit: String = text[i..]
            .trim_start()
            .chars()
            .take_while(|c| c.is_ascii_alphabetic() || *c == '%')
            .collect();
        out.push(Quoted {
            value: s.parse().unwrap(),
            half: 0.5 * 10f64.powi(-(decimals as i32)),
            unit,
        });
    }
    out
}

/// A number as a description writes it.
#[derive(Debug, PartialEq)]
struct Quoted {
    value: f64,
    /// Half its last place: how far the value it stands for may lie.
    half: f64,
    /// The word after it (`%`, `mm`, `Hz`, `m`).
    unit: String,
}

impl Quoted {
    /// Whether `x`, a value the scenario flies in SI units, is what this quotes.
    fn is(&self, x: f64) -> bool {
        let forms: &[f64] = match self.unit.as_str() {
            // A fraction, or a change of a scale (`mass_scale = 0.9`: 10 % light).
            "%" => &[100.0 * x, 100.0 * (x - 1.0), 100.0 * (1.0 - x)],
            "mm" | "ms" => &[1000.0 * x],
            "cm" => &[100.0 * x],
            // A rate, or the period it is the rate of.
            "Hz" => &[x, 1.0 / x],
            // A length, or the full width of a half width.
            "m" => &[x, x.abs(), 2.0 * x],
            _ => &[x, x.abs()],
        };
        forms
            .iter()
            .any(|f| (f - self.value).abs() <= self.half + 1e-9 * self.value.abs())
    }
}

/// The numbers in a value's `Debug` text (the parsed scenario, defaults included).
fn numbers(debug: &str) -> Vec<f64> {
    debug
        .split(|c: char| !(c.is_ascii_digit() || ".-+eE".contains(c)))
        .filter_map(|t| t.parse::<f64>().ok())
        .filter(|x| x.is_finite())
        .collect()
}

/// What the scenario flies, in SI units: every number its file writes, the values of its
/// world with their defaults (the plant, sensors, wind, path; not the controllers' tables,
/// whose hundreds of numbers would match anything), vectors' and lists' lengths, and a closed
/// path's speed, centripetal acceleration and the tilt that holds it.
fn candidates(sc: &Scenario, table: &toml::Table) -> Vec<f64> {
    let world = format!(
        "{:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?}",
        sc.airframe,
        sc.plant,
        sc.actuators,
        sc.wind,
        sc.events,
        sc.trajectory,
        sc.initial,
        sc.sensors,
        sc.estimator,
        sc.controller.model
    );
    let mut out = numbers(&world);
    out.extend([sc.duration_s, sc.settle_s]);
    let mut stack: Vec<&toml::Value> = table.values().collect();
    while let Some(v) = stack.pop() {
        match v {
            toml::Value::Float(x) => out.push(*x),
            toml::Value::Integer(i) => out.push(*i as f64),
            toml::Value::Array(a) => {
                out.push(a.len() as f64);
                let xs: Vec<f64> = a
                    .iter()
                    .filter_map(|x| x.as_float().or(x.as_integer().map(|i| i as f64)))
                    .collect();
                out.push(xs.iter().map(|x| x * x).sum::<f64>().sqrt());
                stack.extend(a.iter());
            }
            toml::Value::Table(t) => stack.extend(t.values()),
            _ => {}
        }
    }
    let g = sc.airframe.gravity_m_s2;
    let path = table
        .get("trajectory")
        .and_then(|t| t.get("path"))
        .and_then(|p| p.as_table());
    if let Some(p) = path {
        let num = |k: &str| p.get(k).and_then(|v| v.as_float());
        if let (Some(r), Some(t)) = (num("radius_m").or(num("half_width_m")), num("period_s")) {
            let w = 2.0 * PI / t;
            let a = w * w * r;
            out.extend([w * r, a, (a / g).atan().to_degrees()]);
        }
    }
    out
}

/// The numbers the description of the scenario `text` quotes that it does not fly.
fn unmatched(text: &str) -> Vec<f64> {
    let sc = Scenario::from_toml(text).unwrap();
    let table: toml::Table = toml::from_str(text).unwrap();
    let have = candidates(&sc, &table);
    quoted(&sc.description)
        .into_iter()
        .filter(|q| !have.iter().any(|&x| q.is(x)))
        .map(|q| q.value)
        .collect()
}

#[test]
fn every_number_a_description_quotes_is_one_the_scenario_flies() {
    let mut paths = Vec::new();
    files(
        &PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios"),
        &mut paths,
    );
    assert!(paths.len() >= 20, "only {} scenario files", paths.len());
    let mut wrong = Vec::new();
    let mut checked = 0;
    for p in &paths {
        let text = std::fs::read_to_string(p).unwrap();
        checked += quoted(&Scenario::from_toml(&text).unwrap().description).len();
        for q in unmatched(&text) {
            wrong.push(format!("{}: {q}", p.file_name().unwrap().to_string_lossy()));
        }
    }
    assert!(checked >= 100, "only {checked} quoted numbers");
    assert!(
        wrong.is_empty(),
        "numbers a description quotes that its scenario does not fly: {wrong:#?}"
    );
}

/// A description that has drifted from its keys is caught: each edit below quotes a number the
/// scenario does not fly.
#[test]
fn a_drifted_description_is_caught() {
    let builtin = |name: &str| {
        neuroquad_sim::scenario::BUILTINS
            .iter()
            .find(|b| b.name == name)
            .unwrap()
            .toml
    };
    for (name, from, to, number) in [
        ("circle_wind", "40 s period", "45 s period", 45.0),
        ("circle_fast", "at 2.6 m/s", "at 2.9 m/s", 2.9),
        ("circle_fast", "25 deg tilt", "30 deg tilt", 30.0),
        ("rossler_real", "10 % light", "15 % light", 15.0),
        ("crazyflie", "0.072 s motors", "0.08 s motors", 0.08),
    ] {
        let text = builtin(name);
        assert!(text.contains(from), "{name}: no {from:?}");
        assert_eq!(unmatched(text), Vec::<f64>::new(), "{name}");
        assert_eq!(
            unmatched(&text.replace(from, to)),
            [number],
            "{name}: {to:?}"
        );
    }
}

#[test]
fn the_reader_of_descriptions_finds_what_they_quote() {
    let q: Vec<(f64, f64, String)> =
        quoted("1.5 m circle at 2.6 m/s (4.6 m/s^2, Figs. 9-11), BMI088, +25 %, 3x")
            .into_iter()
            .map(|q| (q.value, q.half, q.unit))
            .collect();
    let unit = |u: &str| u.to_string();
    assert_eq!(
        q,
        [
            (1.5, 0.05, unit("m")),
            (2.6, 0.05, unit("m")),
            (4.6, 0.05, unit("m")),
            (25.0, 0.5, unit("%")),
            (3.0, 0.5, unit("x")),
        ]
    );
}
