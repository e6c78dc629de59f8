//! The design map (the paper's Fig. 11 as a map): first-contact `e_R` over a 2-D slice of
//! the design space `(m_i, d_i, k_i)` on log axes, the third parameter fixed, with the
//! `e_R = 0` matching contour, the margin contour `e_R = −γ·e/(1 − γ + e)`
//! ([`crate::Boundary::e_r_limit`]), the constraint boundaries and a design marked.
//!
//! Every grid node is one full simulation (all contacts), computed in parallel with rayon
//! and collected in grid order, so the map is the same whatever the thread count.

use super::{Axis, FONT, Figure, Panel, Series, chart_on, num, pixel_mapping, plot_error, rgb};
use crate::design::problem::{Constraints, DesignProblem, HandBounds};
use crate::error::{Error, Result};
use crate::model::{Impedance, Scenario};
use crate::progress::{self, Progress};
use crate::restitution::matching_boundary;
use crate::simulation::{SimulationSettings, simulate};
use plotters::prelude::*;
use rayon::prelude::*;
use serde::Serialize;
use std::collections::HashMap;

/// Largest number of grid nodes per axis.
pub const MAX_RESOLUTION: usize = 200;
/// Default number of grid nodes per axis.
pub const DEFAULT_RESOLUTION: usize = 80;
/// Default half-width of a map around its centre: a factor of 10 each way.
pub const DEFAULT_SPAN: f64 = 10.0;

/// A design parameter on a map axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum MapAxis {
    /// Hand mass `m_i`, kg.
    Mi,
    /// Hand damping `d_i`, N·s/m.
    Di,
    /// Hand stiffness `k_i`, N/m.
    Ki,
}

impl std::str::FromStr for MapAxis {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "mi" => Ok(MapAxis::Mi),
            "di" => Ok(MapAxis::Di),
            "ki" => Ok(MapAxis::Ki),
            other => Err(Error::invalid("axis", other, "mi, di or ki")),
        }
    }
}

impl MapAxis {
    /// The symbol, e.g. `m_i`.
    pub fn symbol(self) -> &'static str {
        match self {
            MapAxis::Mi => "m_i",
            MapAxis::Di => "d_i",
            MapAxis::Ki => "k_i",
        }
    }

    /// The SI unit.
    pub fn unit(self) -> &'static str {
        match self {
            MapAxis::Mi => "kg",
            MapAxis::Di => "N·s/m",
            MapAxis::Ki => "N/m",
        }
    }

    /// The axis description with its unit.
    pub fn description(self) -> String {
        let name = match self {
            MapAxis::Mi => "hand mass",
            MapAxis::Di => "hand damping",
            MapAxis::Ki => "hand stiffness",
        };
        format!("{name} {} [{}] (log)", self.symbol(), self.unit())
    }

    /// The parameter's value in a hand.
    pub fn get(self, h: &Impedance) -> f64 {
        match self {
            MapAxis::Mi => h.mass,
            MapAxis::Di => h.damping,
            MapAxis::Ki => h.stiffness,
        }
    }

    fn set(self, h: &mut Impedance, v: f64) {
        match self {
            MapAxis::Mi => h.mass = v,
            MapAxis::Di => h.damping = v,
            MapAxis::Ki => h.stiffness = v,
        }
    }

    fn bound(self, b: &HandBounds) -> crate::problem::Range {
        match self {
            MapAxis::Mi => b.mass,
            MapAxis::Di => b.damping,
            MapAxis::Ki => b.stiffness,
        }
    }

    fn third(x: MapAxis, y: MapAxis) -> MapAxis {
        [MapAxis::Mi, MapAxis::Di, MapAxis::Ki]
            .into_iter()
            .find(|a| *a != x && *a != y)
            .unwrap_or(MapAxis::Ki)
    }
}

/// Which slice of the design space, and how finely.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MapSpec {
    /// The parameter along x.
    pub x: MapAxis,
    /// The parameter along y.
    pub y: MapAxis,
    /// `[lo, hi]` of x, in its unit.
    pub x_range: (f64, f64),
    /// `[lo, hi]` of y, in its unit.
    pub y_range: (f64, f64),
    /// Grid nodes per axis (2 to [`MAX_RESOLUTION`]).
    pub resolution: usize,
    /// The hand that fixes the third parameter.
    pub center: Impedance,
}

impl MapSpec {
    /// A map of `x` and `y` over a factor `span` either side of `center`.
    pub fn around(center: Impedance, x: MapAxis, y: MapAxis, span: f64, resolution: usize) -> Self {
        let r = |a: MapAxis| (a.get(&center) / span, a.get(&center) * span);
        MapSpec {
            x,
            y,
            x_range: r(x),
            y_range: r(y),
            resolution,
            center,
        }
    }

