//! `scenario::KEYS` says what validation does: every declared default, written into a scenario,
//! parses to the same scenario as leaving the key out, and every finite end of every declared
//! number range (the bounds validation reads) is where the parser starts refusing the key (just outside: refused naming it;
//! the end itself: accepted when the range includes it, refused when it does not). The book's
//! scenario-keys page is generated from `KEYS` (`tests/book_reference.rs`).

use neuroquad_sim::overrides::set_dotted;
use neuroquad_sim::scenario::{KeyDoc, Number, KEYS};
use neuroquad_sim::{Scenario, Simulation};
use toml::Value;

const CIRCLE: &str = r#"
name = "t"
duration_s = 12.0
[trajectory.path]
kind = "circle"
radius_m = 1.0
period_s = 20.0
altitude_m = 1.0
"#;

/// The scenario a key is probed in: one where the key's table exists and its siblings that the
/// parser requires are set.
fn context(key: &str) -> String {
    let path = |body: &str| {
        CIRCLE
            .split("[trajectory.path]")
            .next()
            .unwrap()
            .to_string()
            + body
    };
    let tail = key.rsplit('.').next().unwrap();
    let mut s = if key.starts_with("trajectory.path.") {
        match tail {
            "position_m" => path("[trajectory.path]\nkind = \"hover\"\nposition_m = [0.0, 0.0, 1.0]\n"),
            "climb_m_s" => path(
                "[trajectory.path]\nkind = \"helix\"\nradius_m = 1.0\nperiod_s = 20.0\naltitude_m = 1.0\nclimb_m_s = 0.1\n",
            ),
            "half_width_m" => path(
                "[trajectory.path]\nkind = \"figure8\"\nhalf_width_m = 1.0\nperiod_s = 20.0\naltitude_m = 1.0\n",
            ),
            "a" | "b" | "c" | "tau_s" | "burn_in_steps" | "initial_state" | "scale"
            | "offset_m" => path("[trajectory.path]\nkind = \"rossler\"\n"),
            _ => CIRCLE.to_string(),
        }
    } else {
        CIRCLE.to_string()
    };
    let extra = match key {
        "trajectory.yaw.yaw_deg" => "[trajectory.yaw]\nkind = \"hold\"\n",
        "trajectory.yaw.rate_deg_s" | "trajectory.yaw.start_deg" => {
            "[trajectory.yaw]\nkind = \"ramp\"\nrate_deg_s = 1.0\n"
        }
        k if k.starts_with("events[") => "[[events]]\nt_s = 1.0\nmass_scale = 1.0\n",
        k if k.starts_with("wind.gusts[") => {
            "[[wind.gusts]]\nstart_s = 1.0\nduration_s = 1.0\namplitude_m_s = [0.0, 0.0, 0.0]\n"
        }
        k if k.starts_with("actuators.faults[") => {
            "[[actuators.faults]]\nrotor = 1\nt_s = 1.0\nefficiency = 1.0\n"
        }
        "wind.turbulence.altitude_m" | "wind.turbulence.min_airspeed_m_s" => {
            "[wind.turbulence]\nw20_kt = 10.0\n"
        }
        "wind.turbulence.sigma_m_s" => "[wind.turbulence]\nlength_m = [10.0, 10.0, 10.0]\n",
        "wind.turbulence.length_m" => "[wind.turbulence]\nsigma_m_s = [1.0, 1.0, 1.0]\n",
        k if k.starts_with("sensors.imu.") => "[sensors.imu]\n",
        // The position sensor's default 100 Hz needs a sub-step that divides its 10 ms.
        k if k.starts_with("sensors.position.") => "[plant]\nsubsteps = 10\n[sensors.position]\n",
        "sensors.attitude.std_deg" => {
            "[plant]\nsubsteps = 10\n[sensors.position]\n[sensors.attitude]\nsource = \"mocap\"\n"
        }
        "estimator.alignment_s" => {
            "[plant]\nsubsteps = 10\n[sensors.imu]\n[sensors.position]\n[estimator]\nkind = \"ekf\"\n"
        }
        "estimator.fusion_rate_hz" => {
            "[plant]\nsubsteps = 10\n[sensors.imu]\n[sensors.position]\n[estimator]\nkind = \"ekf-horizon\"\n"
        }
        // The heaviest airframe still hovers on the strongest rotors.
        "airframe.mass_kg" | "airframe.gravity_m_s2" => "[airframe]\nthrust_max_n = 1e6\n",
        // The slowest control rate with a filter the default controllers' tables accept there.
        "airframe.ts_s" => "[controller.indi]\nfilter_hz = 0.1\n",
        "controller.model.mass_kg" | "controller.model.mass_scale" => {
            "[airframe]\nthrust_max_n = 1e6\n"
        }
        "events[i].mass_scale" => "",
        _ => "",
    };
    s.push_str(extra);
    if key == "events[i].mass_scale" {
        s = s.replace("[[events]]", "[airframe]\nthrust_max_n = 1e6\n[[events]]");
    }
    s
}

