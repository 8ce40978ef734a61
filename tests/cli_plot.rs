//! `wec plot`: the run figure and the sweep figures, as PNG (decoded) and SVG (parsed);
//! the drawn points are checked against the CSV values through the axes' own tick
//! labels, so a plot that draws the wrong numbers fails.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use common::wec;

/// What the tests read of an SVG document.
#[derive(Debug, Default)]
struct Svg {
    /// (stroke colour, points) of every polyline.
    polylines: Vec<(String, Vec<(f64, f64)>)>,
    /// (x, y, text-anchor, content) of every text.
    texts: Vec<(f64, f64, String, String)>,
    /// (fill, x, y, width, height) of every rectangle.
    rects: Vec<(String, f64, f64, f64, f64)>,
    /// (radius, fill, stroke) of every circle.
    circles: Vec<(f64, String, String)>,
}

fn attrs(e: &quick_xml::events::BytesStart<'_>) -> Vec<(String, String)> {
    e.attributes()
        .map(|a| {
            let a = a.unwrap();
            (
                String::from_utf8_lossy(a.key.as_ref()).into_owned(),
                a.unescape_value().unwrap().into_owned(),
            )
        })
        .collect()
}

fn get<'a>(a: &'a [(String, String)], k: &str) -> &'a str {
    a.iter()
        .find(|(n, _)| n == k)
        .map(|(_, v)| v.as_str())
        .unwrap_or("")
}

fn num(a: &[(String, String)], k: &str) -> f64 {
    get(a, k).parse().unwrap_or(f64::NAN)
}