    /// Checks the axes, ranges and resolution.
    pub fn validate(&self) -> Result<()> {
        if self.x == self.y {
            return Err(Error::invalid(
                "y",
                self.y.symbol(),
                format!("a parameter other than x = {}", self.x.symbol()),
            ));
        }
        for (field, (lo, hi)) in [("x_range", self.x_range), ("y_range", self.y_range)] {
            let ok = lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo;
            if !ok {
                return Err(Error::invalid(
                    field,
                    format!("{lo}:{hi}"),
                    "LO:HI with 0 < LO < HI (log axes)",
                ));
            }
        }
        if !(2..=MAX_RESOLUTION).contains(&self.resolution) {
            return Err(Error::invalid(
                "resolution",
                self.resolution,
                format!("a whole number from 2 to {MAX_RESOLUTION}"),
            ));
        }
        let third = MapAxis::third(self.x, self.y);
        let v = third.get(&self.center);
        if !(v.is_finite() && v >= 0.0) {
            return Err(Error::invalid(
                third.symbol(),
                v,
                "a finite value ≥ 0 for the fixed parameter",
            ));
        }
        Ok(())
    }
}

/// The capture requirement of docs/physics.md section 10 on a map: at each node the
/// worst capture window over `scenarios`, each against its own required time
/// `(1 + μ)·t_c`.
#[derive(Clone, Debug, PartialEq)]
pub struct MapCapture {
    /// The scenarios of the requirement (e.g. the problem's nominal and corners,
    /// [`crate::design::evaluate::corner_set`]), each with a grasp; their hands are
    /// replaced at every node.
    pub scenarios: Vec<Scenario>,
    /// The time margin `μ`.
    pub time_margin: f64,
}

impl MapCapture {
    /// The capture requirement of a design problem with a grasp: its nominal scenario and
    /// every corner of its uncertainty box (closing-time range included,
    /// [`crate::design::evaluate::corner_set`]) at its time margin; `None` without a
    /// grasp.
    pub fn of(problem: &DesignProblem) -> Option<MapCapture> {
        problem.nominal.grasp?;
        Some(MapCapture {
            scenarios: crate::design::evaluate::corner_set(problem),
            time_margin: problem
                .capture
                .map_or(crate::grasp::DEFAULT_TIME_MARGIN, |c| c.time_margin),
        })
    }
}

/// What the map is of: the nominal scenario (its hand is replaced), the margin, the
/// constraints to draw and a design to mark.
#[derive(Clone, Debug, PartialEq)]
pub struct MapInputs {
    /// The target and contact (the hand is replaced at every node).
    pub scenario: Scenario,
    /// Simulation settings of every node.
    pub settings: SimulationSettings,
    /// The margin `γ` of the margin contour.
    pub margin: f64,
    /// Constraints to draw as boundaries (`None` fields are not drawn).
    pub constraints: Constraints,
    /// Design bounds to draw.
    pub bounds: Option<HandBounds>,
    /// A design to mark (e.g. the recommended one).
    pub design: Option<Impedance>,
    /// With a grasp: the capture requirement to draw (its contour and failing side).
    pub capture: Option<MapCapture>,
}

/// One contour: polylines in data units.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Contour {
    /// The legend label.
    pub label: String,
    /// The colour, `#RRGGBB`.
    pub color: String,
    /// Polylines `(x, y)` in the axes' units.
    pub lines: Vec<Vec<(f64, f64)>>,
}

/// The computed map.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MapData {
    /// The slice.
    pub spec: MapSpec,
    /// Node values along x (log-spaced).
    pub x: Vec<f64>,
    /// Node values along y (log-spaced).
    pub y: Vec<f64>,
    /// First-contact `e_R` at node `(ix, iy)`, index `iy·nx + ix` (`None`: the first
    /// contact did not end or the simulation failed).
    pub e_r: Vec<Option<f64>>,
    /// Largest contact force of the run at each node, N.
    pub peak_force: Vec<Option<f64>>,
    /// Stroke of the run at each node, m (`None`: unbounded or failed).
    pub stroke: Vec<Option<f64>>,
    /// The margin's `e_R` limit, `−γ·e/(1 − γ + e)`.
    pub e_r_limit: f64,
    /// With [`MapInputs::capture`]: at each node the worst capture ratio over its
    /// scenarios, `min W/((1 + μ)·t_c)` (infinite when every window is open; `None`: a
    /// run failed); the requirement holds where it is at least 1. Empty without.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub capture_ratio: Vec<Option<f64>>,
    /// The contours drawn: matching, margin, the capture window (with a grasp), then the
    /// constraint boundaries.
    pub contours: Vec<Contour>,
}