/// `text` parsed, with `key` set to `v` (`None`: the parser's refusal, field and reason).
fn parse(text: &str, key: &str, v: Option<Value>) -> Result<Scenario, (String, String)> {
    let mut doc: Value = toml::from_str(text).unwrap();
    if let Some(v) = v {
        let key = key.replace("[i]", "[0]");
        // An array the scenario holds is set element by element (the first; the others keep
        // values inside the range), one it does not hold as a whole.
        let held = key
            .split('.')
            .try_fold(&doc, |t, part| match part.split_once('[') {
                Some((name, _)) => t.get(name)?.get(0),
                None => t.get(part),
            })
            .is_some();
        let done = match &v {
            Value::Array(a) if held => {
                Some(set_dotted(&mut doc, &format!("{key}[0]"), a[0].clone()))
            }
            _ => None,
        };
        match done {
            Some(r) => r,
            None => set_dotted(&mut doc, &key, v),
        }
        .map_err(|e| ("set".to_string(), e.to_string()))?;
    }
    Scenario::from_value(doc).map_err(|e| (e.field, e.reason))
}

/// The value `x` as the key takes it: an integer, a float, or an array of `len` of them.
fn value(d: &KeyDoc, x: f64) -> Value {
    match d.number {
        Number::Whole(_) => Value::Integer(x as i64),
        Number::Each(_) => Value::Array(vec![Value::Float(x); array_len(d)]),
        _ => Value::Float(x),
    }
}

fn array_len(d: &KeyDoc) -> usize {
    match d.key {
        "trajectory.path.center_m" => 2,
        _ => 3,
    }
}

/// What `sc` flies: the simulation it builds, without the scenario text it came from (a key
/// left out and its default written in can differ there, as `None` and `Some`).
fn resolved(sc: Scenario) -> String {
    let sim = Simulation::new(sc).unwrap();
    let d = format!("{sim:?}");
    d[d.find(", params: Params").unwrap()..].to_string()
}

/// `a` and `b` alike but for numbers that differ in their last bits (a default written in
/// decimal, `190` µg, scaled at parse time, against the same default held in SI units).
fn same_numbers(a: &str, b: &str) -> bool {
    let split = |s: &str| -> Vec<String> {
        s.split(|c: char| !(c.is_ascii_digit() || ".-+eE".contains(c)))
            .map(str::to_string)
            .collect()
    };
    let (x, y) = (split(a), split(b));
    x.len() == y.len()
        && x.iter().zip(&y).all(|(p, q)| {
            p == q
                || matches!((p.parse::<f64>(), q.parse::<f64>()),
                    (Ok(u), Ok(v)) if (u - v).abs() <= 1e-12 * u.abs().max(v.abs()))
        })
}

#[test]
fn every_declared_default_is_the_parsers() {
    let mut checked = 0;
    let mut wrong = Vec::new();
    for d in KEYS {
        let Ok(v) = toml::from_str::<toml::Table>(&format!("v = {}", d.default)) else {
            continue;
        };
        let v = v["v"].clone();
        let text = context(d.key);
        let without = parse(&text, d.key, None)
            .unwrap_or_else(|e| panic!("{}: the probe scenario is refused: {e:?}", d.key));
        let with = match parse(&text, d.key, Some(v)) {
            Ok(sc) => sc,
            Err(e) => {
                wrong.push(format!("{} = {} is refused: {e:?}", d.key, d.default));
                continue;
            }
        };
        if with != without && !same_numbers(&resolved(with), &resolved(without)) {
            wrong.push(format!("{} = {}", d.key, d.default));
        }
        checked += 1;
    }
    assert!(
        wrong.is_empty(),
        "declared defaults the parser does not fly: {wrong:#?}"
    );
    assert!(checked >= 60, "only {checked} defaults checked");
}

#[test]
fn every_declared_range_is_where_the_parser_refuses() {
    let mut checked = 0;
    let mut wrong = Vec::new();
    for d in KEYS {
        let Some(b) = d.bounds() else {
            continue;
        };
        let finite = |v: f64| Some(v).filter(|v| v.is_finite());
        let (lo, lo_in, hi, hi_in) = (finite(b.lo), b.lo_closed, finite(b.hi), b.hi_closed);
        let text = context(d.key);
        let integer = matches!(d.number, Number::Whole(_));
        let named = |field: &str| field.starts_with(&d.key.replace("[i]", "[0]"));
        let probe = |x: f64| parse(&text, d.key, Some(value(d, x)));
        let step = |x: f64| {
            if integer {
                1.0
            } else {
                x.abs().max(1.0) * 1e-6
            }
        };
        for (end, included, outward) in [(lo, lo_in, -1.0), (hi, hi_in, 1.0)] {
            let Some(end) = end else { continue };
            if integer && end >= i64::MAX as f64 {
                continue;
            }
            let outside = end + outward * step(end);
            match probe(outside) {
                Err((field, _)) if named(&field) => {}
                other => wrong.push(format!(
                    "{} = {outside} (outside {}) is not refused naming the key: {:?}",
                    d.key,
                    d.range(),
                    other.map(|_| "accepted")
                )),
            }
            match (probe(end), included) {
                (Ok(_), true) => {}
                (Err((field, _)), false) if named(&field) => {}
                (got, _) => wrong.push(format!(
                    "{} = {end} (an end of {}, {}): {:?}",
                    d.key,
                    d.range(),
                    if included { "included" } else { "left out" },
                    got.map(|_| "accepted")
                )),
            }
            checked += 1;
        }
    }
    assert!(
        wrong.is_empty(),
        "declared ranges the parser does not enforce: {wrong:#?}"
    );
    assert!(checked >= 80, "only {checked} range ends checked");
}