/// Parses an SVG document (well-formed XML, or the test fails).
fn parse_svg(path: &Path) -> Svg {
    use quick_xml::events::Event;
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.starts_with("<svg"), "{} is not SVG", path.display());
    let mut reader = quick_xml::Reader::from_str(&text);
    let mut svg = Svg::default();
    let mut open_text: Option<(f64, f64, String, String)> = None;
    loop {
        match reader.read_event().unwrap() {
            Event::Start(e) if e.name().as_ref() == b"text" => {
                let a = attrs(&e);
                open_text = Some((
                    num(&a, "x"),
                    num(&a, "y"),
                    get(&a, "text-anchor").to_string(),
                    String::new(),
                ));
            }
            Event::Text(t) => {
                if let Some(open) = open_text.as_mut() {
                    open.3.push_str(t.decode().unwrap().trim());
                }
            }
            Event::End(e) if e.name().as_ref() == b"text" => {
                svg.texts.extend(open_text.take());
            }
            Event::Empty(e) => {
                let a = attrs(&e);
                match e.name().as_ref() {
                    b"polyline" => {
                        let points = get(&a, "points")
                            .split_whitespace()
                            .map(|p| {
                                let (x, y) = p.split_once(',').unwrap();
                                (x.parse().unwrap(), y.parse().unwrap())
                            })
                            .collect();
                        svg.polylines.push((get(&a, "stroke").to_string(), points));
                    }
                    b"rect" => svg.rects.push((
                        get(&a, "fill").to_string(),
                        num(&a, "x"),
                        num(&a, "y"),
                        num(&a, "width"),
                        num(&a, "height"),
                    )),
                    b"circle" => svg.circles.push((
                        num(&a, "r"),
                        get(&a, "fill").to_string(),
                        get(&a, "stroke").to_string(),
                    )),
                    _ => {}
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    svg
}

impl Svg {
    fn has_text(&self, s: &str) -> bool {
        self.texts.iter().any(|t| t.3 == s)
    }

    /// Polylines of at least `n` points (data; legend marks and axis ticks have two).
    fn long_polylines(&self, n: usize) -> Vec<&(String, Vec<(f64, f64)>)> {
        self.polylines.iter().filter(|p| p.1.len() >= n).collect()
    }

    /// The axis of one panel from its numeric tick labels: x ticks are centred below the
    /// plot, y ticks right-aligned left of it; (value → pixel) fitted by least squares
    /// over the labels inside `band` (a pixel rectangle x0, y0, x1, y1).
    fn axes(&self, band: (f64, f64, f64, f64)) -> (Affine, Affine) {
        let inside = |t: &&(f64, f64, String, String)| {
            t.0 >= band.0 && t.0 <= band.2 && t.1 >= band.1 && t.1 <= band.3
        };
        let ticks = |anchor: &str, pick: fn(&(f64, f64, String, String)) -> f64| {
            let pts: Vec<(f64, f64)> = self
                .texts
                .iter()
                .filter(inside)
                .filter(|t| t.2 == anchor)
                .filter_map(|t| t.3.parse::<f64>().ok().map(|v| (v, pick(t))))
                .collect();
            assert!(
                pts.len() >= 3,
                "too few {anchor} tick labels in {band:?}: {pts:?}"
            );
            Affine::fit(&pts)
        };
        (ticks("middle", |t| t.0), ticks("end", |t| t.1))
    }
}

/// pixel = a + b × value.
#[derive(Debug, Clone, Copy)]
struct Affine {
    a: f64,
    b: f64,
}

impl Affine {
    fn fit(pts: &[(f64, f64)]) -> Affine {
        let n = pts.len() as f64;
        let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
        let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
        let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
        let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
        let b = sxy / sxx;
        let fit = Affine { a: my - b * mx, b };
        for p in pts {
            assert!(
                (fit.px(p.0) - p.1).abs() <= 1.0,
                "tick labels are not on a linear axis: {pts:?}"
            );
        }
        fit
    }

    fn px(&self, v: f64) -> f64 {
        self.a + self.b * v
    }

    fn value(&self, px: f64) -> f64 {
        (px - self.a) / self.b
    }
}

/// (width, height, distinct colours, share of non-white pixels, the colours) of a PNG.
fn read_png(path: &Path) -> (u32, u32, usize, f64, BTreeSet<[u8; 3]>) {
    let file = std::fs::File::open(path).unwrap();
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb, "{}", path.display());
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
    let px: Vec<[u8; 3]> = buf[..info.buffer_size()]
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    let colours: BTreeSet<[u8; 3]> = px.iter().copied().collect();
    let inked = px.iter().filter(|p| **p != [255, 255, 255]).count() as f64 / px.len() as f64;
    (info.width, info.height, colours.len(), inked, colours)
}

/// A PNG of a figure: the size of a grid of `panels` (columns, rows), drawn (a share of
/// the pixels inked), with antialiased text and several series colours.
fn check_png(path: &Path, panels: (u32, u32), series: &[[u8; 3]]) {
    let (w, h, n, inked, colours) = read_png(path);
    assert!(
        w >= 400 * panels.0 && h >= 250 * panels.1,
        "{}: {w}×{h}",
        path.display()
    );
    assert!(
        inked > 0.02 && inked < 0.9,
        "{}: {inked} inked",
        path.display()
    );
    assert!(n > 40, "{}: only {n} colours", path.display());
    for c in series {
        assert!(colours.contains(c), "{}: no pixel of {c:?}", path.display());
    }
}

const RED: [u8; 3] = [214, 39, 40];
const BLUE: [u8; 3] = [31, 119, 180];
const GREEN: [u8; 3] = [44, 160, 44];
const ORANGE: [u8; 3] = [255, 127, 14];

fn hex(c: [u8; 3]) -> String {
    format!("#{:02X}{:02X}{:02X}", c[0], c[1], c[2])
}

/// A synthetic results.csv: the axis values given, figures from closed forms of them
/// (a period-dependent optimum in R_u), in the sweep's column layout.
fn write_results(
    dir: &Path,
    masses: &[f64],
    heights: &[f64],
    periods: &[f64],
    loads: &[f64],
    extra: Option<(&str, &[&str])>,
) -> Vec<(f64, f64, f64, f64, f64, f64, f64)> {
    std::fs::create_dir_all(dir).unwrap();
    let mut header = String::from("run,model");
    if let Some((k, _)) = extra {
        header.push_str(&format!(",{k}"));
    }
    header.push_str(
        ",buoy.mass_kg,wave.period_s,wave.height_m,pto.load_coefficient,sim_time_s,\
         mean_generated_power_w,amplitude_ratio,heave_efficiency,energy_audit.residual_j\n",
    );
    let mut text = header;
    let mut rows = Vec::new();
    let extras: Vec<&str> = extra.map(|e| e.1.to_vec()).unwrap_or_else(|| vec![""]);
    let mut run = 0;
    for e in &extras {
        for &m in masses {
            for &t in periods {
                for &h in heights {
                    for &r in loads {
                        let opt = 0.05 * t * m / 100.0;
                        let p = 400.0 * h * h * (-(r / opt).ln().powi(2)).exp() / t;
                        let ratio = (1.3 - 0.7 * r) * (1.0 + 0.05 * t);
                        let eff = p / (1000.0 * h * h / t)
                            * (1.0 + 0.01 * m / 100.0)
                            * (1.0 + h)
                            * (1.0 + 0.01 * t);
                        let mut line = format!("{run},lumped");
                        if extra.is_some() {
                            line.push_str(&format!(",{e}"));
                        }
                        line.push_str(&format!(",{m},{t},{h},{r},30,{p},{ratio},{eff},0\n"));
                        text.push_str(&line);
                        rows.push((m, t, h, r, p, ratio, eff));
                        run += 1;
                    }
                }
            }
        }
    }
    std::fs::write(dir.join("results.csv"), text).unwrap();
    std::fs::write(dir.join("summary.json"), r#"{"kind": "sweep"}"#).unwrap();
    rows
}

const STEMS: [&str; 4] = [
    "amplitude_ratio",
    "mean_generated_power",
    "efficiency",
    "efficiency_heatmap",
];

#[test]
fn a_run_folder_gives_the_run_figure_with_the_half_capture_line() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("case2");
    let (code, _, err) = wec(&[
        "run",
        "builtin:scenarios/thesis/ch3-case2.toml",
        "--no-record",
        "--set",
        "simulation.duration_s=20",
        "--set",
        "simulation.window_s=8",
        "--out",
        run.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, out, err) = wec(&["plot", run.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}{err}");
    let plots = run.join("plots");
    check_png(&plots.join("run.png"), (1, 3), &[RED, BLUE, GREEN, ORANGE]);

    let svg = parse_svg(&plots.join("run.svg"));
    // Four sampled series (wave, buoy, flywheel, energy), every sample a point.
    let csv = std::fs::read_to_string(run.join("timeseries.csv")).unwrap();
    let samples = csv.lines().count() - 1;
    let long = svg.long_polylines(samples);
    assert_eq!(
        long.len(),
        4,
        "{:?}",
        long.iter().map(|p| &p.0).collect::<Vec<_>>()
    );
    for t in [
        "wave elevation",
        "buoy displacement",
        "flywheel speed",
        "steady-state window",
    ] {
        assert!(svg.has_text(t), "no {t:?} in run.svg");
    }
    assert!(svg.texts.iter().any(|t| t.3.starts_with("½·P_c·t")));

    // The ½·P_c line: its points, mapped back through the energy panel's tick labels,
    // have the slope ½·P_c of summary.json; the energy curve ends at the last E_g.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    let half_pc_w = 0.5 * summary["available_power_w"].as_f64().unwrap();
    // The third panel, energy (below the second's tick labels, whatever the title
    // takes; the window's ledger is the fourth, below it).
    let band = (0.0, 0.7 * 950.0, 1000.0, 950.0);
    let (x, y) = svg.axes(band);
    // The dashes of the line rise; the legend's sample dashes are level.
    let dashes: Vec<(f64, f64)> = svg
        .polylines
        .iter()
        .filter(|p| p.0 == hex(ORANGE) && p.1.iter().all(|q| q.1 > band.1))
        .filter(|p| p.1.first().map(|q| q.1) != p.1.last().map(|q| q.1))
        .flat_map(|p| p.1.iter().copied())
        .collect();
    assert!(dashes.len() > 20, "{} dash points", dashes.len());
    let tol_j = 1.5 / y.b.abs();
    for &(px, py) in &dashes {
        let (t, e) = (x.value(px), y.value(py));
        assert!(
            (e - half_pc_w * t).abs() < tol_j + half_pc_w * 1.5 / x.b.abs(),
            "½·P_c line at t = {t}: {e} J, expected {}",
            half_pc_w * t
        );
    }
    let last = csv.lines().last().unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = header
        .iter()
        .position(|h| *h == "generated_energy_j")
        .unwrap();
    let e_end: f64 = last.split(',').nth(col).unwrap().parse().unwrap();
    let energy = long.iter().find(|p| p.0 == hex(GREEN)).unwrap();
    let end = energy.1.last().unwrap();
    assert!(
        (y.value(end.1) - e_end).abs() < tol_j,
        "{} vs {e_end}",
        y.value(end.1)
    );
    // The window's ledger: its steps, the excitation work with its share, as summary.json
    // has it (the bars themselves are read back in the waterfall's unit test).
    assert!(svg.has_text("where the excitation work of the steady-state window goes"));
    for step in ["excitation", "radiated", "shaft friction", "generated"] {
        assert!(svg.has_text(step), "no ledger step {step:?}");
    }
    let ex = summary["window_energy"]["excitation_work_j"]
        .as_f64()
        .unwrap();
    assert!(
        svg.has_text(&format!("{ex:.1} J, 100.0 %")),
        "no excitation note of {ex:.1} J"
    );
}

#[test]
fn a_sweep_gives_a_panel_per_mass_and_height_and_a_curve_per_period() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("grid");
    write_results(
        &dir,
        &[78.0, 278.0],
        &[0.1, 0.2],
        &[1.5, 2.0, 3.0],
        &[0.05, 0.1, 0.2, 0.4, 0.8],
        None,
    );
    let (code, out, err) = wec(&["plot", dir.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}{err}");
    let plots = dir.join("plots");
    for stem in STEMS {
        assert!(plots.join(format!("{stem}.svg")).is_file(), "{stem}.svg");
        check_png(&plots.join(format!("{stem}.png")), (2, 2), &[]);
    }
    assert!(
        !plots.join("optimum_load.svg").exists(),
        "no optima.csv, no optimum plot"
    );
    for stem in &STEMS[..3] {
        let svg = parse_svg(&plots.join(format!("{stem}.svg")));
        let curves = svg.long_polylines(5);
        assert_eq!(
            curves.len(),
            4 * 3,
            "{stem}: a curve per period in each of 4 panels"
        );
        for c in [RED, BLUE, GREEN] {
            assert_eq!(curves.iter().filter(|p| p.0 == hex(c)).count(), 4, "{stem}");
        }
        for t in ["T = 1.5 s", "T = 2 s", "T = 3 s"] {
            assert!(svg.has_text(t), "{stem}: no legend {t:?}");
        }
        for m in ["78", "278"] {
            for h in ["0.1", "0.2"] {
                let title = format!("M = {m} kg, H = {h} m");
                assert!(svg.has_text(&title), "{stem}: no panel {title:?}");
            }
        }
    }
    // The heat map: 4 panels × 5 loads × 3 periods cells, the best cell yellow and the
    // worst dark blue (the ends of the colour scale), each once.
    let svg = parse_svg(&plots.join("efficiency_heatmap.svg"));
    let cells = svg
        .rects
        .iter()
        .filter(|r| r.0 != "#FFFFFF" && r.0 != "none" && r.4 > 20.0)
        .count();
    assert_eq!(cells, 4 * 5 * 3, "heat map cells");
    // The CSV's best cell is M = 278 kg, H = 0.2 m (lower right panel), T = 3 s (top
    // row), R_u = 0.4 (fourth column); its worst M = 78 kg, H = 0.1 m (upper left),
    // T = 1.5 s (bottom row), R_u = 0.8 (last column).
    let cell = |right: bool, lower: bool, i: usize, j: usize| -> String {
        let in_panel: Vec<_> = svg
            .rects
            .iter()
            .filter(|r| r.4 > 20.0 && r.0 != "#FFFFFF" && r.0 != "none")
            .filter(|r| {
                ((r.1 + r.3 / 2.0) > 460.0) == right && ((r.2 + r.4 / 2.0) > 380.0) == lower
            })
            .collect();
        assert_eq!(in_panel.len(), 15);
        let xs: Vec<i64> = in_panel
            .iter()
            .map(|r| r.1 as i64)
            .collect::<BTreeSet<_>>()
            .into_iter()
            .collect();
        let mut ys: Vec<i64> = in_panel
            .iter()
            .map(|r| r.2 as i64)
            .collect::<BTreeSet<_>>()
            .into_iter()
            .collect();
        ys.reverse(); // bottom row first
        in_panel
            .iter()
            .find(|r| r.1 as i64 == xs[i] && r.2 as i64 == ys[j])
            .map(|r| r.0.clone())
            .unwrap()
    };
    assert_eq!(
        cell(true, true, 3, 2),
        "#FDE725",
        "the best cell is the top of the scale"
    );
    assert_eq!(
        cell(false, false, 4, 0),
        "#440154",
        "the worst cell is the bottom of the scale"
    );
    assert_eq!(svg.rects.iter().filter(|r| r.0 == "#FDE725").count(), 1);
}

#[test]
fn sweep_curves_pass_through_the_csv_values() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("one");
    let periods = [1.5, 3.0, 6.0];
    let rows = write_results(
        &dir,
        &[178.0],
        &[0.15],
        &periods,
        &[0.05, 0.1, 0.3, 0.6, 1.0],
        None,
    );
    let (code, out, err) = wec(&["plot", dir.to_str().unwrap(), "--format", "svg"]);
    assert_eq!(code, 0, "{out}{err}");
    for (stem, pick, scale) in [
        ("mean_generated_power", 4usize, 1.0),
        ("amplitude_ratio", 5, 1.0),
        ("efficiency", 6, 100.0),
    ] {
        let svg = parse_svg(&dir.join("plots").join(format!("{stem}.svg")));
        let (x, y) = svg.axes((0.0, 0.0, 1e4, 1e4));
        for (i, &t) in periods.iter().enumerate() {
            let colour = hex([RED, BLUE, GREEN][i]);
            let curve = svg.long_polylines(5);
            let curve = curve.iter().find(|p| p.0 == colour).unwrap();
            let expected: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| r.1 == t)
                .map(|r| {
                    let v = [r.0, r.1, r.2, r.3, r.4, r.5, r.6][pick] * scale;
                    (x.px(r.3), y.px(v))
                })
                .collect();
            assert_eq!(curve.1.len(), expected.len(), "{stem} T = {t}");
            for (got, want) in curve.1.iter().zip(&expected) {
                assert!(
                    (got.0 - want.0).abs() <= 1.5 && (got.1 - want.1).abs() <= 1.5,
                    "{stem} T = {t}: drawn {got:?}, the CSV gives {want:?}"
                );
            }
        }
    }
    assert!(
        !dir.join("plots").join("efficiency.png").exists(),
        "--format svg"
    );
}

#[test]
fn an_axis_not_plotted_gives_a_set_of_figures_per_value() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("tilt");
    write_results(
        &dir,
        &[178.0],
        &[0.1],
        &[2.0, 3.0],
        &[0.1, 0.2, 0.4],
        Some(("frame.tilt_deg", &["0", "10"])),
    );
    let out_dir = tmp.path().join("figures");
    let (code, out, err) = wec(&[
        "plot",
        dir.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
        "--format",
        "png",
    ]);
    assert_eq!(code, 0, "{out}{err}");
    for stem in STEMS {
        for tilt in ["0", "10"] {
            let p = out_dir.join(format!("{stem}-frame.tilt_deg={tilt}.png"));
            assert!(p.is_file(), "{}", p.display());
        }
        assert!(!out_dir.join(format!("{stem}.png")).exists());
    }
    assert!(!dir.join("plots").exists(), "--out was given");
}

#[test]
fn optima_give_the_optimum_load_against_the_period_per_mass() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("optima");
    write_results(
        &dir,
        &[78.0, 178.0],
        &[0.1, 0.2],
        &[1.5, 3.0, 6.0],
        &[0.1, 0.4],
        None,
    );
    let mut text = String::from(
        "model,buoy.mass_kg,wave.period_s,wave.height_m,grid_best_load_coefficient,\
         grid_best_power_w,best_load_coefficient,best_power_w,evaluations\n",
    );
    let mut best = Vec::new();
    for m in [78.0, 178.0] {
        for t in [1.5, 3.0, 6.0] {
            for h in [0.1, 0.2] {
                let r = 0.05 * t * m / 100.0 + h;
                text.push_str(&format!("lumped,{m},{t},{h},0.4,1.0,{r},1.1,14\n"));
                best.push((m, t, h, r));
            }
        }
    }
    std::fs::write(dir.join("optima.csv"), text).unwrap();
    let (code, out, err) = wec(&["plot", dir.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}{err}");
    let plots = dir.join("plots");
    check_png(&plots.join("optimum_load.png"), (2, 1), &[RED, BLUE]);
    let svg = parse_svg(&plots.join("optimum_load.svg"));
    let curves = svg.long_polylines(3);
    assert_eq!(curves.len(), 2 * 2, "a curve per mass in each of 2 panels");
    assert!(svg.has_text("M = 78 kg") && svg.has_text("M = 178 kg"));
    assert!(svg.has_text("H = 0.1 m") && svg.has_text("H = 0.2 m"));
    // Grid bests as rings: one per row, plus the legend's two.
    let rings = svg
        .circles
        .iter()
        .filter(|c| c.0 == 5.0 && c.1 == "none")
        .count();
    assert_eq!(rings, best.len() + 2);
    // The first panel (H = 0.1 m): the refined optima through its tick labels.
    let (x, y) = svg.axes((0.0, 0.0, 460.0, 1e4));
    for (i, m) in [78.0, 178.0].into_iter().enumerate() {
        let colour = hex([RED, BLUE][i]);
        let curve = curves
            .iter()
            .filter(|p| p.0 == colour)
            .min_by(|a, b| a.1[0].0.total_cmp(&b.1[0].0))
            .unwrap();
        let want: Vec<(f64, f64)> = best
            .iter()
            .filter(|b| b.0 == m && b.2 == 0.1)
            .map(|b| (x.px(b.1), y.px(b.3)))
            .collect();
        for (got, want) in curve.1.iter().zip(&want) {
            assert!(
                (got.0 - want.0).abs() <= 1.5 && (got.1 - want.1).abs() <= 1.5,
                "M = {m}: drawn {got:?}, optima.csv gives {want:?}"
            );
        }
    }
}

#[test]
fn bad_folders_and_missing_columns_are_bad_input_that_name_them() {
    let tmp = tempfile::tempdir().unwrap();
    let empty = tmp.path().join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let (code, _, err) = wec(&["plot", empty.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("empty") && err.contains("results.csv") && err.contains("summary.json"),
        "{err}"
    );

    let (code, _, err) = wec(&["plot", tmp.path().join("nowhere").to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("nowhere: no such folder"), "{err}");

    // A sweep without the efficiency column: exit 2 naming file and column, and the
    // figures already there are left as they were.
    let dir = tmp.path().join("sweep");
    write_results(&dir, &[78.0], &[0.1], &[2.0], &[0.1, 0.2], None);
    let csv = std::fs::read_to_string(dir.join("results.csv")).unwrap();
    std::fs::write(
        dir.join("results.csv"),
        csv.replace("heave_efficiency", "other_figure"),
    )
    .unwrap();
    let plots = dir.join("plots");
    std::fs::create_dir_all(&plots).unwrap();
    std::fs::write(plots.join("amplitude_ratio.svg"), "earlier").unwrap();
    let (code, _, err) = wec(&["plot", dir.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("results.csv") && err.contains("`heave_efficiency`"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(plots.join("amplitude_ratio.svg")).unwrap(),
        "earlier"
    );
    assert_eq!(std::fs::read_dir(&plots).unwrap().count(), 1);

    // Without the period axis.
    std::fs::write(
        dir.join("results.csv"),
        csv.replace("wave.period_s", "wave.x"),
    )
    .unwrap();
    let (code, _, err) = wec(&["plot", dir.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("results.csv: no column `wave.period_s`"),
        "{err}"
    );

    // A value that is not a number: file, line and column.
    let mut lines: Vec<String> = csv.lines().map(str::to_string).collect();
    lines[2] = lines[2].replacen(",0.2,", ",fast,", 1);
    std::fs::write(dir.join("results.csv"), lines.join("\n")).unwrap();
    let (code, _, err) = wec(&["plot", dir.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("results.csv: line 3: column `pto.load_coefficient`"),
        "{err}"
    );

    // A run folder whose timeseries.csv lacks a column the figure draws.
    let run = tmp.path().join("run");
    std::fs::create_dir_all(&run).unwrap();
    std::fs::write(run.join("summary.json"), r#"{"available_power_w": 10.0}"#).unwrap();
    std::fs::write(
        run.join("timeseries.csv"),
        "time_s,wave_elevation_m\n0,0\n0.1,0.01\n",
    )
    .unwrap();
    let (code, _, err) = wec(&["plot", run.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("timeseries.csv") && err.contains("flywheel_speed_rad_s"),
        "{err}"
    );
}

#[test]
fn plots_are_the_same_bytes_every_time() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("again");
    write_results(
        &dir,
        &[78.0, 178.0],
        &[0.1],
        &[1.5, 2.0],
        &[0.1, 0.2, 0.3],
        None,
    );
    let a = tmp.path().join("a");
    let b = tmp.path().join("b");
    for out in [&a, &b] {
        let (code, _, err) = wec(&[
            "plot",
            dir.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{err}");
    }
    for stem in STEMS {
        for ext in ["png", "svg"] {
            let name = format!("{stem}.{ext}");
            assert_eq!(
                std::fs::read(a.join(&name)).unwrap(),
                std::fs::read(b.join(&name)).unwrap(),
                "{name}"
            );
        }
    }
}

/// The axes of a reduced backlash × tilt sweep of both models (two backlashes, three
/// tilts, two wave cases, two replicates; 12 s runs): the maps `wec plot` draws of it.
const BACKLASH_TILT_AXES: &str = r#"
[axes]
"pto.backlash_m" = [0.0, 0.001]
"frame.tilt_deg" = [0.0, 5.0, 10.0]

[pairs]
"wave.height_m" = [0.084, 0.17]
"wave.frequency_rad_s" = [3.142, 2.618]

[replicates]
"buoy.initial_position_m" = [0.0, 1e-6]
"#;

/// results.csv as rows of cells by column name.
fn csv_rows(path: &Path) -> Vec<BTreeMap<String, String>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    lines
        .map(|l| {
            header
                .iter()
                .cloned()
                .zip(l.split(',').map(String::from))
                .collect()
        })
        .collect()
}

/// A cell of the maps: (wave height, backlash, tilt) as results.csv writes them.
type CellKey = (String, String, String);

/// A cell's replicates: 100 (E_mb − E_l)/E_l and the impact loss of each.
#[derive(Default)]
struct Replicates {
    relative: Vec<f64>,
    impact: Vec<f64>,
}

/// A cell read back from a map's SVG: (column, row from the bottom), its value through
/// the colour bar, its text.
#[derive(Debug)]
struct MapCell {
    at: (usize, usize),
    value: f64,
    text: String,
}

/// The expected cells of the maps from results.csv, computed here: per (case, backlash,
/// tilt) the mean and the spread (max − min) over the replicates of 100 (E_mb − E_l)/E_l,
/// each multibody row paired with the lumped row of the same axis values, and the mean
/// multibody figure `impact` over the replicates.
fn expected_cells(
    rows: &[BTreeMap<String, String>],
    impact: &str,
) -> BTreeMap<CellKey, (f64, f64, f64)> {
    let axes = ["wave.height_m", "pto.backlash_m", "frame.tilt_deg"];
    let rep = "replicate:buoy.initial_position_m";
    let energy = |r: &BTreeMap<String, String>| -> f64 { r["generated_energy_j"].parse().unwrap() };
    let mut per: BTreeMap<CellKey, Replicates> = BTreeMap::new();
    for m in rows.iter().filter(|r| r["model"] == "multibody") {
        let lumped: Vec<_> = rows
            .iter()
            .filter(|l| l["model"] == "lumped")
            .filter(|l| {
                axes.iter()
                    .chain([&rep, &"wave.frequency_rad_s"])
                    .all(|k| l[*k] == m[*k])
            })
            .collect();
        assert_eq!(lumped.len(), 1, "{m:?}");
        let key = (m[axes[0]].clone(), m[axes[1]].clone(), m[axes[2]].clone());
        let e = per.entry(key).or_default();
        e.relative
            .push(100.0 * (energy(m) - energy(lumped[0])) / energy(lumped[0]));
        e.impact.push(m[impact].parse().unwrap());
    }
    per.into_iter()
        .map(
            |(
                k,
                Replicates {
                    relative: d,
                    impact: i,
                },
            )| {
                let mean = d.iter().sum::<f64>() / d.len() as f64;
                let spread = d.iter().copied().fold(f64::MIN, f64::max)
                    - d.iter().copied().fold(f64::MAX, f64::min);
                (k, (mean, spread, i.iter().sum::<f64>() / i.len() as f64))
            },
        )
        .collect()
}

/// The cells of a map read back from its SVG: per panel (left to right, `panels` of 460
/// px) the cells by (column, row from the bottom), each with its value read through the
/// figure's colour bar (the bar's step of the nearest colour, placed by the bar's tick
/// labels) and the text written in it.
fn map_cells(svg: &Svg, panels: usize) -> (Vec<Vec<MapCell>>, f64) {
    let bar_x = panels as f64 * 460.0;
    let steps: Vec<&(String, f64, f64, f64, f64)> = svg
        .rects
        .iter()
        .filter(|r| r.1 >= bar_x && r.0.starts_with('#') && r.0 != "#FFFFFF")
        .collect();
    assert_eq!(steps.len(), 64, "the colour bar's steps");
    let ticks: Vec<(f64, f64)> = svg
        .texts
        .iter()
        .filter(|t| t.0 >= bar_x && t.2 == "end")
        .filter_map(|t| t.3.parse::<f64>().ok().map(|v| (v, t.1)))
        .collect();
    assert!(ticks.len() >= 3, "colour bar labels {ticks:?}");
    let bar = Affine::fit(&ticks);
    let rgb = |fill: &str| -> [i32; 3] {
        let h = |i: usize| i32::from_str_radix(&fill[i..i + 2], 16).unwrap();
        [h(1), h(3), h(5)]
    };
    let value_of = |fill: &str| -> f64 {
        let c = rgb(fill);
        let d = |s: &str| (0..3).map(|k| (rgb(s)[k] - c[k]).pow(2)).sum::<i32>();
        let step = steps.iter().min_by_key(|r| d(&r.0)).unwrap();
        bar.value(step.2 + step.4 / 2.0)
    };
    let step_value = (bar.value(steps[0].2) - bar.value(steps[0].2 + steps[0].4)).abs();
    let cells = (0..panels)
        .map(|p| {
            let (x0, x1) = (p as f64 * 460.0, (p + 1) as f64 * 460.0);
            let cells: Vec<_> = svg
                .rects
                .iter()
                .filter(|r| r.4 > 20.0 && r.0.starts_with('#') && r.0 != "#FFFFFF")
                .filter(|r| r.1 + r.3 / 2.0 >= x0 && r.1 + r.3 / 2.0 < x1)
                .collect();
            let xs: Vec<i64> = cells
                .iter()
                .map(|r| r.1 as i64)
                .collect::<BTreeSet<_>>()
                .into_iter()
                .collect();
            let ys: Vec<i64> = cells
                .iter()
                .map(|r| r.2 as i64)
                .collect::<BTreeSet<_>>()
                .into_iter()
                .rev()
                .collect();
            cells
                .iter()
                .map(|r| {
                    let i = xs.iter().position(|&x| x == r.1 as i64).unwrap();
                    let j = ys.iter().position(|&y| y == r.2 as i64).unwrap();
                    let text: Vec<&str> = svg
                        .texts
                        .iter()
                        .filter(|t| t.0 > r.1 && t.0 < r.1 + r.3 && t.1 > r.2 && t.1 < r.2 + r.4)
                        .map(|t| t.3.as_str())
                        .collect();
                    MapCell {
                        at: (i, j),
                        value: value_of(&r.0),
                        text: text.join("\n"),
                    }
                })
                .collect()
        })
        .collect();
    (cells, step_value)
}

/// Whether every drawn cell is its expected value (`pick` of the expected triple): its
/// colour within one step of the colour bar, its first line of text to its printed
/// digits. `Err` names the first cell that is not.
fn check_map(
    cells: &[Vec<MapCell>],
    step: f64,
    expected: &BTreeMap<CellKey, (f64, f64, f64)>,
    pick: fn(&(f64, f64, f64)) -> f64,
) -> Result<(), String> {
    let cases = ["0.084", "0.17"];
    let backlash = ["0", "0.001"];
    let tilts = ["0", "5", "10"];
    for ((h, b, t), v) in expected {
        let want = pick(v);
        let p = cases.iter().position(|c| c == h).unwrap();
        let i = backlash.iter().position(|c| c == b).unwrap();
        let j = tilts.iter().position(|c| c == t).unwrap();
        let Some(MapCell {
            value: got, text, ..
        }) = cells[p].iter().find(|c| c.at == (i, j))
        else {
            return Err(format!("H = {h}, backlash {b}, tilt {t}: no cell"));
        };
        if (got - want).abs() > step {
            return Err(format!(
                "H = {h}, backlash {b}, tilt {t}: the colour reads {got}, results.csv gives {want}"
            ));
        }
        let written: f64 = text
            .lines()
            .next()
            .unwrap_or("")
            .trim_end_matches('%')
            .parse()
            .map_err(|_| format!("H = {h}, backlash {b}, tilt {t}: text {text:?}"))?;
        if (written - want).abs() > 0.006 * want.abs().max(1.0) {
            return Err(format!(
                "H = {h}, backlash {b}, tilt {t}: the text is {written}, results.csv gives {want}"
            ));
        }
    }
    Ok(())
}

#[test]
fn a_backlash_tilt_sweep_gives_difference_maps_that_read_back_to_results_csv() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("backlash-tilt.toml");
    let text = format!("{}{BACKLASH_TILT_AXES}", common::SHORT_SWEEP_OF_BOTH_MODELS);
    std::fs::write(&file, text).unwrap();
    let dir = tmp.path().join("out");
    let (code, out, err) = common::wec_env(
        &[
            "sweep",
            file.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
        ],
        &[("WEC_CACHE_DIR", tmp.path().join("cache").to_str().unwrap())],
    );
    assert_eq!(code, 0, "{out}{err}");
    let (code, out, err) = wec(&["plot", dir.to_str().unwrap()]);
    assert_eq!(code, 0, "{out}{err}");
    let plots = dir.join("plots");
    for stem in [
        "difference_map",
        "difference_spread_map",
        "impact_loss_map",
        "lumped_tilt",
    ] {
        for ext in ["svg", "png"] {
            let p = plots.join(format!("{stem}.{ext}"));
            assert!(out.contains(&p.display().to_string()), "{out}");
        }
    }
    // No load axis: none of the study's figures.
    assert!(!plots.join("efficiency_heatmap.svg").exists());
    check_png(&plots.join("difference_map.png"), (2, 1), &[]);

    let rows = csv_rows(&dir.join("results.csv"));
    assert_eq!(rows.len(), 2 * 2 * 3 * 2 * 2);
    // The impact loss the map draws (one name in the plot code; its column here).
    let impact = "multibody.impact_loss_j";
    let expected = expected_cells(&rows, impact);
    assert_eq!(expected.len(), 2 * 2 * 3);
    for (stem, pick) in [
        (
            "difference_map",
            (|v: &(f64, f64, f64)| v.0) as fn(&(f64, f64, f64)) -> f64,
        ),
        ("difference_spread_map", |v| v.1),
        ("impact_loss_map", |v| v.2),
    ] {
        let svg = parse_svg(&plots.join(format!("{stem}.svg")));
        let (cells, step) = map_cells(&svg, 2);
        assert_eq!(
            cells.iter().map(Vec::len).collect::<Vec<_>>(),
            [6, 6],
            "{stem}"
        );
        check_map(&cells, step, &expected, pick).unwrap_or_else(|e| panic!("{stem}: {e}"));
        if stem == "difference_map" {
            // A wrong cell is caught: a fifth of the scale off, and a written value off.
            let mut wrong = expected.clone();
            let first = wrong.values_mut().next().unwrap();
            first.0 += 12.8 * step;
            let e = check_map(&cells, step, &wrong, pick).unwrap_err();
            assert!(e.contains("the colour reads"), "{e}");
            assert!(svg.has_text("H = 0.084 m, ω = 3.142 rad/s"));
            assert!(
                cells[0].iter().all(|c| c.text.contains("Δ ")),
                "{:?}",
                cells[0]
            );
        }
    }

    // The lumped baseline against tilt: a curve per case through the mean of its rows.
    let svg = parse_svg(&plots.join("lumped_tilt.svg"));
    let (x, y) = svg.axes((0.0, 0.0, 560.0, 1e4));
    for (k, h) in ["0.084", "0.17"].into_iter().enumerate() {
        let colour = hex([RED, BLUE][k]);
        let curve = svg
            .polylines
            .iter()
            .find(|p| p.0 == colour && p.1.len() == 3 && p.1[0].0 < 560.0)
            .unwrap_or_else(|| panic!("no curve for H = {h}"));
        for (n, t) in ["0", "5", "10"].into_iter().enumerate() {
            let e: Vec<f64> = rows
                .iter()
                .filter(|r| r["model"] == "lumped" && r["wave.height_m"] == h)
                .filter(|r| r["frame.tilt_deg"] == t)
                .map(|r| r["generated_energy_j"].parse::<f64>().unwrap())
                .collect();
            let want = e.iter().sum::<f64>() / e.len() as f64;
            let (px, py) = curve.1[n];
            assert!((x.value(px) - t.parse::<f64>().unwrap()).abs() < 1.5 / x.b.abs());
            assert!(
                (y.value(py) - want).abs() < 1.5 / y.b.abs(),
                "H = {h}, tilt {t}: drawn {}, results.csv {want}",
                y.value(py)
            );
        }
    }
}
