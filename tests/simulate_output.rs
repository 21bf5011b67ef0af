//! The CSV and PNG writers of the simulate module, on synthetic trajectories.

use tsfmu::cosim as simulate;

use simulate::csv::{to_csv, write_csv};
use simulate::plot::{self, Run};
use simulate::{Signal, Source, Trajectory};
use std::path::PathBuf;

fn sig(source: Source, name: &str, values: Vec<f64>) -> Signal {
    Signal {
        source,
        name: name.into(),
        values,
    }
}

/// Shaped like the paper's Fig. 1: x(0) = [1, 0.5], x_hat(0) = 0, the estimate of the measured
/// x2 reaches it within ~0.05 s, everything decays to 0.
fn paper_like(n: usize, h: f64) -> Trajectory {
    let t: Vec<f64> = (0..n).map(|k| k as f64 * h).collect();
    let x1: Vec<f64> = t
        .iter()
        .map(|t| (-0.8 * t).exp() * (1.0 + 0.6 * (1.3 * t).sin()))
        .collect();
    let x2: Vec<f64> = t
        .iter()
        .map(|t| (-1.1 * t).exp() * (0.5 * (2.0 * t).cos() - 0.7 * (2.0 * t).sin()))
        .collect();
    let reach = |t: f64| 1.0 - (-t / 0.012).exp();
    let xh1: Vec<f64> = t
        .iter()
        .zip(&x1)
        .map(|(t, x)| x * (1.0 - (-t / 0.6).exp()))
        .collect();
    let xh2: Vec<f64> = t.iter().zip(&x2).map(|(t, x)| x * reach(*t)).collect();
    let u: Vec<f64> = x1
        .iter()
        .zip(&x2)
        .map(|(a, b)| -3.2 * a - 9.2 * b)
        .collect();
    Trajectory {
        signals: vec![
            sig(Source::Plant, "y[1]", x2.clone()),
            sig(Source::Plant, "x[2]", x2),
            sig(Source::Plant, "x[1]", x1),
            sig(Source::Controller, "u[1]", u),
            sig(Source::Controller, "e_y[1]", vec![0.0; n]),
            sig(Source::Controller, "x_hat[1]", xh1),
            sig(Source::Controller, "x_hat[2]", xh2),
        ],
        t,
    }
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tsfmu-simulate-output-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

#[test]
fn csv_of_the_paper_example_has_the_agreed_header_and_round_trips() {
    let mut traj = paper_like(4, 0.1);
    // Values whose shortest decimal form is long or special.
    let x1 = &mut traj
        .signals
        .iter_mut()
        .find(|s| s.name == "x[1]")
        .unwrap()
        .values;
    x1.copy_from_slice(&[0.1 + 0.2, 1.0 / 3.0, -0.0, 5e-324]);
    let text = to_csv(&traj).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next().unwrap(), "t,x1,x2,xh1,xh2,u");
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 4);
    let col = |s: Source, n: &str| traj.get(s, n).unwrap().to_vec();
    let expect = [
        traj.t.clone(),
        col(Source::Plant, "x[1]"),
        col(Source::Plant, "x[2]"),
        col(Source::Controller, "x_hat[1]"),
        col(Source::Controller, "x_hat[2]"),
        col(Source::Controller, "u[1]"),
    ];
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(row.len(), 6);
        for (c, v) in row.iter().enumerate() {
            assert_eq!(v.to_bits(), expect[c][k].to_bits(), "row {k} column {c}");
        }
    }
}

#[test]
fn csv_of_a_bigger_model_numbers_columns_by_index() {
    let n = 2;
    let mut signals = Vec::new();
    // Out of order on purpose, and past 9 so that a text sort would put x10 before x2.
    for i in [11, 3, 1, 10, 2, 4, 5, 6, 7, 8, 9] {
        signals.push(sig(Source::Plant, &format!("x[{i}]"), vec![i as f64; n]));
        signals.push(sig(
            Source::Controller,
            &format!("x_hat[{i}]"),
            vec![-(i as f64); n],
        ));
    }
    signals.push(sig(Source::Controller, "u[2]", vec![0.5; n]));
    signals.push(sig(Source::Controller, "u[1]", vec![0.25; n]));
    let traj = Trajectory {
        t: vec![0.0, 1e-3],
        signals,
    };
    let text = to_csv(&traj).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let mut expect = vec!["t".to_string()];
    expect.extend((1..=11).map(|i| format!("x{i}")));
    expect.extend((1..=11).map(|i| format!("xh{i}")));
    expect.extend(["u1".to_string(), "u2".to_string()]);
    assert_eq!(header, expect);
    let row1: Vec<f64> = text
        .lines()
        .nth(2)
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert_eq!(row1[0], 1e-3);
    assert_eq!(row1[10], 10.0);
    assert_eq!(row1[11 + 10], -10.0);
    assert_eq!(&row1[23..], &[0.25, 0.5]);
}

#[test]
fn csv_file_is_written_whole_or_not_at_all() {
    let traj = paper_like(50, 0.01);
    let p = tmp("run.csv");
    write_csv(&p, &traj).unwrap();
    assert_eq!(std::fs::read_to_string(&p).unwrap(), to_csv(&traj).unwrap());
    let bad = PathBuf::from("/nonexistent-dir-tsfmu/run.csv");
    let e = format!("{:#}", write_csv(&bad, &traj).unwrap_err());
    assert!(e.contains("/nonexistent-dir-tsfmu/run.csv"), "{e}");
    // Without plant states there is nothing meaningful to write.
    let empty = Trajectory {
        t: vec![0.0],
        signals: vec![sig(Source::Controller, "u[1]", vec![1.0])],
    };
    assert!(to_csv(&empty).unwrap_err().to_string().contains("x[i]"));
}

