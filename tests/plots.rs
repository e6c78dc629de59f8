//! Pictures: every SVG parses as XML and holds the expected series, legend labels and axis
//! labels with units; the Fig. 6 curve read back from the SVG's pixels crosses `e_R = 0`
//! where the simulation does; the design map's contours lie on `e_R = 0` and on the margin
//! limit and are the same whatever the thread count; the HTML report is self-contained;
//! progress reporting leaves every result byte-identical.

mod common;
use common::cli::root;
use common::tempdir::TempDir;

use std::process::Command;
use vmitune::design::validate::{validate_design, validate_design_with_progress};
use vmitune::design::{DesignOverrides, DesignProblem, RecommendReport, ValidationSettings};
use vmitune::plot::{self, Figure, MapAxis, MapCapture, MapInputs, MapSpec};
use vmitune::problem::{GraspOverrides, ProblemFile, ScenarioOverrides};
use vmitune::progress::Counter;
use vmitune::sweep::{SweepParam, SweepSpec, sweep, sweep_with_progress};
use vmitune::{Grasp, Impedance, Scenario, SimulationSettings, simulate};

const BIN: &str = env!("CARGO_BIN_EXE_vmitune");

fn doc(svg: &str) -> roxmltree::Document<'_> {
    roxmltree::Document::parse(svg).unwrap_or_else(|e| panic!("SVG is not XML: {e}"))
}

/// Every `<text>`, trimmed.
fn texts(d: &roxmltree::Document) -> Vec<String> {
    d.descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| n.text().unwrap_or("").trim().to_string())
        .collect()
}

fn has_text(d: &roxmltree::Document, wanted: &str) -> bool {
    texts(d).iter().any(|t| t == wanted)
}

fn assert_texts(svg: &str, wanted: &[&str]) {
    let d = doc(svg);
    let all = texts(&d);
    for w in wanted {
        assert!(has_text(&d, w), "no <text> {w:?} among {all:?}");
    }
}

/// The `points` of every `<polyline>` with this stroke, parsed.
fn polylines(svg: &str, stroke: &str) -> Vec<Vec<(f64, f64)>> {
    doc(svg)
        .descendants()
        .filter(|n| n.has_tag_name("polyline"))
        .filter(|n| {
            n.attribute("stroke")
                .is_some_and(|s| s.eq_ignore_ascii_case(stroke))
        })
        .map(|n| {
            n.attribute("points")
                .unwrap_or("")
                .split_whitespace()
                .map(|p| {
                    let (x, y) = p.split_once(',').expect("x,y");
                    (x.parse().unwrap(), y.parse().unwrap())
                })
                .collect()
        })
        .collect()
}

/// Polylines of a data series: more than the two points of a legend sample.
fn data_lines(svg: &str, stroke: &str) -> Vec<Vec<(f64, f64)>> {
    polylines(svg, stroke)
        .into_iter()
        .filter(|l| l.len() > 2)
        .collect()
}

fn fig5_settings() -> SimulationSettings {
    SimulationSettings::default()
}

fn check_svg_root(fig: &Figure) {
    let d = doc(&fig.svg);
    let r = d.root_element();
    assert!(r.has_tag_name("svg"));
    assert_eq!(r.tag_name().namespace(), Some("http://www.w3.org/2000/svg"));
}

#[test]
fn trace_shows_every_contact_with_units() {
    let s = Scenario::paper_fig5();
    let sim = simulate(&s, &fig5_settings()).unwrap();
    assert!(
        sim.contacts.len() >= 2,
        "the Fig. 5 case has repeated contacts"
    );
    let fig = plot::trace(&sim, None).unwrap();
    check_svg_root(&fig);
    assert_texts(
        &fig.svg,
        &[
            "hand x_h",
            "target x_t",
            "hand v_h",
            "target v_t",
            "contact force F",
            "time t [s]",
            "position [m]",
            "velocity [m/s]",
            "force F [N]",
        ],
    );
    assert_eq!(fig.panels.len(), 3);
    // One data polyline per series per panel: hand twice (blue), target twice (red), force.
    assert_eq!(data_lines(&fig.svg, plot::PALETTE[0]).len(), 2);
    assert_eq!(data_lines(&fig.svg, plot::PALETTE[1]).len(), 2);
    assert_eq!(data_lines(&fig.svg, plot::PALETTE[3]).len(), 1);
    let force = &fig.panels[2].series[0];
    let w = fig.panels[2].x.hi;
    for c in &sim.contacts {
        let end = c.end.unwrap();
        assert!(
            end <= w,
            "contact ending at {end} s is outside the window {w} s"
        );
        // The plotted force inside the contact reaches its peak (decimation keeps maxima).
        let plotted = force
            .points()
            .filter(|p| p.0 >= c.start && p.0 <= end)
            .map(|p| p.1)
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(
            plotted >= 0.97 * c.peak_force && plotted <= c.peak_force * (1.0 + 1e-9),
            "contact at {} s: plotted peak {plotted} N, simulated {} N",
            c.start,
            c.peak_force
        );
    }
    // A window, and a bad one.
    let zoom = plot::trace(&sim, Some(0.06)).unwrap();
    assert!((zoom.panels[0].x.hi - 0.06).abs() < 1e-12);
    assert!(plot::trace(&sim, Some(-1.0)).is_err());
}

#[test]
fn fig5_has_one_velocity_series_per_magnification() {
    let s = Scenario::paper_fig5();
    let values = plot::DEFAULT_FIG5_VALUES;
    let fig = plot::fig5(&s, &fig5_settings(), &values, None).unwrap();
    check_svg_root(&fig);
    assert_texts(&fig.svg, &["time t [s]", "target velocity v_t [m/s]"]);
    let d = doc(&fig.svg);
    let all = texts(&d);
    for a in ["0.5", "1", "3", "5", "10"] {
        let prefix = format!("A = {a} (e_R = ");
        assert!(
            all.iter().any(|t| t.starts_with(&prefix)),
            "no legend {prefix:?} in {all:?}"
        );
    }
    let series = &fig.panels[0].series;
    assert_eq!(series.len(), values.len());
    for (i, s) in series.iter().enumerate() {
        assert_eq!(
            data_lines(&fig.svg, plot::PALETTE[i]).len(),
            1,
            "{}",
            s.label
        );
        // Every run starts at v0 = 0.1 m/s.
        let first = s.segments[0][0];
        assert!(first.0 == 0.0 && (first.1 - 0.1).abs() < 1e-12);
    }
    // docs/physics.md section 7: high A bounces (target ends moving back), low A keeps pushing.
    let last = |k: usize| series[k].segments[0].last().unwrap().1;
    assert!(last(4) < -0.01, "A = 10 bounces");
    assert!(last(0).abs() < 0.01 && last(2).abs() < 0.01);
    assert!(plot::fig5(&s, &fig5_settings(), &[], None).is_err());
    assert!(plot::fig5(&s, &fig5_settings(), &[1.0, -2.0], None).is_err());
}