/// The map's picture and its data.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MapFigure {
    /// The SVG, with the map as its first panel (its series are the contours).
    pub figure: Figure,
    /// The data.
    pub data: MapData,
}

/// A grid edge between two nodes: horizontal (`(i, j)`–`(i + 1, j)`) or vertical
/// (`(i, j)`–`(i, j + 1)`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Edge {
    H(usize, usize),
    V(usize, usize),
}

/// Marching squares on a node field (`None` nodes make their cells empty): polylines
/// of `field = level` in node-index coordinates, chained deterministically.
fn contour_lines(nx: usize, ny: usize, field: &[Option<f64>], level: f64) -> Vec<Vec<(f64, f64)>> {
    let v = |i: usize, j: usize| field[j * nx + i];
    let point = |e: Edge| -> (f64, f64) {
        let (a, b, base) = match e {
            Edge::H(i, j) => (v(i, j), v(i + 1, j), (i as f64, j as f64)),
            Edge::V(i, j) => (v(i, j), v(i, j + 1), (i as f64, j as f64)),
        };
        let (a, b) = (a.unwrap_or(level), b.unwrap_or(level));
        let t = if b != a {
            ((level - a) / (b - a)).clamp(0.0, 1.0)
        } else {
            0.5
        };
        match e {
            Edge::H(..) => (base.0 + t, base.1),
            Edge::V(..) => (base.0, base.1 + t),
        }
    };
    let mut segments: Vec<(Edge, Edge)> = Vec::new();
    for j in 0..ny.saturating_sub(1) {
        for i in 0..nx.saturating_sub(1) {
            let c = [v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j + 1)];
            if c.iter().any(|x| x.is_none_or(|x| !x.is_finite())) {
                continue;
            }
            let c = c.map(|x| x.unwrap_or(0.0));
            let hi = c.map(|x| x > level);
            let (bottom, right, top, left) = (
                Edge::H(i, j),
                Edge::V(i + 1, j),
                Edge::H(i, j + 1),
                Edge::V(i, j),
            );
            let cross = [
                (hi[0] != hi[1], bottom),
                (hi[1] != hi[2], right),
                (hi[2] != hi[3], top),
                (hi[3] != hi[0], left),
            ];
            let crossing: Vec<Edge> = cross.iter().filter(|c| c.0).map(|c| c.1).collect();
            match crossing.len() {
                2 => segments.push((crossing[0], crossing[1])),
                4 => {
                    // Saddle: cut off the corners whose side differs from the centre's.
                    let centre = c.iter().sum::<f64>() / 4.0 > level;
                    let corners = [(bottom, left), (bottom, right), (right, top), (top, left)];
                    for (k, pair) in corners.iter().enumerate() {
                        if hi[k] != centre {
                            segments.push(*pair);
                        }
                    }
                }
                _ => {}
            }
        }
    }
    // Chain the segments through their shared edges.
    let mut at: HashMap<Edge, Vec<usize>> = HashMap::new();
    for (k, (a, b)) in segments.iter().enumerate() {
        at.entry(*a).or_default().push(k);
        at.entry(*b).or_default().push(k);
    }
    let mut used = vec![false; segments.len()];
    let mut lines = Vec::new();
    let walk = |start: usize, from: Edge, used: &mut Vec<bool>| {
        let mut line = vec![point(from)];
        let mut k = start;
        let mut end = from;
        loop {
            used[k] = true;
            let (a, b) = segments[k];
            end = if a == end { b } else { a };
            line.push(point(end));
            match at
                .get(&end)
                .and_then(|ks| ks.iter().copied().find(|&n| !used[n]))
            {
                Some(n) => k = n,
                None => break,
            }
        }
        line
    };
    for k in 0..segments.len() {
        if used[k] {
            continue;
        }
        let (a, b) = segments[k];
        let open = |e: Edge| at.get(&e).is_some_and(|ks| ks.len() == 1);
        if open(a) {
            lines.push(walk(k, a, &mut used));
        } else if open(b) {
            lines.push(walk(k, b, &mut used));
        }
    }
    for k in 0..segments.len() {
        if !used[k] {
            let a = segments[k].0;
            lines.push(walk(k, a, &mut used));
        }
    }
    lines
}

