//! Which figures a run draws, from the recorded columns. The paper's figures:
//!
//! | file | paper | what |
//! | --- | --- | --- |
//! | `path_3d.png` | Fig. 6 / Fig. 9 | 3-D path with the reference |
//! | `position_yaw.png` | Fig. 7 | x, y, z and psi against their references |
//! | `thrusts.png` | Fig. 8 | the four rotor thrusts (with the limits) |
//! | `flapping.png` | Fig. 10 | per-rotor flapping disturbances δu, δv (flapping on) |
//! | `wind_body.png` | Fig. 11 | wind in body axes (windy scenarios) |
//! | `tracking_error.png` | - | position error norm and yaw error |
//! | `ident_error.png` | - | identification error per state group (controllers with an identifier) |
//! | `weights.png` | - | the RHONN's adapted weights |
//! | `sliding.png` | - | the sliding variables S1, S2 |

use crate::plot::{self, Panel, Series};
use crate::Result;
use neuroquad_core::math::wrap_pi;
use neuroquad_core::state::STATE_NAMES;
use neuroquad_core::telemetry::{Signal, SignalGroup};
use neuroquad_sim::eval::store::ColumnStore;
use neuroquad_sim::Scenario;
use std::path::Path;

fn series<'a>(label: &'a str, x: &'a [f64], y: &'a [f64], dashed: bool) -> Series<'a> {
    Series {
        label,
        x,
        y,
        dashed,
    }
}