/// The first zero crossing (rising) of a polyline in data coordinates, interpolated.
fn rising_zero(points: &[(f64, f64)]) -> Option<f64> {
    points.windows(2).find_map(|w| {
        let ((x0, y0), (x1, y1)) = (w[0], w[1]);
        (y0 < 0.0 && y1 >= 0.0).then(|| x0 + (x1 - x0) * (-y0) / (y1 - y0))
    })
}

#[test]
fn fig6_zero_crossing_read_from_the_svg_matches_the_simulation() {
    let s = Scenario::paper_fig5();
    let settings = fig5_settings();
    let (from, to, steps) = (plot::FIG6_FROM, plot::FIG6_TO, plot::FIG6_STEPS);
    let fig = plot::fig6(&s, &settings, from, to, steps).unwrap();
    check_svg_root(&fig);
    assert_texts(
        &fig.svg,
        &[
            "m_i scaled",
            "d_i scaled",
            "k_i scaled",
            "all three scaled",
            "e_R = 0 (impedance matching)",
            "magnification A [–]",
            "restitution of impedance e_R [–]",
        ],
    );
    let panel = &fig.panels[0];
    assert_eq!(panel.series.len(), 4);
    for (i, series) in panel.series.iter().enumerate() {
        assert!(
            !data_lines(&fig.svg, &series.color).is_empty(),
            "{} is drawn",
            series.label
        );
        assert_eq!(series.color, plot::PALETTE[i]);
    }
    // The m_i curve: only the pixels of the SVG, mapped back through the axes. It may have
    // a sticky stretch at small A (e_R ≈ 0+): take the crossing after the minimum.
    let lines = data_lines(&fig.svg, plot::PALETTE[0]);
    let data: Vec<(f64, f64)> = lines
        .iter()
        .flatten()
        .map(|p| panel.from_pixel(*p))
        .collect();
    let lowest = data
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.1.total_cmp(&b.1.1))
        .unwrap()
        .0;
    let from_svg = rising_zero(&data[lowest..]).expect("the m_i curve crosses e_R = 0");
    // The same from the exported series.
    let exported: Vec<(f64, f64)> = panel.series[0].points().copied().collect();
    let lowest = exported
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.1.total_cmp(&b.1.1))
        .unwrap()
        .0;
    let from_data = rising_zero(&exported[lowest..]).unwrap();

    // The simulation's crossing: bisection on m_i = A·10 kg, d_i = 300, k_i = 50.
    let e_r = |a: f64| {
        let mut h = s.hand;
        h.mass = a * s.hand.mass;
        simulate(&s.with_hand(h), &settings)
            .unwrap()
            .first_contact()
            .e_r
            .unwrap()
    };
    let (mut lo, mut hi) = (3.0, 7.0);
    assert!(e_r(lo) < 0.0 && e_r(hi) > 0.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if e_r(mid) < 0.0 { lo = mid } else { hi = mid }
    }
    let exact = 0.5 * (lo + hi);
    assert!(
        (exact - 5.0).abs() < 0.6,
        "docs/physics.md: around A = 5, got {exact}"
    );
    let step = (to - from) / (steps - 1) as f64;
    eprintln!("Fig. 6 m_i crossing: SVG {from_svg}, plotted data {from_data}, simulation {exact}");
    // The plot's resolution: one sample step of A (pixels are finer).
    assert!(
        (from_svg - exact).abs() <= step,
        "SVG crossing {from_svg}, simulation {exact}, step {step}"
    );
    assert!(
        (from_data - exact).abs() <= 0.1 * step,
        "plotted data crossing {from_data}, simulation {exact}"
    );
}

#[test]
fn fig9_and_fig10_plot_the_three_virtual_masses() {
    for (file, name) in [
        ("problems/paper-fig9.json", "Fig. 9"),
        ("problems/paper-fig10.json", "Fig. 10"),
    ] {
        let p = ProblemFile::load(&root().join(file)).unwrap();
        let o = ScenarioOverrides::default();
        let (s, settings) = (p.scenario(&o).unwrap(), p.settings(&o).unwrap());
        let fig = plot::virtual_mass_figure(&s, &settings, 0.0, 100.0, 11, name).unwrap();
        check_svg_root(&fig);
        assert_texts(
            &fig.svg,
            &[
                "simulated m_v (Eq. 11)",
                "impulse-based prediction (Eq. 14)",
                "energy-based prediction (Eq. 17)",
                "hand damping d_i [N·s/m]",
                "virtual mass m_v [kg]",
            ],
        );
        let d = doc(&fig.svg);
        assert!(
            texts(&d).iter().any(|t| t.starts_with(name)),
            "{name} title"
        );
        let report = sweep(
            &s,
            &settings,
            &SweepSpec {
                param: SweepParam::Di,
                from: 0.0,
                to: 100.0,
                steps: 11,
                scale: false,
            },
        )
        .unwrap();
        let series = &fig.panels[0].series;
        assert_eq!(series.len(), 3);
        for (k, r) in report.rows.iter().enumerate() {
            assert_eq!(
                series[0].segments[0][k],
                (r.value, r.virtual_mass.simulated.unwrap())
            );
            assert_eq!(
                series[1].segments[0][k],
                (r.value, r.prediction.impulse.unwrap())
            );
            assert_eq!(
                series[2].segments[0][k],
                (r.value, r.prediction.energy.unwrap())
            );
        }
        for s in series {
            assert_eq!(data_lines(&fig.svg, &s.color).len(), 1, "{}", s.label);
        }
    }
}

fn paper_map_inputs() -> MapInputs {
    let c = vmitune::design::problem::Constraints {
        max_peak_force: Some(60.0),
        max_stroke: Some(0.01),
        max_natural_frequency: Some(3.0),
        ..Default::default()
    };
    MapInputs {
        scenario: Scenario::paper_fig5(),
        settings: SimulationSettings::default(),
        margin: 0.2,
        constraints: c,
        bounds: Some(vmitune::design::problem::HandBounds::scaled_to(50.0)),
        design: Some(Impedance::new(20.0, 300.0, 50.0)),
        capture: None,
    }
}