/// Colour of an `e_R` value: blue where the target keeps pushing (`e_R < 0`), white at
/// matching, red where it bounces; grey where undefined.
pub fn e_r_color(e: Option<f64>) -> RGBColor {
    let lerp = |a: (f64, f64, f64), s: f64| {
        let c = |w: f64| (255.0 + (w - 255.0) * s).round().clamp(0.0, 255.0) as u8;
        RGBColor(c(a.0), c(a.1), c(a.2))
    };
    match e.filter(|e| e.is_finite()) {
        None => RGBColor(190, 190, 190),
        Some(e) if e <= 0.0 => lerp((33.0, 102.0, 172.0), (-e).min(1.0).powf(0.6)),
        Some(e) => lerp((178.0, 24.0, 43.0), e.min(1.0).powf(0.6)),
    }
}

struct Layer {
    label: String,
    color: &'static str,
    width: u32,
    field: Vec<Option<f64>>,
    level: f64,
}

/// Colour of the capture window contour and of the failing side's shade.
const CAPTURE_COLOR: &str = "#6A3D9A";
/// Opacity of the shade over the nodes that fail the capture requirement.
const CAPTURE_SHADE: f64 = 0.38;

/// The legend label of the capture window contour.
fn capture_label(c: &MapCapture) -> String {
    format!(
        "worst W = (1+μ)·t_c, μ = {}, {} case{}",
        num(c.time_margin),
        c.scenarios.len(),
        if c.scenarios.len() == 1 { "" } else { "s" }
    )
}

/// The legend label (its start) of the shaded side that fails the capture requirement.
pub const CAPTURE_FAILS: &str = "capture fails: W < (1+μ)·t_c";

/// The worst capture ratio `min W/((1 + μ)·t_c)` at one node (hand `hand`) over the
/// scenarios of `c`, an open window counting as infinite; `nominal`'s run `sim` is reused
/// for a scenario equal to it. `None` when a run fails.
fn capture_ratio(
    c: &MapCapture,
    nominal: &Scenario,
    sim: &crate::Simulation,
    hand: Impedance,
    settings: &SimulationSettings,
) -> Option<f64> {
    let mut worst = f64::INFINITY;
    for s in &c.scenarios {
        let owned;
        let run = if s.with_hand(hand) == nominal.with_hand(hand) {
            sim
        } else {
            owned = simulate(&s.with_hand(hand), settings).ok()?;
            &owned
        };
        let capture = run.capture?;
        let required = (1.0 + c.time_margin) * capture.grasp.closing_end();
        worst = worst.min(capture.window_or_infinite() / required);
    }
    Some(worst)
}

