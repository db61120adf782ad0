//! Figures end to end: files, formats, determinism, decimation, degenerate input, strokes.

use super::axes::{category_name, color, text};
use super::data::{decimate_3d, decimate_xy, fmt_value, padded, MAX_LINE_POINTS, MAX_PATH_POINTS};
use super::stroke::{dash, split_sharp_turns};
use super::*;
use std::path::PathBuf;

const PNG_SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a];

/// A fresh directory per test (so parallel tests never see each other's files), removed
/// again when the test ends.
struct TempDir(PathBuf);

impl std::ops::Deref for TempDir {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for TempDir {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn temp_dir(name: &str) -> TempDir {
    let dir =
        std::env::temp_dir().join(format!("neuroquad-plot-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create temp dir");
    TempDir(dir)
}

fn assert_png(path: &Path) {
    let bytes = std::fs::read(path).expect("read png");
    assert!(bytes.len() > 1000, "{} is too small", path.display());
    assert_eq!(bytes[..8], PNG_SIGNATURE, "{} is not a PNG", path.display());
}

/// No temporary may survive a write, successful or not.
fn assert_no_partial(dir: &Path) {
    for entry in std::fs::read_dir(dir).expect("read dir") {
        let name = entry.expect("dir entry").file_name();
        assert!(
            !name.to_string_lossy().contains(".partial"),
            "left behind: {name:?}"
        );
    }
}

fn wave(n: usize, f: impl Fn(f64) -> f64) -> (Vec<f64>, Vec<f64>) {
    let t: Vec<f64> = (0..n).map(|k| k as f64 * 0.02).collect();
    let y = t.iter().map(|&t| f(t)).collect();
    (t, y)
}

#[test]
fn embedded_font_renders_text() {
    ensure_font().expect("font registers");
    let (w, h) = (200u32, 60u32);
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.draw(&Text::new("Thrust", (10, 10), text(30)))
            .expect("draw text");
        root.present().expect("present");
    }
    let dark = buf.chunks(3).filter(|p| p.iter().all(|&c| c < 128)).count();
    assert!(dark > 100, "text left only {dark} dark pixels");
}

#[test]
fn panels_write_png_and_svg() {
    let dir = temp_dir("panels");
    let (t, x) = wave(500, |t| t.sin());
    let (_, xr) = wave(500, |t| (t - 0.1).sin());
    let p = [
        Panel {
            y_label: "x [m]",
            series: vec![
                Series {
                    label: "x",
                    x: &t,
                    y: &x,
                    dashed: false,
                },
                Series {
                    label: "x_ref",
                    x: &t,
                    y: &xr,
                    dashed: true,
                },
            ],
        },
        Panel {
            y_label: "z [m]",
            series: vec![Series {
                label: "z",
                x: &t,
                y: &xr,
                dashed: false,
            }],
        },
    ];
    let stem = dir.join("position");
    panels(&stem, "Position & <tracking>", "t [s]", &p, true).expect("panels");
    assert_png(&stem.with_extension("png"));
    let svg = std::fs::read_to_string(stem.with_extension("svg")).expect("svg");
    assert!(svg.contains("Position &amp; &lt;tracking&gt;"));
    assert!(svg.contains("x_ref"));
    assert_no_partial(&dir);
}

#[test]
fn path_3d_writes_png_and_svg() {
    let dir = temp_dir("path3d");
    let reference: Vec<[f64; 3]> = (0..2000)
        .map(|k| {
            let a = k as f64 * 0.01;
            [a.cos(), a.sin(), 1.0 + 0.1 * a]
        })
        .collect();
    let actual: Vec<[f64; 3]> = reference
        .iter()
        .map(|p| [p[0] * 1.05, p[1] * 0.95, p[2]])
        .collect();
    let stem = dir.join("path");
    path_3d(&stem, "3D view", &actual, &reference, true).expect("path_3d");
    assert_png(&stem.with_extension("png"));
    let svg = std::fs::read_to_string(stem.with_extension("svg")).expect("svg");
    assert!(svg.contains("3D view"));
    assert_no_partial(&dir);
}

#[test]
fn distributions_scatter_bars_write_png_and_svg() {
    let dir = temp_dir("stats");
    let a: Vec<f64> = (0..50).map(|i| (i as f64 * 0.37).sin()).collect();
    let b: Vec<f64> = (0..7).map(|i| i as f64).collect();
    let stem = dir.join("dist");
    distributions(
        &stem,
        "RMSE by controller",
        "RMSE [m]",
        &[("a", &a), ("b", &b)],
        true,
    )
    .expect("distributions");
    assert_png(&stem.with_extension("png"));
    assert!(std::fs::read_to_string(stem.with_extension("svg"))
        .expect("svg")
        .contains("RMSE by controller"));

    let stem = dir.join("scatter");
    scatter(
        &stem,
        "RMSE vs drag",
        "cd [-]",
        "RMSE [m]",
        &[("a", &b, &b), ("b", &b, &a[..7])],
        true,
    )
    .expect("scatter");
    assert_png(&stem.with_extension("png"));
    assert!(std::fs::read_to_string(stem.with_extension("svg"))
        .expect("svg")
        .contains("RMSE vs drag"));

    let stem = dir.join("bars");
    bars(
        &stem,
        "Max error",
        "error [m]",
        &[("paper", 0.12), ("pid", -0.3), ("nan", f64::NAN)],
        true,
    )
    .expect("bars");
    assert_png(&stem.with_extension("png"));
    assert!(std::fs::read_to_string(stem.with_extension("svg"))
        .expect("svg")
        .contains("Max error"));
    assert_no_partial(&dir);
}

#[test]
fn png_only_unless_svg_asked() {
    let dir = temp_dir("pngonly");
    let stem = dir.join("bars");
    bars(&stem, "t", "v [1]", &[("a", 1.0)], false).expect("bars");
    assert_png(&stem.with_extension("png"));
    assert!(!stem.with_extension("svg").exists());
    assert_no_partial(&dir);
}

#[test]
fn same_data_same_bytes() {
    let dir = temp_dir("determinism");
    let (t, y) = wave(3000, |t| (3.0 * t).sin() + 0.1 * t);
    let draw = |stem: &Path| {
        let p = [Panel {
            y_label: "y [m]",
            series: vec![Series {
                label: "y",
                x: &t,
                y: &y,
                dashed: false,
            }],
        }];
        panels(stem, "det", "t [s]", &p, true).expect("panels");
    };
    draw(&dir.join("a"));
    draw(&dir.join("b"));
    for ext in ["png", "svg"] {
        let a = std::fs::read(dir.join(format!("a.{ext}"))).expect("a");
        let b = std::fs::read(dir.join(format!("b.{ext}"))).expect("b");
        assert!(a == b, "{ext} output differs between identical runs");
    }
}

#[test]
fn decimation_keeps_spikes_and_bounds_size() {
    let n = 80_000;
    let (t, mut y) = wave(n, |t| (0.1 * t).sin());
    y[12_345] = 50.0;
    y[54_321] = -70.0;
    y[100] = f64::NAN;
    let pts = decimate_xy(&t, &y, MAX_LINE_POINTS);
    assert!(pts.len() <= MAX_LINE_POINTS + 2, "{} points", pts.len());
    assert!(pts.len() > MAX_LINE_POINTS / 2);
    assert!(pts.iter().any(|p| p.1 == 50.0 && p.0 == t[12_345]));
    assert!(pts.iter().any(|p| p.1 == -70.0 && p.0 == t[54_321]));
    assert!(pts.iter().all(|p| p.0.is_finite() && p.1.is_finite()));
    // In order, and the ends are kept, so the line spans the whole run.
    assert!(pts.windows(2).all(|w| w[0].0 < w[1].0));
    assert_eq!(pts.first().map(|p| p.0), Some(t[0]));
    assert_eq!(pts.last().map(|p| p.0), t.last().copied());

    // Short series are drawn as they are (minus invalid samples).
    let short = decimate_xy(&t[..10], &y[..10], MAX_LINE_POINTS);
    assert_eq!(short.len(), 10);

    let path: Vec<[f64; 3]> = (0..n).map(|k| [t[k], y[k], -y[k]]).collect();
    let kept = decimate_3d(&path, MAX_PATH_POINTS);
    assert!(kept.len() <= MAX_PATH_POINTS + 2);
    assert!(kept.iter().any(|p| p[1] == 50.0) && kept.iter().any(|p| p[2] == 70.0));
}

#[test]
fn degenerate_input_does_not_panic() {
    let dir = temp_dir("degenerate");
    let empty: [f64; 0] = [];
    let nan = [f64::NAN; 20];
    let constant = [3.0; 20];
    let zeros = [0.0; 20];
    let t: Vec<f64> = (0..20).map(f64::from).collect();
    let huge = [1e300, -1e300, f64::INFINITY, 2.0];
    let mismatched = [1.0, 2.0];
    let p = [
        Panel {
            y_label: "empty",
            series: vec![Series {
                label: "e",
                x: &empty,
                y: &empty,
                dashed: true,
            }],
        },
        Panel {
            y_label: "nan",
            series: vec![Series {
                label: "",
                x: &t,
                y: &nan,
                dashed: false,
            }],
        },
        Panel {
            y_label: "constant",
            series: vec![
                Series {
                    label: "c",
                    x: &t,
                    y: &constant,
                    dashed: false,
                },
                Series {
                    label: "zeros",
                    x: &constant,
                    y: &zeros,
                    dashed: true,
                },
            ],
        },
        Panel {
            y_label: "huge",
            series: vec![Series {
                label: "h",
                x: &mismatched,
                y: &huge,
                dashed: false,
            }],
        },
        Panel {
            y_label: "no series",
            series: vec![],
        },
    ];
    panels(&dir.join("panels"), "degenerate", "t [s]", &p, true).expect("panels");
    panels(&dir.join("none"), "none", "t [s]", &[], true).expect("no panels");

    let nan3 = [[f64::NAN; 3]; 5];
    let point = [[1.0, 1.0, 1.0]; 5];
    path_3d(&dir.join("p_empty"), "empty", &[], &[], true).expect("empty path");
    path_3d(&dir.join("p_nan"), "nan", &nan3, &point, true).expect("nan path");
    path_3d(&dir.join("p_point"), "point", &point, &point, false).expect("point path");

    distributions(&dir.join("d_empty"), "e", "v", &[], true).expect("no groups");
    distributions(
        &dir.join("d_bad"),
        "bad",
        "v",
        &[("empty", &empty), ("nan", &nan), ("const", &constant)],
        true,
    )
    .expect("bad groups");

    scatter(&dir.join("s_empty"), "e", "x", "y", &[], true).expect("no groups");
    scatter(
        &dir.join("s_bad"),
        "bad",
        "x",
        "y",
        &[
            ("e", &empty, &empty),
            ("n", &nan, &t),
            ("c", &constant, &constant),
        ],
        true,
    )
    .expect("bad groups");

    bars(&dir.join("b_empty"), "e", "v", &[], true).expect("no bars");
    bars(
        &dir.join("b_bad"),
        "bad",
        "v",
        &[("nan", f64::NAN), ("inf", f64::INFINITY), ("zero", 0.0)],
        true,
    )
    .expect("bad bars");
    bars(&dir.join("b_zero"), "zero", "v", &[("z", 0.0)], false).expect("zero bar");

    for entry in std::fs::read_dir(&dir).expect("read dir") {
        let path = entry.expect("entry").path();
        if path.extension().is_some_and(|e| e == "png") {
            assert_png(&path);
        }
    }
    assert_no_partial(&dir);
}

#[test]
fn long_runs_draw() {
    // Four panels of 80 000 samples each, like a 1600 s mission at 50 Hz.
    let dir = temp_dir("long");
    let n = 80_000;
    let (t, y) = wave(n, |t| (0.05 * t).sin() + 0.01 * (7.0 * t).sin());
    let (_, r) = wave(n, |t| (0.05 * t).sin());
    let p: Vec<Panel> = ["x [m]", "y [m]", "z [m]", "psi [rad]"]
        .into_iter()
        .map(|y_label| Panel {
            y_label,
            series: vec![
                Series {
                    label: "actual",
                    x: &t,
                    y: &y,
                    dashed: false,
                },
                Series {
                    label: "reference",
                    x: &t,
                    y: &r,
                    dashed: true,
                },
            ],
        })
        .collect();
    let stem = dir.join("long");
    panels(&stem, "Long run", "t [s]", &p, true).expect("panels");
    assert_png(&stem.with_extension("png"));
    assert_no_partial(&dir);
}

#[test]
fn failed_write_leaves_nothing() {
    let dir = temp_dir("fail");
    // A directory where the file should go makes the final rename fail.
    std::fs::create_dir_all(dir.join("taken.png").join("x")).expect("mkdir");
    let err = bars(&dir.join("taken"), "t", "v", &[("a", 1.0)], false);
    assert!(err.is_err());
    assert_no_partial(&dir);
    assert!(path_3d(Path::new("/"), "t", &[], &[], false).is_err());
}

#[test]
fn helpers() {
    assert_eq!(padded(None, 0.1), (0.0, 1.0));
    assert_eq!(padded(Some((2.0, 2.0)), 0.1), (1.8, 2.2));
    assert_eq!(padded(Some((0.0, 0.0)), 0.1), (-1.0, 1.0));
    assert_eq!(padded(Some((0.0, 10.0)), 0.1), (-1.0, 11.0));
    assert_eq!(fmt_value(0.12345), "0.1235");
    assert_eq!(fmt_value(123.456), "123.5");
    assert_eq!(fmt_value(-2.0), "-2");
    assert_eq!(fmt_value(0.05), "0.05");
    assert_eq!(fmt_value(1234.0), "1234");
    assert_eq!(fmt_value(2e-5), "2.000e-5");
    assert_eq!(fmt_value(f64::NAN), "n/a");
    assert_eq!(category_name(&["a".into(), "b".into()], 1.0), "b");
    assert_eq!(category_name(&["a".into()], 0.5), "");
    assert_eq!(category_name(&["a".into()], 3.0), "");
}

#[test]
fn strokes_break_at_sharp_turns_and_dashes_are_even() {
    // A zigzag: every turn is sharp, so every segment is its own stroke.
    let zig = [(0, 0), (10, 100), (20, 0), (30, 100)];
    let strokes = split_sharp_turns(&zig);
    assert_eq!(strokes.len(), 3);
    assert!(strokes.iter().all(|s| s.len() == 2));
    // A gentle polyline stays one stroke.
    let gentle = [(0, 0), (10, 1), (20, 3), (30, 6)];
    assert_eq!(split_sharp_turns(&gentle).len(), 1);

    // 100 px straight: dashes of 12 on / 7 off -> 6 pieces (the last one partial).
    let pieces = dash(&[(0, 0), (100, 0)], 12.0, 7.0);
    assert_eq!(pieces.len(), 6);
    assert_eq!(pieces[0], vec![(0, 0), (12, 0)]);
    assert_eq!(pieces[1], vec![(19, 0), (31, 0)]);
    // Dashes carry on across vertices.
    let bent = dash(&[(0, 0), (6, 0), (6, 50)], 12.0, 7.0);
    assert_eq!(bent[0], vec![(0, 0), (6, 0), (6, 6)]);
}

#[test]
fn dense_zigzag_stays_inside_the_plot() {
    // Min/max-decimated noise is one sharp zigzag; plotters' thick-line miters used to
    // draw spikes from it across the title. Render to memory and look for stray pixels.
    ensure_font().expect("font");
    let (t, y) = wave(80_000, |t| 3.4 + 0.05 * (7.0 * t).sin());
    let p = [Panel {
        y_label: "thrust [N]",
        series: vec![Series {
            label: "",
            x: &t,
            y: &y,
            dashed: false,
        }],
    }];
    let fig = PanelsFig {
        title: "zigzag",
        x_label: "t [s]",
        panels: &p,
    };
    let (w, h) = fig.size();
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        fig.draw(&root).expect("draw");
        root.present().expect("present");
    }
    let line = color(0);
    let stray = buf
        .chunks(3)
        .enumerate()
        .filter(|(i, px)| {
            let y = *i as u32 / w;
            (y < 55 || y > h - 40) && px[..] == [line.0, line.1, line.2]
        })
        .count();
    assert_eq!(stray, 0, "line pixels outside the plot area");
    // ...while the line itself is there.
    assert!(buf.chunks(3).any(|px| px[..] == [line.0, line.1, line.2]));
}

#[test]
#[cfg(target_os = "linux")]
fn a_full_disk_is_reported_as_its_io_error_not_a_debug_dump() {
    // /dev/full refuses every write with ENOSPC, as a full disk does (a `.png` link to it, so
    // the encoder knows the format).
    let d = std::env::temp_dir().join(format!("neuroquad-plot-full-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let full = d.join("full.png");
    std::os::unix::fs::symlink("/dev/full", &full).unwrap();
    // Noise, so the encoded image outgrows the encoder's buffer and is written while encoding
    // (as every figure is), where the error shows.
    let root = BitMapBackend::new(&full, (256, 256)).into_drawing_area();
    let mut state = 0x2545_f491_4f6c_dd1d_u64;
    for x in 0..256 {
        for y in 0..256 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let [r, g, b, ..] = state.to_le_bytes();
            root.draw_pixel((x, y), &RGBColor(r, g, b)).unwrap();
        }
    }
    let e = root.present().map_err(png_error).unwrap_err();
    let text = e.to_string();
    assert!(text.contains("No space left on device"), "{text}");
    assert!(
        !text.contains("Os {") && !text.contains("IoError("),
        "{text}"
    );
}

#[test]
fn the_path_drawn_into_memory_is_the_path_figure_at_its_size() {
    let actual: Vec<[f64; 3]> = (0..200)
        .map(|i| {
            let a = i as f64 * 0.05;
            [a.cos(), a.sin(), 1.0 + 0.01 * a]
        })
        .collect();
    let reference: Vec<[f64; 3]> = actual.iter().map(|p| [p[0], p[1], 1.0]).collect();
    let (w, h, rgb) = path_3d_rgb("t", &actual, &reference).unwrap();
    let fig = PathFig {
        title: "t",
        actual: &actual,
        reference: &reference,
    };
    assert_eq!((w, h), fig.size());
    assert_eq!(rgb.len(), (w * h * 3) as usize);
    // Drawn, not blank: the background, the axes and two coloured paths.
    let mut colours: Vec<&[u8]> = rgb.chunks(3).collect();
    colours.sort();
    colours.dedup();
    assert!(colours.len() > 20, "{} colours", colours.len());
    // The same data draws the same bytes.
    assert_eq!(path_3d_rgb("t", &actual, &reference).unwrap().2, rgb);
}