#[test]
fn design_map_contours_lie_on_their_levels_and_do_not_depend_on_threads() {
    let inputs = paper_map_inputs();
    let spec = MapSpec {
        x: MapAxis::Mi,
        y: MapAxis::Di,
        x_range: (5.0, 100.0),
        y_range: (30.0, 900.0),
        resolution: 40,
        center: Impedance::new(20.0, 300.0, 50.0),
    };
    let map = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap()
        .install(|| plot::design_map(&inputs, &spec, None).unwrap());
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| plot::design_map(&inputs, &spec, None).unwrap());
    assert_eq!(map.figure.svg, one.figure.svg, "deterministic");

    let svg = &map.figure.svg;
    let d = doc(svg);
    let all = texts(&d);
    for prefix in [
        "e_R = 0: matching boundary",
        "margin γ = 0.2",
        "peak force = 60 N",
        "stroke = 0.01 m",
        "natural frequency = 3 rad/s",
        "design bounds",
        "design (m_i, d_i, k_i) = (20 kg, 300 N·s/m, 50 N/m)",
        "hand mass m_i [kg] (log)",
        "hand damping d_i [N·s/m] (log)",
        "e_R [–]",
    ] {
        assert!(
            all.iter().any(|t| t.contains(prefix)),
            "no text with {prefix:?} in {all:?}"
        );
    }
    assert_eq!(map.data.e_r.len(), 40 * 40);
    // One heat-map cell per node (plus the colour bar's 80).
    let rects = d.descendants().filter(|n| n.has_tag_name("rect")).count();
    assert!(rects >= 40 * 40 + 80, "{rects} rects");
    let c = &map.data.contours;
    assert!(c[0].label.starts_with("e_R = 0"));
    assert!(c[1].label.contains("margin"));
    assert!(!c[0].lines.is_empty() && !c[1].lines.is_empty());
    // Both e_R contours are drawn as polylines in their colours.
    assert!(!data_lines(svg, &c[0].color).is_empty());
    assert!(!data_lines(svg, &c[1].color).is_empty());
    // The margin level is the boundary's e_r_limit.
    let b = vmitune::matching_boundary(&inputs.scenario.contact, inputs.scenario.target.mass);
    assert_eq!(map.data.e_r_limit, b.e_r_limit(0.2));
    // Away from the sticky jump, a contour point simulates to its level.
    let mut checked = 0;
    for (contour, level) in [(&c[0], 0.0), (&c[1], map.data.e_r_limit)] {
        for line in &contour.lines {
            for p in line.iter().step_by(7) {
                let h = Impedance::new(p.0, p.1, 50.0);
                let sim = simulate(&inputs.scenario.with_hand(h), &inputs.settings).unwrap();
                let first = sim.first_contact();
                if first.sticky {
                    continue;
                }
                let e = first.e_r.unwrap();
                if (e - level).abs() < 0.3 {
                    assert!(
                        (e - level).abs() < 0.02,
                        "at {p:?}: e_R = {e}, level {level}"
                    );
                    checked += 1;
                }
            }
        }
    }
    eprintln!("design map: {checked} contour points simulated to their levels");
    assert!(checked >= 5, "{checked} contour points checked");
    // The natural-frequency boundary is the vertical line m_i = k_i/ω² (k_i = 50).
    let wn = c.iter().find(|c| c.label.starts_with("natural")).unwrap();
    for p in wn.lines.iter().flatten() {
        assert!((p.0 - 50.0 / 9.0).abs() < 1e-6 * 50.0, "{p:?}");
    }
    // Bad specs are refused.
    let bad = MapSpec {
        y: MapAxis::Mi,
        ..spec
    };
    assert!(plot::design_map(&inputs, &bad, None).is_err());
    let bad = MapSpec {
        resolution: 201,
        ..spec
    };
    assert!(plot::design_map(&inputs, &bad, None).is_err());
    let bad = MapSpec {
        x_range: (0.0, 10.0),
        ..spec
    };
    assert!(plot::design_map(&inputs, &bad, None).is_err());
}

fn cubesat(grid: usize, samples: usize) -> (ProblemFile, DesignProblem) {
    // Without the file's gripper: the report of the first contact's design alone.
    let mut file = ProblemFile::load(&root().join("problems/cubesat-12kg.json")).unwrap();
    file.grasp = None;
    let o = DesignOverrides {
        grid: Some(grid),
        samples: Some(samples),
        ..DesignOverrides::default()
    };
    let p = DesignProblem::from_file(&file, &ScenarioOverrides::default(), &o).unwrap();
    (file, p)
}

#[test]
fn html_report_is_self_contained_with_inline_svgs() {
    let (file, problem) = cubesat(8, 20);
    let report = RecommendReport::new(&problem).unwrap();
    assert!(report.found());
    let page = vmitune::html::recommend_html(&problem, &report, file.description.as_deref(), None)
        .unwrap();
    assert!(page.starts_with("<!DOCTYPE html>"));
    assert!(page.trim_end().ends_with("</html>"));
    for needle in [
        "<style>",
        "Inputs",
        "Matching boundary",
        "Recommended design",
        "Robust validation",
        "Nominal capture",
        "Design maps",
    ] {
        assert!(page.contains(needle), "missing {needle}");
    }
    // Self-contained: no scripts, no links, no URL but the SVG namespace.
    for banned in ["<script", "<link", "<img", "<iframe", "@import", "url("] {
        assert!(!page.contains(banned), "contains {banned}");
    }
    let stripped = page.replace("http://www.w3.org/2000/svg", "");
    assert!(
        !stripped.contains("http"),
        "a URL besides the SVG namespace"
    );
    // Three pictures (trace and two maps), each well-formed XML.
    let svgs: Vec<&str> = page
        .match_indices("<svg ")
        .map(|(i, _)| {
            let end = page[i..].find("</svg>").expect("closed") + i + "</svg>".len();
            &page[i..end]
        })
        .collect();
    assert_eq!(svgs.len(), 3);
    for svg in svgs {
        doc(svg);
    }
    // The recommended design is in the page.
    let rec = report.recommended.as_ref().unwrap();
    assert!(page.contains(&plot::num(rec.hand_mass)));
    // Without a grasp: no capture section, no closing band, no window contour.
    for absent in [
        "<h2>Capture</h2>",
        "gripper closing",
        "worst W",
        "closing time t_g",
    ] {
        assert!(!page.contains(absent), "contains {absent}");
    }
}