/// Computes and draws the design map.
pub fn design_map(
    inputs: &MapInputs,
    spec: &MapSpec,
    progress: Option<&dyn Progress>,
) -> Result<MapFigure> {
    spec.validate()?;
    inputs.scenario.validate()?;
    inputs.settings.validate()?;
    if !(0.0..1.0).contains(&inputs.margin) {
        return Err(Error::invalid(
            "margin",
            inputs.margin,
            "a number in [0, 1)",
        ));
    }
    if let Some(c) = &inputs.capture {
        if !(c.time_margin.is_finite() && c.time_margin >= 0.0) {
            return Err(Error::invalid(
                "time_margin",
                c.time_margin,
                "a finite number ≥ 0",
            ));
        }
        if c.scenarios.is_empty() || c.scenarios.iter().any(|s| s.grasp.is_none()) {
            return Err(Error::invalid(
                "capture.scenarios",
                c.scenarios.len(),
                "at least one scenario, each with a grasp",
            ));
        }
        for s in &c.scenarios {
            s.validate()?;
        }
    }
    let n = spec.resolution;
    let xa = Axis::log(spec.x_range.0, spec.x_range.1);
    let ya = Axis::log(spec.y_range.0, spec.y_range.1);
    let node = |a: &Axis, i: usize| a.at_fraction(i as f64 / (n - 1) as f64);
    let xs: Vec<f64> = (0..n).map(|i| node(&xa, i)).collect();
    let ys: Vec<f64> = (0..n).map(|j| node(&ya, j)).collect();
    let hand_at = |k: usize| {
        let mut h = spec.center;
        spec.x.set(&mut h, xs[k % n]);
        spec.y.set(&mut h, ys[k / n]);
        h
    };
    progress::stage(progress, "mapping", (n * n) as u64);
    type Node = (Option<f64>, Option<f64>, Option<f64>, Option<f64>);
    let results: Vec<Node> = (0..n * n)
        .into_par_iter()
        .map(|k| {
            let hand = hand_at(k);
            let s = inputs.scenario.with_hand(hand);
            let r = match simulate(&s, &inputs.settings) {
                Ok(sim) => (
                    sim.first_contact().e_r,
                    Some(
                        sim.contacts
                            .iter()
                            .map(|c| c.peak_force)
                            .fold(0.0, f64::max),
                    ),
                    sim.stroke,
                    inputs.capture.as_ref().and_then(|c| {
                        capture_ratio(c, &inputs.scenario, &sim, hand, &inputs.settings)
                    }),
                ),
                Err(_) => (None, None, None, None),
            };
            progress::advance(progress, 1);
            r
        })
        .collect();
    let e_r: Vec<Option<f64>> = results.iter().map(|r| r.0).collect();
    let peak_force: Vec<Option<f64>> = results.iter().map(|r| r.1).collect();
    let stroke: Vec<Option<f64>> = results.iter().map(|r| r.2).collect();
    let capture_ratio: Vec<Option<f64>> = match inputs.capture {
        Some(_) => results.iter().map(|r| r.3).collect(),
        None => Vec::new(),
    };
    let boundary = matching_boundary(&inputs.scenario.contact, inputs.scenario.target.mass);
    let e_r_limit = boundary.e_r_limit(inputs.margin);

    let ln_ratio = |v: Option<f64>, limit: f64| v.map(|v| (v.max(1e-300) / limit).ln());
    let mut layers = vec![Layer {
        label: "e_R = 0: matching boundary (m_v = m_t/e)".into(),
        color: "#000000",
        width: 3,
        field: e_r.clone(),
        level: 0.0,
    }];
    if inputs.margin > 0.0 {
        layers.push(Layer {
            label: format!(
                "e_R = {}: margin γ = {} (m_v = (1−γ)·m_t/e)",
                num(e_r_limit),
                num(inputs.margin)
            ),
            color: "#00A651",
            width: 3,
            field: e_r.clone(),
            level: e_r_limit,
        });
    }
    if let Some(cap) = &inputs.capture {
        layers.push(Layer {
            label: capture_label(cap),
            color: CAPTURE_COLOR,
            width: 3,
            // Open windows (an infinite ratio) count as far inside.
            field: capture_ratio
                .iter()
                .map(|v| {
                    v.map(|v| {
                        if v.is_finite() {
                            v.max(1e-300).ln()
                        } else {
                            700.0
                        }
                    })
                })
                .collect(),
            level: 0.0,
        });
    }
    let c = &inputs.constraints;
    if let Some(f) = c.max_peak_force {
        layers.push(Layer {
            label: format!("peak force = {} N (max_peak_force)", num(f)),
            color: "#FF7F0E",
            width: 2,
            field: peak_force.iter().map(|v| ln_ratio(*v, f)).collect(),
            level: 0.0,
        });
    }
    if let Some(s) = c.max_stroke {
        layers.push(Layer {
            label: format!("stroke = {} m (max_stroke)", num(s)),
            color: "#8C564B",
            width: 2,
            // Unbounded strokes count as beyond any limit.
            field: stroke
                .iter()
                .map(|v| Some(v.map_or(700.0, |v| (v.max(1e-300) / s).ln())))
                .collect(),
            level: 0.0,
        });
    }
    let hands: Vec<Impedance> = (0..n * n).map(hand_at).collect();
    if let Some(w) = c.max_natural_frequency {
        layers.push(Layer {
            label: format!(
                "natural frequency = {} rad/s (max_natural_frequency)",
                num(w)
            ),
            color: "#E377C2",
            width: 2,
            field: hands
                .iter()
                .map(|h| Some(0.5 * (h.stiffness.max(1e-300) / h.mass).ln() - w.ln()))
                .collect(),
            level: 0.0,
        });
    }
    if let Some(r) = c.damping_ratio_range {
        for (which, z, color) in [("lo", r.lo, "#17BECF"), ("hi", r.hi, "#0B6E79")] {
            layers.push(Layer {
                label: format!("damping ratio = {} (damping_ratio_range.{which})", num(z)),
                color,
                width: 2,
                field: hands
                    .iter()
                    .map(|h| {
                        let zeta = h.damping / (2.0 * (h.stiffness * h.mass).sqrt());
                        (zeta.is_finite() && zeta > 0.0).then(|| (zeta / z).ln())
                    })
                    .collect(),
                level: 0.0,
            });
        }
    }
    let to_data = |(fx, fy): (f64, f64)| {
        (
            xa.at_fraction(fx / (n - 1) as f64),
            ya.at_fraction(fy / (n - 1) as f64),
        )
    };
    let contours: Vec<Contour> = layers
        .iter()
        .map(|l| Contour {
            label: l.label.clone(),
            color: l.color.into(),
            lines: contour_lines(n, n, &l.field, l.level)
                .into_iter()
                .map(|line| line.into_iter().map(to_data).collect())
                .collect(),
        })
        .collect();
    let data = MapData {
        spec: *spec,
        x: xs,
        y: ys,
        e_r,
        peak_force,
        stroke,
        e_r_limit,
        capture_ratio,
        contours,
    };
    let figure = draw_map(inputs, &data, &layers, xa, ya)?;
    Ok(MapFigure { figure, data })
}