struct Image {
    w: u32,
    h: u32,
    rgb: Vec<u8>,
}

fn decode(bytes: &[u8]) -> Image {
    let dec = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    Image {
        w: info.width,
        h: info.height,
        rgb: buf,
    }
}

impl Image {
    /// Pixels in the box within `tol` (per channel) of `c`.
    fn count(&self, (x0, x1): (u32, u32), (y0, y1): (u32, u32), c: [u8; 3], tol: u8) -> usize {
        let mut n = 0;
        for y in y0..y1 {
            for x in x0..x1 {
                let i = ((y * self.w + x) * 3) as usize;
                if (0..3).all(|k| self.rgb[i + k].abs_diff(c[k]) <= tol) {
                    n += 1;
                }
            }
        }
        n
    }
}

const WHITE: [u8; 3] = [255, 255, 255];
const X1_BLUE: [u8; 3] = [31, 90, 200];
const X2_RED: [u8; 3] = [210, 50, 40];

fn keep(name: &str, bytes: &[u8]) {
    // Set TSFMU_PLOT_DIR to look at the figures the tests draw.
    if let Ok(d) = std::env::var("TSFMU_PLOT_DIR") {
        std::fs::write(PathBuf::from(d).join(name), bytes).unwrap();
    }
}

/// The PNG of `runs` (label, trajectory) under `title`, kept as `name`, decoded; it has the
/// documented size for that many runs.
fn drawn(name: &str, title: &str, runs: &[(&str, &Trajectory)]) -> Image {
    let runs: Vec<Run> = runs
        .iter()
        .map(|&(label, traj)| Run { label, traj })
        .collect();
    let bytes = plot::render_png(title, &runs).unwrap();
    keep(name, &bytes);
    let img = decode(&bytes);
    assert_eq!((img.w, img.h), plot::size(runs.len()), "{name}");
    img
}

#[test]
fn png_of_one_run_decodes_to_the_expected_size_and_shows_both_panels() {
    let traj = paper_like(10_001, 1e-3);
    let title = "Closed loop of the paper's example";
    let img = drawn("one_run.png", title, &[("", &traj)]);
    let all = (img.w * img.h) as usize;
    let white = img.count((0, img.w), (0, img.h), WHITE, 0);
    assert!(
        white < all * 97 / 100 && white > all / 2,
        "{white} of {all} pixels white"
    );
    // Both states' colours appear in both the full (left 3/5) and the zoomed (right) panel.
    let split = img.w * 3 / 5;
    let body = (plot::TITLE_HEIGHT, img.h);
    for (panel, xs) in [("full", (0, split)), ("zoom", (split, img.w))] {
        for (name, c) in [("x1", X1_BLUE), ("x2", X2_RED)] {
            let n = img.count(xs, body, c, 12);
            assert!(n > 300, "{panel} panel: {n} pixels of {name}'s colour");
        }
    }
    // The title band has text (dark pixels) in it.
    assert!(img.count((0, img.w), (0, plot::TITLE_HEIGHT), [0, 0, 0], 60) > 100);
}

#[test]
fn png_of_two_runs_has_two_drawn_rows() {
    let a = paper_like(10_001, 1e-3);
    let mut b = paper_like(10_001, 1e-3);
    for s in &mut b.signals {
        s.values.iter_mut().for_each(|v| *v *= 0.5);
    }
    let runs = [("published gains (63)-(64)", &a), ("designed gains", &b)];
    let img = drawn("two_runs.png", "Published vs designed gains", &runs);
    let t = plot::TITLE_HEIGHT;
    for row in 0..2 {
        let ys = (t + row * plot::ROW_HEIGHT, t + (row + 1) * plot::ROW_HEIGHT);
        assert!(img.count((0, img.w), ys, X1_BLUE, 12) > 500, "row {row}");
        assert!(img.count((0, img.w), ys, X2_RED, 12) > 500, "row {row}");
    }

    let p = tmp("fig.png");
    plot::write_comparison_png(
        &p,
        "x",
        Run {
            label: "a",
            traj: &a,
        },
        Run {
            label: "b",
            traj: &b,
        },
    )
    .unwrap();
    assert_eq!(decode(&std::fs::read(&p).unwrap()).h, plot::size(2).1);
}

#[test]
fn png_errors_name_the_problem() {
    let no_x = Trajectory {
        t: vec![0.0, 1.0],
        signals: vec![sig(Source::Controller, "u[1]", vec![1.0, 2.0])],
    };
    let e = plot::render_png(
        "t",
        &[Run {
            label: "r",
            traj: &no_x,
        }],
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("x[i]"), "{e}");
    let one_row = paper_like(1, 1e-3);
    assert!(plot::render_png(
        "t",
        &[Run {
            label: "r",
            traj: &one_row
        }]
    )
    .is_err());
    let bad = PathBuf::from("/nonexistent-dir-tsfmu/fig.png");
    let e = format!(
        "{:#}",
        plot::write_png(&bad, "t", &paper_like(100, 1e-3)).unwrap_err()
    );
    assert!(e.contains("/nonexistent-dir-tsfmu/fig.png"), "{e}");
}