/// `<rect>`s filled with `fill` (case-insensitive) at `opacity`.
fn filled_rects(svg: &str, fill: &str, opacity: &str) -> usize {
    doc(svg)
        .descendants()
        .filter(|n| n.has_tag_name("rect"))
        .filter(|n| {
            n.attribute("fill")
                .is_some_and(|f| f.eq_ignore_ascii_case(fill))
        })
        .filter(|n| n.attribute("opacity") == Some(opacity))
        .count()
}

/// Issue 17: a trace with a grasp shades the closing [t_l, t_c] on every panel and draws
/// the gap against the capture depth D with W marked where the gap first exceeds D.
#[test]
fn trace_with_a_grasp_shades_the_closing_and_draws_the_gap_against_the_depth() {
    // A stiff undamped hand: the target leaves at 4 contacts, W ≈ 0.43 s before t_c.
    let bare = Scenario::paper_fig5().with_hand(Impedance::new(10.0, 0.0, 5000.0));
    let grasp = Grasp::new(0.5, 0.005).latency(0.1);
    let s = Scenario {
        grasp: Some(grasp),
        ..bare
    };
    let sim = simulate(&s, &fig5_settings()).unwrap();
    let c = sim.capture.unwrap();
    let w = c.window.expect("a closed window");
    assert!(w < grasp.closing_end() && w > sim.final_time, "W = {w}");
    let fig = plot::trace(&sim, None).unwrap();
    check_svg_root(&fig);
    let d = doc(&fig.svg);
    let all = texts(&d);
    let count = |prefix: &str| all.iter().filter(|t| t.starts_with(prefix)).count();
    // The band's legend entry on each of the four panels, and the gap panel's texts.
    assert_eq!(
        count("gripper closing t_l = 0.1 s to t_c = 0.6 s"),
        4,
        "{all:?}"
    );
    assert_eq!(count("capture depth D = 0.005 m"), 1, "{all:?}");
    assert_eq!(count(&format!("capture window W = {} s", plot::num(w))), 1);
    assert_texts(
        &fig.svg,
        &[
            "gap g = max(x_h − x_t, 0)",
            "gap g [m]",
            plot::figures::GAP_PANEL,
        ],
    );
    assert!(all.iter().any(|t| t.contains("missed: the target escaped")));
    // Four translucent bands (and four legend swatches), one per panel.
    assert_eq!(filled_rects(&fig.svg, "#FF7F0E", "0.22"), 4);
    assert_eq!(fig.panels.len(), 4);
    for p in &fig.panels {
        assert_eq!(p.bands.len(), 1);
        assert_eq!((p.bands[0].from, p.bands[0].to), (0.1, 0.6));
    }
    // The window reaches past t_c and W through the free motion after the run's end.
    let gap = &fig.panels[3];
    assert!(gap.x.hi >= 1.15 * 0.6 - 1e-12, "{}", gap.x.hi);
    assert_eq!(gap.references[0].y, 0.005);
    assert_eq!(gap.markers[0].x, w);
    // The plotted gap first exceeds D at W (the decimated samples bracket it).
    let first = gap.series[0]
        .points()
        .find(|p| p.1 > 0.005)
        .expect("the gap exceeds D");
    assert!(
        first.0 >= w && first.0 < w + 0.005,
        "{first:?} against W = {w}"
    );
    let before = gap.series[0].points().filter(|p| p.0 < w).map(|p| p.1);
    assert!(before.fold(0.0, f64::max) <= 0.005 * (1.0 + 1e-6));

    // Without the grasp: the three panels of before, no band, no gap, no D.
    let plain = plot::trace(&simulate(&bare, &fig5_settings()).unwrap(), None).unwrap();
    assert_eq!(plain.panels.len(), 3);
    assert_eq!(filled_rects(&plain.svg, "#FF7F0E", "0.22"), 0);
    let plain_texts = texts(&doc(&plain.svg));
    for absent in ["gripper", "capture depth", "capture window", "gap g"] {
        assert!(
            !plain_texts.iter().any(|t| t.contains(absent)),
            "{absent} in {plain_texts:?}"
        );
    }
    assert!(
        plain
            .panels
            .iter()
            .all(|p| p.bands.is_empty() && p.markers.is_empty())
    );

    // The command line: --closing-time and --capture-depth reach the trace.
    let dir = TempDir::new("plots-grasp-trace");
    let out = dir.0.join("trace.svg");
    let status = Command::new(BIN)
        .args(["plot", "trace", "--problem"])
        .arg(root().join("problems/paper-fig5.json"))
        .args(["--closing-time", "0.5", "--capture-depth", "0.02", "--out"])
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success());
    let svg = std::fs::read_to_string(&out).unwrap();
    assert_texts(
        &svg,
        &["capture depth D = 0.02 m (W = 15.38 s, after the plotted window)"],
    );
    assert_eq!(filled_rects(&svg, "#FF7F0E", "0.22"), 4);
}

/// The upper stage with a slow gripper (t_g = 3 s, D = 1 cm): the capture requirement
/// fails in part of the map around the design.
fn upper_stage_with_grasp(grasp: bool) -> DesignProblem {
    // The file's own gripper replaced by the one given here (or none).
    let mut file = ProblemFile::load(&root().join("problems/upper-stage-1500kg.json")).unwrap();
    file.grasp = None;
    let so = ScenarioOverrides {
        grasp: GraspOverrides {
            closing_time: grasp.then_some(3.0),
            capture_depth: grasp.then_some(0.01),
            ..GraspOverrides::default()
        },
        ..ScenarioOverrides::default()
    };
    DesignProblem::from_file(&file, &so, &DesignOverrides::default()).unwrap()
}