/// One legend entry of the map's legend strip.
struct Entry {
    label: String,
    color: RGBColor,
    kind: EntryKind,
}

/// How a legend entry is drawn.
#[derive(Clone, Copy, PartialEq, Eq)]
enum EntryKind {
    /// A line in the entry's colour.
    Line,
    /// The design's marker.
    Marker,
    /// A shaded box (the capture's failing side).
    Shade,
}

fn draw_map(
    inputs: &MapInputs,
    data: &MapData,
    layers: &[Layer],
    xa: Axis,
    ya: Axis,
) -> Result<Figure> {
    let spec = &data.spec;
    let n = spec.resolution;
    let third = MapAxis::third(spec.x, spec.y);
    let fixed = third.get(&spec.center);
    let s = &inputs.scenario;
    let mut title = format!(
        "Design map: e_R over ({}, {}) at {} = {} {}\nm_t = {} kg, v0 = {} m/s, k_c = {} N/m, d_c = {} N·s/m",
        spec.x.symbol(),
        spec.y.symbol(),
        third.symbol(),
        num(fixed),
        third.unit(),
        num(s.target.mass),
        num(s.target.approach_speed),
        num(s.contact.stiffness),
        num(s.contact.damping),
    );
    if let Some(b) = &inputs.bounds
        && !third.bound(b).contains(fixed)
    {
        title.push_str(&format!(" ({} outside its bounds)", third.symbol()));
    }
    if let Some(g) = inputs
        .capture
        .as_ref()
        .and_then(|c| s.grasp.or(c.scenarios.iter().find_map(|s| s.grasp)))
    {
        title.push_str(&format!(
            "; gripper t_l = {} s, t_g = {} s, D = {} m",
            num(g.latency),
            num(g.closing_time),
            num(g.capture_depth)
        ));
    }
    let mut entries: Vec<Entry> = layers
        .iter()
        .zip(&data.contours)
        .map(|(l, c)| Entry {
            label: if c.lines.is_empty() {
                format!("{} (not reached in the view)", l.label)
            } else {
                l.label.clone()
            },
            color: rgb(l.color),
            kind: EntryKind::Line,
        })
        .collect();
    if inputs.capture.is_some() {
        // Right after the capture window's contour.
        let at = entries
            .iter()
            .position(|e| e.label.starts_with("worst W"))
            .map_or(entries.len(), |i| i + 1);
        entries.insert(
            at,
            Entry {
                label: if data
                    .capture_ratio
                    .iter()
                    .any(|r| r.is_some_and(|r| r < 1.0))
                {
                    format!("{CAPTURE_FAILS} (shaded)")
                } else {
                    format!("{CAPTURE_FAILS} (nowhere in the view)")
                },
                color: rgb(CAPTURE_COLOR),
                kind: EntryKind::Shade,
            },
        );
    }
    let bounds_color = RGBColor(64, 64, 64);
    if let Some(b) = &inputs.bounds {
        let shown = [spec.x.bound(b), spec.y.bound(b)]
            .iter()
            .zip([&xa, &ya])
            .any(|(r, a)| {
                [r.lo, r.hi]
                    .iter()
                    .any(|v| (0.0..=1.0).contains(&a.fraction(*v)))
            });
        entries.push(Entry {
            label: if shown {
                "design bounds (hand_*_range)".into()
            } else {
                "design bounds (hand_*_range; outside the view)".into()
            },
            color: bounds_color,
            kind: EntryKind::Line,
        });
    }
    if let Some(d) = &inputs.design {
        let inside = (0.0..=1.0).contains(&xa.fraction(spec.x.get(d)))
            && (0.0..=1.0).contains(&ya.fraction(spec.y.get(d)));
        entries.push(Entry {
            label: format!(
                "design (m_i, d_i, k_i) = ({} kg, {} N·s/m, {} N/m){}",
                num(d.mass),
                num(d.damping),
                num(d.stiffness),
                if inside { "" } else { ", outside the view" }
            ),
            color: RGBColor(0, 0, 0),
            kind: EntryKind::Marker,
        });
    }
    let rows = entries.len().div_ceil(2);
    let legend_h = 16 + 22 * rows as u32;
    let (width, map_h) = (1000u32, 700u32);
    let height = map_h + legend_h + 60;
    let mut svg = String::new();
    let panel;
    {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let mut body = root.clone();
        for line in title.lines() {
            body = body.titled(line, (FONT, 16)).map_err(plot_error)?;
        }
        let (top, legend_area) = body.split_vertically(map_h);
        let (map_area, bar_area) = top.split_horizontally(width - 130);
        let x_label = spec.x.description();
        let y_label = spec.y.description();
        let mut chart = chart_on(&map_area, "", &x_label, &y_label, xa, ya)?;
        let (px, py) = pixel_mapping(&chart, xa, ya);
        // Heat map: one cell per node, edges halfway (in log space) to the neighbours.
        let edge = |a: &Axis, i: f64| a.at_fraction(((i - 0.5) / (n - 1) as f64).clamp(0.0, 1.0));
        let cells = (0..n * n).map(|k| {
            let (i, j) = ((k % n) as f64, (k / n) as f64);
            Rectangle::new(
                [
                    (edge(&xa, i), edge(&ya, j)),
                    (edge(&xa, i + 1.0), edge(&ya, j + 1.0)),
                ],
                e_r_color(data.e_r[k]).filled(),
            )
        });
        chart.draw_series(cells).map_err(plot_error)?;
        if inputs.capture.is_some() {
            // The failing side of the capture requirement, shaded over its cells.
            let shade = rgb(CAPTURE_COLOR).mix(CAPTURE_SHADE).filled();
            let failing = (0..n * n)
                .filter(|&k| data.capture_ratio[k].is_some_and(|r| r < 1.0))
                .map(|k| {
                    let (i, j) = ((k % n) as f64, (k / n) as f64);
                    Rectangle::new(
                        [
                            (edge(&xa, i), edge(&ya, j)),
                            (edge(&xa, i + 1.0), edge(&ya, j + 1.0)),
                        ],
                        shade,
                    )
                });
            chart.draw_series(failing).map_err(plot_error)?;
        }
        // Redraw the frame over the cells.
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![
                    (xa.lo, ya.lo),
                    (xa.hi, ya.lo),
                    (xa.hi, ya.hi),
                    (xa.lo, ya.hi),
                    (xa.lo, ya.lo),
                ],
                RGBColor(120, 120, 120).stroke_width(1),
            )))
            .map_err(plot_error)?;
        let mut series = Vec::new();
        for (l, c) in layers.iter().zip(&data.contours) {
            let color = rgb(l.color);
            for line in &c.lines {
                chart
                    .draw_series(LineSeries::new(
                        line.iter().copied(),
                        color.stroke_width(l.width),
                    ))
                    .map_err(plot_error)?;
            }
            series.push(Series {
                label: c.label.clone(),
                color: c.color.clone(),
                segments: c.lines.clone(),
            });
        }
        if let Some(b) = &inputs.bounds {
            let (bx, by) = (spec.x.bound(b), spec.y.bound(b));
            let within = |a: &Axis, v: f64| (0.0..=1.0).contains(&a.fraction(v));
            let clip = |a: &Axis, lo: f64, hi: f64| (lo.max(a.lo), hi.min(a.hi));
            let mut edges = Vec::new();
            let (ylo, yhi) = clip(&ya, by.lo, by.hi);
            let (xlo, xhi) = clip(&xa, bx.lo, bx.hi);
            for xv in [bx.lo, bx.hi] {
                if within(&xa, xv) && ylo < yhi {
                    edges.push(vec![(xv, ylo), (xv, yhi)]);
                }
            }
            for yv in [by.lo, by.hi] {
                if within(&ya, yv) && xlo < xhi {
                    edges.push(vec![(xlo, yv), (xhi, yv)]);
                }
            }
            for e in &edges {
                chart
                    .draw_series(DashedLineSeries::new(
                        e.iter().copied(),
                        10,
                        6,
                        bounds_color.stroke_width(2),
                    ))
                    .map_err(plot_error)?;
            }
            series.push(Series {
                label: "design bounds (hand_*_range)".into(),
                color: "#404040".into(),
                segments: edges,
            });
        }
        if let Some(d) = &inputs.design {
            let p = (spec.x.get(d), spec.y.get(d));
            chart
                .draw_series([
                    Circle::new(p, 8, WHITE.filled()),
                    Circle::new(p, 8, BLACK.stroke_width(2)),
                ])
                .map_err(plot_error)?;
            chart
                .draw_series(std::iter::once(Cross::new(p, 5, BLACK.stroke_width(2))))
                .map_err(plot_error)?;
        }
        panel = Panel {
            title: String::new(),
            x_label,
            y_label,
            x: xa,
            y: ya,
            pixel_x: px,
            pixel_y: py,
            series,
            references: Vec::new(),
            bands: Vec::new(),
            markers: Vec::new(),
        };
        draw_colorbar(&bar_area)?;
        // Legend strip: two columns.
        let col_w = (width / 2) as i32;
        for (k, e) in entries.iter().enumerate() {
            let x0 = 20 + (k % 2) as i32 * col_w;
            let y0 = 14 + (k / 2) as i32 * 22;
            if e.kind == EntryKind::Shade {
                legend_area
                    .draw(&Rectangle::new(
                        [(x0, y0 - 7), (x0 + 26, y0 + 7)],
                        e.color.mix(CAPTURE_SHADE).filled(),
                    ))
                    .map_err(plot_error)?;
            } else if e.kind == EntryKind::Marker {
                legend_area
                    .draw(&Circle::new((x0 + 12, y0), 7, WHITE.filled()))
                    .map_err(plot_error)?;
                legend_area
                    .draw(&Circle::new((x0 + 12, y0), 7, BLACK.stroke_width(2)))
                    .map_err(plot_error)?;
            } else {
                legend_area
                    .draw(&PathElement::new(
                        vec![(x0, y0), (x0 + 26, y0)],
                        e.color.stroke_width(3),
                    ))
                    .map_err(plot_error)?;
            }
            legend_area
                .draw(&Text::new(
                    e.label.clone(),
                    (x0 + 34, y0 - 7),
                    (FONT, 14).into_font().color(&BLACK),
                ))
                .map_err(plot_error)?;
        }
        root.present().map_err(plot_error)?;
    }
    Ok(Figure {
        svg,
        panels: vec![panel],
    })
}