/// Draw every figure that applies to this run into `dir`.
pub fn draw(dir: &Path, sc: &Scenario, rec: &ColumnStore, svg: bool) -> Result<()> {
    if rec.rows() == 0 {
        return Ok(());
    }
    let col = |n: &str| rec.col(n).unwrap_or(&[]);
    let t = col("t");
    let name = &sc.name;

    let actual: Vec<[f64; 3]> = (0..rec.rows())
        .map(|i| [col("x")[i], col("y")[i], col("z")[i]])
        .collect();
    let reference: Vec<[f64; 3]> = (0..rec.rows())
        .map(|i| [col("x_ref")[i], col("y_ref")[i], col("z_ref")[i]])
        .collect();
    plot::path_3d(
        &dir.join("path_3d"),
        &format!("{name}: 3-D path"),
        &actual,
        &reference,
        svg,
    )?;

    let deg = |v: &[f64]| v.iter().map(|a| a.to_degrees()).collect::<Vec<_>>();
    let (psi, psi_ref) = (deg(col("psi")), deg(col("psi_ref")));
    plot::panels(
        &dir.join("position_yaw"),
        &format!("{name}: position and yaw against the reference"),
        "t [s]",
        &[
            Panel {
                y_label: "x [m]",
                series: vec![
                    series("x", t, col("x"), false),
                    series("x_ref", t, col("x_ref"), true),
                ],
            },
            Panel {
                y_label: "y [m]",
                series: vec![
                    series("y", t, col("y"), false),
                    series("y_ref", t, col("y_ref"), true),
                ],
            },
            Panel {
                y_label: "z [m]",
                series: vec![
                    series("z", t, col("z"), false),
                    series("z_ref", t, col("z_ref"), true),
                ],
            },
            Panel {
                y_label: "psi [deg]",
                series: vec![
                    series("psi", t, &psi, false),
                    series("psi_ref", t, &psi_ref, true),
                ],
            },
        ],
        svg,
    )?;

    plot::panels(
        &dir.join("thrusts"),
        &format!("{name}: rotor thrusts"),
        "t [s]",
        &[
            Panel {
                y_label: "T1, T2 [N]",
                series: vec![
                    series("T1", t, col("T1"), false),
                    series("T2", t, col("T2"), false),
                ],
            },
            Panel {
                y_label: "T3, T4 [N]",
                series: vec![
                    series("T3", t, col("T3"), false),
                    series("T4", t, col("T4"), false),
                ],
            },
            Panel {
                y_label: "mass [kg]",
                series: vec![series("mass", t, col("mass"), false)],
            },
        ],
        svg,
    )?;

    let err: Vec<f64> = (0..rec.rows())
        .map(|i| {
            let d = [
                col("x")[i] - col("x_ref")[i],
                col("y")[i] - col("y_ref")[i],
                col("z")[i] - col("z_ref")[i],
            ];
            (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt() * 100.0
        })
        .collect();
    let yaw_err: Vec<f64> = (0..rec.rows())
        .map(|i| wrap_pi(col("psi")[i] - col("psi_ref")[i]).to_degrees())
        .collect();
    plot::panels(
        &dir.join("tracking_error"),
        &format!("{name}: tracking error (scored from t = {} s)", sc.settle_s),
        "t [s]",
        &[
            Panel {
                y_label: "|p - p_ref| [cm]",
                series: vec![series("position error", t, &err, false)],
            },
            Panel {
                y_label: "psi error [deg]",
                series: vec![series("yaw error", t, &yaw_err, false)],
            },
        ],
        svg,
    )?;

    if sc.plant.flapping {
        let rotor = |i: usize| -> Panel {
            let (du, dv) = (
                rec.col(&format!("flap_du{i}")).unwrap_or(&[]),
                rec.col(&format!("flap_dv{i}")).unwrap_or(&[]),
            );
            Panel {
                y_label: ["rotor 1", "rotor 2", "rotor 3", "rotor 4"][i - 1],
                series: vec![
                    series("delta_u", t, du, false),
                    series("delta_v", t, dv, false),
                ],
            }
        };
        plot::panels(
            &dir.join("flapping"),
            &format!(
                "{name}: blade-flapping disturbances (flap angle {} deg)",
                sc.plant.flap_angle_deg
            ),
            "t [s]",
            &[rotor(1), rotor(2), rotor(3), rotor(4)],
            svg,
        )?;
    }
    if !sc.wind.is_calm() {
        plot::panels(
            &dir.join("wind_body"),
            &format!("{name}: wind velocity in the body frame"),
            "t [s]",
            &[
                Panel {
                    y_label: "u_w [m/s]",
                    series: vec![series("wind along b1", t, col("wind_u"), false)],
                },
                Panel {
                    y_label: "v_w [m/s]",
                    series: vec![series("wind along b2", t, col("wind_v"), false)],
                },
                Panel {
                    y_label: "w_w [m/s]",
                    series: vec![series("wind along b3", t, col("wind_w"), false)],
                },
            ],
            svg,
        )?;
    }
    identifier_figures(dir, name, rec, t, svg)
}

/// Identification error, weights and sliding variables, for controllers that expose them:
/// signals are selected by their declared group (and split into panels by unit), never by name.
fn identifier_figures<'a>(
    dir: &Path,
    name: &str,
    rec: &'a ColumnStore,
    t: &'a [f64],
    svg: bool,
) -> Result<()> {
    /// Panel of the state component `i` (STATE_NAMES order: three per group).
    const GROUPS: [&str; 4] = [
        "attitude [rad]",
        "rates [rad/s]",
        "position [m]",
        "velocity [m/s]",
    ];
    let in_group = |g: SignalGroup| -> Vec<&'a Signal> {
        rec.signals().iter().filter(|s| s.group == g).collect()
    };
    let col = |n: &str| rec.col(n).unwrap_or(&[]);
    let estimates: Vec<(usize, &Signal)> = in_group(SignalGroup::StateEstimate)
        .into_iter()
        .filter_map(|s| {
            s.estimates
                .filter(|i| *i < STATE_NAMES.len())
                .map(|i| (i, s))
        })
        .collect();
    if !estimates.is_empty() {
        let owned: Vec<(String, &'static str, Vec<f64>)> = estimates
            .iter()
            .map(|(i, s)| {
                let c = STATE_NAMES[*i];
                let e: Vec<f64> = col(c).iter().zip(col(s.name)).map(|(a, b)| a - b).collect();
                (format!("{c} - {}", s.name), GROUPS[i / 3], e)
            })
            .collect();
        let panels: Vec<Panel> = GROUPS
            .iter()
            .map(|label| Panel {
                y_label: label,
                series: owned
                    .iter()
                    .filter(|(_, l, _)| l == label)
                    .map(|(n, _, e)| series(n, t, e, false))
                    .collect(),
            })
            .collect();
        plot::panels(
            &dir.join("ident_error"),
            &format!("{name}: identification error x - xhat"),
            "t [s]",
            &panels,
            svg,
        )?;
    }
    let with_unit = |signals: &[&'a Signal], unit: &str| -> Vec<Series<'a>> {
        signals
            .iter()
            .filter(|s| s.unit == unit)
            .map(|s| series(s.name, t, col(s.name), false))
            .collect()
    };
    let weights = in_group(SignalGroup::AdaptedWeight);
    if !weights.is_empty() {
        plot::panels(
            &dir.join("weights"),
            &format!("{name}: RHONN adapted weights"),
            "t [s]",
            &[
                Panel {
                    y_label: "rate neurons",
                    series: with_unit(&weights, "rad/s"),
                },
                Panel {
                    y_label: "velocity neurons",
                    series: with_unit(&weights, "m/s"),
                },
            ],
            svg,
        )?;
    }
    let sliding = in_group(SignalGroup::SlidingVariable);
    if !sliding.is_empty() {
        plot::panels(
            &dir.join("sliding"),
            &format!("{name}: sliding variables"),
            "t [s]",
            &[
                Panel {
                    y_label: "S1 = z2 [rad/s]",
                    series: with_unit(&sliding, "rad/s"),
                },
                Panel {
                    y_label: "S2 = z4 [m/s]",
                    series: with_unit(&sliding, "m/s"),
                },
            ],
            svg,
        )?;
    }
    Ok(())
}