/// Issue 17: with a grasp the map draws where the worst capture window over the corner
/// set equals (1 + μ)·t_c, shades the failing side and names both in the legend.
#[test]
fn design_map_with_a_grasp_draws_the_capture_window_contour() {
    let design = Impedance::new(617.0, 5598.0, 2433.0);
    let spec = MapSpec::around(design, MapAxis::Mi, MapAxis::Di, 10.0, 24);
    let inputs = |p: &DesignProblem| MapInputs {
        scenario: p.nominal,
        settings: p.simulation,
        margin: p.settings.margin,
        constraints: p.constraints,
        bounds: None,
        design: Some(design),
        capture: MapCapture::of(p),
    };
    let problem = upper_stage_with_grasp(true);
    let with = inputs(&problem);
    let cap = with.capture.as_ref().expect("a grasp");
    assert_eq!(cap.scenarios.len(), 5, "nominal and four corners");
    assert_eq!(cap.time_margin, 0.25);
    let map = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap()
        .install(|| plot::design_map(&with, &spec, None).unwrap());
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| plot::design_map(&with, &spec, None).unwrap());
    assert_eq!(map.figure.svg, one.figure.svg, "deterministic");
    let all = texts(&doc(&map.figure.svg));
    let label = "worst W = (1+μ)·t_c, μ = 0.25, 5 cases";
    assert!(all.iter().any(|t| t == label), "no {label:?} in {all:?}");
    assert!(
        all.iter()
            .any(|t| t == "capture fails: W < (1+μ)·t_c (shaded)"),
        "{all:?}"
    );
    assert!(
        all.iter()
            .any(|t| t.contains("gripper t_l = 0 s, t_g = 3 s, D = 0.01 m"))
    );
    let contour = map
        .data
        .contours
        .iter()
        .find(|c| c.label == label)
        .expect("the capture contour");
    assert!(!contour.lines.is_empty(), "reached in the view");
    assert!(!data_lines(&map.figure.svg, &contour.color).is_empty());
    let ratio = &map.data.capture_ratio;
    assert_eq!(ratio.len(), 24 * 24);
    let failing = ratio.iter().filter(|r| r.is_some_and(|r| r < 1.0)).count();
    assert!(failing > 0 && failing < 24 * 24, "{failing} failing nodes");
    // The failing nodes are shaded, one cell each.
    assert_eq!(
        filled_rects(&map.figure.svg, &contour.color, "0.38"),
        failing + 1
    );
    // A node's ratio is the worst over the corners of W/((1 + μ)·t_c).
    let k = ratio
        .iter()
        .position(|r| r.is_some_and(|r| r < 1.0))
        .unwrap();
    let hand = {
        let mut h = design;
        h.mass = map.data.x[k % 24];
        h.damping = map.data.y[k / 24];
        h
    };
    let worst = cap
        .scenarios
        .iter()
        .map(|s| {
            let c = simulate(&s.with_hand(hand), &problem.simulation)
                .unwrap()
                .capture
                .unwrap();
            c.window_or_infinite() / (1.25 * c.grasp.closing_end())
        })
        .fold(f64::INFINITY, f64::min);
    assert_eq!(ratio[k], Some(worst));
    // Away from jumps, contour points simulate to a worst ratio near 1.
    let mut near = 0;
    for p in contour.lines.iter().flatten().step_by(5) {
        let h = Impedance::new(p.0, p.1, design.stiffness);
        let worst = cap
            .scenarios
            .iter()
            .map(|s| {
                let c = simulate(&s.with_hand(h), &problem.simulation)
                    .unwrap()
                    .capture
                    .unwrap();
                c.window_or_infinite() / (1.25 * c.grasp.closing_end())
            })
            .fold(f64::INFINITY, f64::min);
        if (worst - 1.0).abs() < 0.1 {
            near += 1;
        }
    }
    assert!(near >= 3, "{near} contour points near a worst ratio of 1");

    // Without a grasp: no capture contour, shade or data.
    let problem = upper_stage_with_grasp(false);
    let without = inputs(&problem);
    assert!(without.capture.is_none());
    let plain = plot::design_map(&without, &spec, None).unwrap();
    assert!(plain.data.capture_ratio.is_empty());
    let all = texts(&doc(&plain.figure.svg));
    assert!(
        !all.iter()
            .any(|t| t.contains("worst W") || t.contains("capture fails"))
    );
    assert_eq!(filled_rects(&plain.figure.svg, &contour.color, "0.38"), 0);
}

/// Issue 17: the HTML report of a problem with a grasp has a Capture section: the
/// nominal run's window, closing, catch and held phase in a table with units, and the
/// trace with the closing band.
#[test]
fn html_report_with_a_grasp_has_the_capture_section() {
    // The file's own gripper replaced by the one given here.
    let mut file = ProblemFile::load(&root().join("problems/cubesat-12kg.json")).unwrap();
    file.grasp = None;
    let so = ScenarioOverrides {
        grasp: GraspOverrides {
            closing_time: Some(0.5),
            capture_depth: Some(0.02),
            ..GraspOverrides::default()
        },
        ..ScenarioOverrides::default()
    };
    let o = DesignOverrides {
        grid: Some(8),
        samples: Some(20),
        ..DesignOverrides::default()
    };
    let problem = DesignProblem::from_file(&file, &so, &o).unwrap();
    let report = RecommendReport::new(&problem).unwrap();
    let page = vmitune::html::recommend_html(&problem, &report, None, None).unwrap();
    let at = page.find("<h2>Capture</h2>").expect("a Capture section");
    let section = &page[at..page[at..].find("</figure>").unwrap() + at];
    for needle in [
        "capture window W",
        "closing t_c = t_l + t_g</th><td class=\"l\">0.5 s",
        "required window (1 + μ)·t_c</th><td class=\"l\">0.625 s (μ = 0.25)",
        "captured",
        "capture utilization",
        "gap at the closing",
        " m/s",
        "catch impulse |J|",
        "held stroke",
        "settling time after t_c",
        "peak load on the grasp",
        "total stroke",
        "gripper closing t_l = 0 s to t_c = 0.5 s",
        "capture depth D = 0.02 m",
    ] {
        assert!(
            section.contains(needle),
            "no {needle:?} in the Capture section"
        );
    }
    // The window in the table is the nominal run's.
    let d = report
        .recommended
        .as_ref()
        .or(report.closest.as_ref())
        .unwrap();
    let hand = Impedance::new(d.hand_mass, d.hand_damping, d.hand_stiffness);
    let sim = simulate(&problem.with_hand(hand), &problem.simulation).unwrap();
    let c = sim.capture.unwrap();
    let window = match c.window {
        Ok(w) => format!("{} s", plot::num(w)),
        Err(_) => "open (unbounded)".into(),
    };
    assert!(
        section.contains(&format!("capture window W</th><td class=\"l\">{window}")),
        "W {window}"
    );
    // The inputs name the gripper; the maps draw the capture requirement.
    assert!(page.contains("closing time t_g = 0.5 s"));
    assert!(page.contains("worst W = (1+μ)·t_c"));
    // Still three pictures, each well-formed, and no separate nominal trace.
    assert_eq!(page.matches("<svg ").count(), 3);
    assert!(!page.contains("<h2>Nominal capture</h2>"));
}