/// The colour scale of `e_R`, from −1 (blue, the target keeps pushing) to 1 (red, bounce),
/// drawn in pixels beside the map.
fn draw_colorbar(area: &DrawingArea<SVGBackend, plotters::coord::Shift>) -> Result<()> {
    let (top, bottom, x0, x1) = (24, 640, 20, 44);
    let steps = 80;
    let y_of = |e: f64| bottom - ((e + 1.0) / 2.0 * f64::from(bottom - top)).round() as i32;
    for k in 0..steps {
        let lo = -1.0 + 2.0 * k as f64 / steps as f64;
        let hi = -1.0 + 2.0 * (k + 1) as f64 / steps as f64;
        area.draw(&Rectangle::new(
            [(x0, y_of(hi)), (x1, y_of(lo))],
            e_r_color(Some(0.5 * (lo + hi))).filled(),
        ))
        .map_err(plot_error)?;
    }
    area.draw(&Rectangle::new(
        [(x0, top), (x1, bottom)],
        RGBColor(120, 120, 120).stroke_width(1),
    ))
    .map_err(plot_error)?;
    let style = (FONT, 13).into_font().color(&BLACK);
    for k in 0..=8 {
        let e = -1.0 + 0.25 * k as f64;
        let y = y_of(e);
        area.draw(&PathElement::new(
            vec![(x1, y), (x1 + 5, y)],
            BLACK.stroke_width(1),
        ))
        .map_err(plot_error)?;
        area.draw(&Text::new(
            if e == 0.0 {
                "0".to_string()
            } else {
                format!("{e:.2}")
            },
            (x1 + 8, y - 7),
            style.clone(),
        ))
        .map_err(plot_error)?;
    }
    area.draw(&Text::new("e_R [–]", (x0 - 4, top - 20), style))
        .map_err(plot_error)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn contour_of_a_plane_is_one_straight_line() {
        let n = 5;
        let field: Vec<Option<f64>> = (0..n * n).map(|k| Some((k % n) as f64 - 1.5)).collect();
        let lines = contour_lines(n, n, &field, 0.0);
        assert_eq!(lines.len(), 1, "{lines:?}");
        assert_eq!(lines[0].len(), n);
        assert!(lines[0].iter().all(|p| (p.0 - 1.5).abs() < 1e-12));
    }

    #[test]
    fn contour_of_a_bump_is_closed() {
        let n = 9;
        let field: Vec<Option<f64>> = (0..n * n)
            .map(|k| {
                let (x, y) = ((k % n) as f64 - 4.0, (k / n) as f64 - 4.0);
                Some(4.0 - (x * x + y * y).sqrt())
            })
            .collect();
        let lines = contour_lines(n, n, &field, 1.5);
        assert_eq!(lines.len(), 1);
        let l = &lines[0];
        assert_eq!(l.first(), l.last());
    }
}