#[test]
fn progress_reports_do_not_change_results() {
    let (_, problem) = cubesat(8, 20);
    let quiet = serde_json::to_string(&RecommendReport::new(&problem).unwrap()).unwrap();
    let counter = Counter::new();
    let loud =
        serde_json::to_string(&RecommendReport::with_progress(&problem, Some(&counter)).unwrap())
            .unwrap();
    assert_eq!(quiet, loud);
    let stages: Vec<String> = counter.stages().into_iter().map(|s| s.0).collect();
    assert_eq!(stages, ["screening", "verifying", "refining", "validating"]);
    let total: u64 = counter.stages().iter().map(|s| s.1).sum();
    assert_eq!(counter.steps(), total, "every step of every stage reported");

    let s = Scenario::paper_fig5();
    let spec = SweepSpec {
        param: SweepParam::Mi,
        from: 0.5,
        to: 8.0,
        steps: 40,
        scale: true,
    };
    let settings = SimulationSettings::default();
    let counter = Counter::new();
    assert_eq!(
        sweep(&s, &settings, &spec).unwrap(),
        sweep_with_progress(&s, &settings, &spec, Some(&counter)).unwrap()
    );
    assert_eq!(counter.steps(), 40);

    let hand = report_hand(&problem);
    let vs = ValidationSettings {
        samples: 150,
        seed: 3,
        sweep_points: 5,
    };
    let counter = Counter::new();
    let a = serde_json::to_string(&validate_design(&problem, hand, &vs).unwrap()).unwrap();
    let b = serde_json::to_string(
        &validate_design_with_progress(&problem, hand, &vs, Some(&counter)).unwrap(),
    )
    .unwrap();
    assert_eq!(a, b);
    assert_eq!(counter.steps(), counter.stages()[0].1);
    assert!(counter.steps() > 150);
}

fn report_hand(problem: &DesignProblem) -> Impedance {
    let r = RecommendReport::new(problem).unwrap();
    let d = r.recommended.unwrap();
    Impedance::new(d.hand_mass, d.hand_damping, d.hand_stiffness)
}

#[test]
fn cli_plot_and_html() {
    let dir = TempDir::new("plots-cli");
    let dir = &dir.0;
    let run = |args: &[&str]| {
        Command::new(BIN)
            .args(args)
            .current_dir(root())
            .output()
            .expect("runs")
    };
    for (kind, label) in [
        ("fig5", "target velocity v_t [m/s]"),
        ("fig6", "m_i scaled"),
        ("fig9", "simulated m_v (Eq. 11)"),
        ("fig10", "energy-based prediction (Eq. 17)"),
    ] {
        let out = dir.join(format!("{kind}.svg"));
        let o = run(&["plot", kind, "--out", out.to_str().unwrap()]);
        assert!(
            o.status.success(),
            "{kind}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(
            o.stderr.is_empty(),
            "no progress bar when stderr is not a terminal"
        );
        let svg = std::fs::read_to_string(&out).unwrap();
        assert_texts(&svg, &[label]);
    }
    // A design problem has no hand: fig9 and fig10 sweep d_i, so they need only m_i and
    // k_i (they refuse --hand-damping), and do not ask for the d_i they refuse.
    for kind in ["fig9", "fig10"] {
        let out = dir.join(format!("{kind}-design.svg"));
        let o = run(&[
            "plot",
            kind,
            "--problem",
            "problems/paper-target.json",
            "--hand-mass",
            "10",
            "--hand-stiffness",
            "50",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(
            o.status.success(),
            "{kind}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let svg = std::fs::read_to_string(&out).unwrap();
        assert_texts(&svg, &["simulated m_v (Eq. 11)"]);
        assert!(svg.contains("m_i = 10 kg"), "{kind}");
    }
    let out = dir.join("trace.svg");
    let o = run(&[
        "plot",
        "trace",
        "--problem",
        "problems/paper-fig5.json",
        "--mi",
        "30",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        std::fs::read_to_string(&out)
            .unwrap()
            .contains("m_i = 30 kg")
    );
    let out = dir.join("map.svg");
    let o = run(&[
        "plot",
        "map",
        "--problem",
        "problems/upper-stage-1500kg.json",
        "--design",
        "600,5600,2400",
        "--x",
        "di",
        "--y",
        "ki",
        "--resolution",
        "12",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let svg = std::fs::read_to_string(&out).unwrap();
    let d = doc(&svg);
    let all = texts(&d);
    assert!(
        all.iter().any(|t| t.starts_with("peak force = 2000 N")),
        "{all:?}"
    );
    assert!(all.iter().any(|t| t.contains("at m_i = 600 kg")), "{all:?}");
    // Bad input: exit 2, nothing written.
    let bad = dir.join("bad.svg");
    for args in [
        vec![
            "plot",
            "map",
            "--problem",
            "problems/paper-fig5.json",
            "--resolution",
            "500",
        ],
        vec![
            "plot",
            "map",
            "--problem",
            "problems/paper-fig5.json",
            "--x",
            "mi",
            "--y",
            "mi",
        ],
        vec!["plot", "trace", "--mt", "50"],
        vec!["plot", "fig5", "--values", "1,x"],
    ] {
        let mut a = args.clone();
        a.extend(["--out", bad.to_str().unwrap()]);
        let o = run(&a);
        assert_eq!(
            o.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(!bad.exists());
    }
    // recommend --html beside --json: the JSON is unchanged by the page.
    let html = dir.join("report.html");
    let o = run(&[
        "recommend",
        "--problem",
        "problems/cubesat-12kg.json",
        "--grid",
        "8",
        "--samples",
        "20",
        "--json",
        "--html",
        html.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let plain = run(&[
        "recommend",
        "--problem",
        "problems/cubesat-12kg.json",
        "--grid",
        "8",
        "--samples",
        "20",
        "--json",
        "--quiet",
    ]);
    assert_eq!(o.stdout, plain.stdout);
    let page = std::fs::read_to_string(&html).unwrap();
    assert!(page.contains("<svg ") && page.contains("Capture design report"));
}

/// `plot rate` (docs/physics.md section 11): the realized first contact's `e_R` at each
/// plotted rate is the realized run's there, read back from the SVG's pixels; an
/// unstable rate is a gap; the margin and the ideal impedance are reference lines.
#[test]
fn rate_plot_draws_the_realized_e_r_with_gaps_where_the_loop_is_unstable() {
    let s = Scenario::paper_fig5().with_controller(Some(vmitune::Controller::new(500.0)));
    let settings = fig5_settings();
    let (from, to, steps) = (5.0, 2000.0, 30);
    let fig = plot::rate(&s, &settings, 0.2, from, to, steps).unwrap();
    check_svg_root(&fig);
    assert_texts(
        &fig.svg,
        &[
            "realized e_R",
            "realized utilization",
            "control rate f_c [Hz]",
            "margin: utilization = 1",
        ],
    );
    let panel = &fig.panels[0];
    let series = &panel.series[0];
    // The rates below about 15 Hz are unstable (T·d_i/m_i > 2 apart): a gap before the
    // first drawn point, none after it.
    let rates: Vec<f64> = (0..steps)
        .map(|k| from * (to / from).powf(k as f64 / (steps - 1) as f64))
        .collect();
    let stable: Vec<bool> = rates
        .iter()
        .map(|&f| {
            vmitune::simulation::realization(
                &s.with_controller(Some(vmitune::Controller::new(f))),
                &settings,
            )
            .unwrap()
            .stable
        })
        .collect();
    assert!(!stable[0] && stable[steps - 1]);
    let drawn: usize = series.segments.iter().map(|seg| seg.len()).sum();
    assert_eq!(drawn, stable.iter().filter(|&&b| b).count());
    // Each drawn point is the realized run's e_R at its rate; the SVG's pixels map back to
    // them within a pixel's worth of the axes.
    let points: Vec<(f64, f64)> = series.segments.iter().flatten().copied().collect();
    for (f, e) in &points {
        let (run, _) = vmitune::realize(
            &s.with_controller(Some(vmitune::Controller::new(*f))),
            &settings,
        )
        .unwrap();
        assert_eq!(run.contacts[0].e_r, Some(*e), "{f} Hz");
    }
    let lines = data_lines(&fig.svg, &series.color);
    let back: Vec<(f64, f64)> = lines
        .iter()
        .flatten()
        .map(|p| panel.from_pixel(*p))
        .collect();
    assert_eq!(back.len(), points.len());
    let dy = (panel.y.hi - panel.y.lo) / f64::from((panel.pixel_y.1 - panel.pixel_y.0).abs());
    for ((_, e), (_, y)) in points.iter().zip(&back) {
        assert!((e - y).abs() <= 2.0 * dy, "{e} {y}");
    }
    // At 2 kHz the realized e_R is within 3e-3 of the ideal one (2.2e-3: first order in
    // T, tests/realized.rs), drawn as a reference.
    let ideal = panel
        .references
        .iter()
        .find(|r| r.label.starts_with("ideal"))
        .unwrap();
    assert!((points.last().unwrap().1 - ideal.y).abs() < 3e-3);
    // The controller's own rate marked on both panels, and only when inside the window.
    for p in &fig.panels {
        assert_eq!(p.markers.len(), 1);
        assert_eq!(p.markers[0].x, 500.0);
        assert_eq!(p.markers[0].label, "the controller's rate f_c = 500 Hz");
    }
    let beside = plot::rate(&s, &settings, 0.2, 600.0, 900.0, 3).unwrap();
    assert!(beside.panels.iter().all(|p| p.markers.is_empty()));
    // A reversed range is refused, naming `to`.
    let e = plot::rate(&s, &settings, 0.2, to, from, steps).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("to = 5: expected a rate above from = 2000 Hz"),
        "{e}"
    );
    // A scenario without a controller is refused, naming it.
    let e = plot::rate(&Scenario::paper_fig5(), &settings, 0.2, from, to, steps).unwrap_err();
    assert!(e.to_string().starts_with("controller"), "{e}");
}

/// With a controller the trace is the realized run's (docs/physics.md section 11): the
/// velocity panel draws the commanded hand velocity `v_c`, held between samples, which an
/// ideal servo's hand follows at once; the ideal trace has no such series.
#[test]
fn a_realized_trace_draws_the_command_held_between_samples() {
    let s = Scenario::paper_fig5().with_controller(Some(vmitune::Controller::new(100.0)));
    let (run, realization) = vmitune::realize(&s, &fig5_settings()).unwrap();
    assert!(realization.stable);
    let fig = plot::trace(&run, Some(0.2)).unwrap();
    check_svg_root(&fig);
    assert_texts(&fig.svg, &[plot::figures::COMMANDED_VELOCITY, "hand v_h"]);
    let d = doc(&fig.svg);
    assert!(
        texts(&d)
            .iter()
            .any(|t| t.contains("realized hand: 100 Hz, delay 0")),
        "{:?}",
        texts(&d)
    );
    let velocity = &fig.panels[1];
    let by = |label: &str| {
        velocity
            .series
            .iter()
            .find(|s| s.label == label)
            .unwrap_or_else(|| panic!("no series {label}"))
    };
    let commanded: Vec<(f64, f64)> = by(plot::figures::COMMANDED_VELOCITY)
        .points()
        .copied()
        .collect();
    assert!(commanded.len() > 40, "{} points", commanded.len());
    // Held: inside each period (samples at k·10 ms) one value.
    let period = 0.01;
    for k in 0..20 {
        let (a, b) = (k as f64 * period, (k + 1) as f64 * period);
        let inside: Vec<f64> = (commanded.iter())
            .filter(|p| p.0 > a + 1e-9 && p.0 < b - 1e-9)
            .map(|p| p.1)
            .collect();
        assert!(!inside.is_empty(), "period {k}");
        assert!(
            inside.iter().all(|&v| v == inside[0]),
            "period {k}: {inside:?}"
        );
    }
    // It steps: the command after the first samples differs from the one before.
    let at = |t: f64| commanded.iter().find(|p| p.0 > t).unwrap().1;
    assert!(at(0.015) > at(0.005), "{} {}", at(0.015), at(0.005));
    // The ideal servo's hand is the command.
    let hand: Vec<(f64, f64)> = by("hand v_h").points().copied().collect();
    assert_eq!(hand, commanded);
    // The ideal run's trace has no commanded velocity, and no controller in its title
    // even when its scenario has one.
    for scenario in [s.with_controller(None), s] {
        let ideal = plot::trace(&simulate(&scenario, &fig5_settings()).unwrap(), Some(0.2));
        let svg = ideal.unwrap().svg;
        assert!(!svg.contains(plot::figures::COMMANDED_VELOCITY));
        assert!(!svg.contains("realized hand"));
    }
}

/// With a controller the report's trace is the realized run that judged the design, and a
/// Realization section gives the ideal and realized results and the minimum control rate
/// (docs/physics.md section 11).
#[test]
fn html_report_with_a_controller_draws_the_realized_run() {
    let file = ProblemFile::load(&root().join("problems/controlled-capture.json")).unwrap();
    let o = DesignOverrides {
        grid: Some(6),
        samples: Some(20),
        ..DesignOverrides::default()
    };
    let problem = DesignProblem::from_file(&file, &ScenarioOverrides::default(), &o).unwrap();
    let report = RecommendReport::new(&problem)
        .unwrap()
        .with_realization(&problem)
        .unwrap();
    let r = report.realization.expect("a realization");
    let page = vmitune::html::recommend_html(&problem, &report, None, None).unwrap();
    let at = page
        .find("<h2>Realization</h2>")
        .expect("a Realization section");
    let section = &page[at..page[at..].find("</table>").unwrap() + at];
    let sg = |x: f64| vmitune::report::fmt_sig(x, 6);
    for needle in [
        format!("{} Hz", sg(r.rate)),
        sg(r.ideal_e_r.unwrap()),
        sg(r.realized_e_r.unwrap()),
        format!(
            "{} Hz (it fails at",
            sg(r.minimum_control_rate.rate.unwrap())
        ),
    ] {
        assert!(section.contains(&needle), "{needle} not in {section}");
    }
    // The trace is the realized run's: its e_R, the command drawn.
    let hand = report.recommended.as_ref().unwrap();
    let nominal = problem.with_hand(vmitune::Impedance::new(
        hand.hand_mass,
        hand.hand_damping,
        hand.hand_stiffness,
    ));
    let (run, _) = vmitune::realize(&nominal, &problem.simulation).unwrap();
    let e_r = run.contacts[0].e_r.unwrap();
    assert!(
        (e_r - r.ideal_e_r.unwrap()).abs() > 1e-3,
        "the realized e_R differs"
    );
    assert!(
        page.contains(&format!("first e_R = {}", plot::num(e_r))),
        "the trace's first e_R is the realized {e_r}"
    );
    assert!(page.contains(plot::figures::COMMANDED_VELOCITY));
    assert!(page.contains("the design was judged by the realized hand"));
}

/// `plot trace --until` past the end of a run that separated shows its free motion after
/// it (the realized run's by its own loop, docs/physics.md section 11); a run that ended
/// otherwise is shown whole with the reason in the title; a realized window of more
/// control periods than a trace draws is refused naming `until`.
#[test]
fn a_trace_past_the_end_of_a_separated_run_shows_its_free_motion() {
    let fig5 = Scenario::paper_fig5();
    let settings = fig5_settings();
    for sim in [
        simulate(&fig5, &settings).unwrap(),
        vmitune::realize(
            &fig5.with_controller(Some(vmitune::Controller::new(500.0))),
            &settings,
        )
        .unwrap()
        .0,
    ] {
        assert_eq!(sim.stop_reason, vmitune::StopReason::Separated);
        let until = sim.final_time + 20.0;
        let fig = plot::trace(&sim, Some(until)).unwrap();
        assert_eq!(fig.panels[0].x.hi, until);
        let wanted = format!("then its free motion to t = {} s", plot::num(until));
        assert!(fig.svg.contains(&wanted), "{wanted}");
        // The target drawn to the window's end, at its final velocity.
        let target = &fig.panels[0].series[1];
        let last = target.points().last().copied().unwrap();
        assert_eq!(last.0, until);
        let expected = sim.final_state[1] + sim.final_state[3] * 20.0;
        assert!(
            (last.1 - expected).abs() <= 1e-9 * expected.abs(),
            "{last:?} {expected}"
        );
    }
    let unstable = fig5.with_controller(Some(vmitune::Controller::new(200.0).delay(1)));
    let (run, _) = vmitune::realize(&unstable, &settings).unwrap();
    assert_eq!(run.stop_reason, vmitune::StopReason::Unstable);
    let fig = plot::trace(&run, Some(100.0)).unwrap();
    assert!(fig.svg.contains("(an unstable loop: to its first contact"));
    let fast = fig5.with_controller(Some(vmitune::Controller::new(1e5)));
    let (run, _) = vmitune::realize(&fast, &settings).unwrap();
    let err = plot::trace(&run, Some(run.final_time + 10.0)).unwrap_err();
    assert!(err.to_string().starts_with("until = "), "{err}");
    // The default window of a long realized run is cut to what a trace draws.
    let long = fig5.with_controller(Some(vmitune::Controller::new(2e5)));
    let (run, _) = vmitune::realize(&long, &settings).unwrap();
    assert!(run.final_time > 1.0, "{}", run.final_time);
    let fig = plot::trace(&run, None).unwrap();
    assert_eq!(fig.panels[0].x.hi, 200_000.0 / 2e5);
    assert!(fig.svg.contains(&format!(
        "shown to t = 1 s of a {} s run",
        plot::num(run.final_time)
    )));
}

/// With a controller and a gripper the report's capture section is the realized hand's,
/// its held loop stated (docs/physics.md section 11).
#[test]
fn html_report_with_a_controller_and_a_gripper_states_the_held_loop() {
    let file = ProblemFile::load(&root().join("problems/controlled-capture.json")).unwrap();
    let so = ScenarioOverrides {
        grasp: GraspOverrides {
            closing_time: Some(0.3),
            capture_depth: Some(0.01),
            ..GraspOverrides::default()
        },
        ..ScenarioOverrides::default()
    };
    let o = DesignOverrides {
        grid: Some(4),
        samples: Some(5),
        ..DesignOverrides::default()
    };
    let problem = DesignProblem::from_file(&file, &so, &o).unwrap();
    let report = RecommendReport::new(&problem)
        .unwrap()
        .with_realization(&problem)
        .unwrap();
    let page = vmitune::html::recommend_html(&problem, &report, None, None).unwrap();
    let at = page.find("<h2>Capture</h2>").expect("a Capture section");
    let section = &page[at..];
    assert!(
        section.contains("The realized held loop: stable (spectral radius"),
        "{:.2000}",
        section
    );
}
