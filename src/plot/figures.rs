//! The line figures: a run's trace and the paper's Figs. 5, 6, 9 and 10.

use super::{
    Axis, Band, Figure, LegendAt, Marker, PALETTE, Panel, Reference, Series, num, render_stack,
};
use crate::capture::{Capture, Miss};
use crate::error::{Error, Result};
use crate::model::{Scenario, State};
use crate::numerics::oscillator_propagator;
use crate::simulation::{
    EngineKind, Simulation, SimulationSettings, StopReason, TraceRow, simulate,
};
use crate::sweep::{SweepParam, SweepSpec, sweep};

/// The paper's Fig. 5 magnifications `A` of `[m_i d_i k_i]`.
pub const DEFAULT_FIG5_VALUES: [f64; 5] = [0.5, 1.0, 3.0, 5.0, 10.0];
/// Default first `A` of Fig. 6.
pub const FIG6_FROM: f64 = 0.1;
/// Default last `A` of Fig. 6.
pub const FIG6_TO: f64 = 10.0;
/// Default number of `A` values of Fig. 6 (a step of 0.1).
pub const FIG6_STEPS: usize = 100;

/// Time buckets per plotted series: each keeps its first, smallest, largest and last
/// sample, so that short contacts keep their peaks however long the run.
const BUCKETS: usize = 700;
/// Samples per shortest contact before decimation.
const SAMPLES_PER_CONTACT: f64 = 40.0;
/// Samples over the plotted window before decimation (at least).
const SAMPLES_PER_WINDOW: f64 = 4000.0;
/// Trace rows computed at most (over the whole run).
const MAX_ROWS: f64 = 400_000.0;

fn check_window(until: Option<f64>) -> Result<()> {
    if let Some(u) = until
        && !(u.is_finite() && u > 0.0)
    {
        return Err(Error::invalid(
            "until",
            u,
            "a finite time > 0 s (the end of the plotted window)",
        ));
    }
    Ok(())
}

/// A quarter past the end of the last contact of any of `sims` (their whole runs when
/// shorter).
fn default_window<'a>(sims: impl IntoIterator<Item = &'a Simulation>) -> f64 {
    sims.into_iter()
        .map(|r| {
            let last = r
                .contacts
                .iter()
                .map(|c| c.end.unwrap_or(r.final_time))
                .fold(0.0, f64::max);
            (1.25 * last).min(r.final_time)
        })
        .fold(0.0, f64::max)
}

/// How far the default window of a trace with a grasp stretches to show `W`: up to this
/// factor of the window that shows the contacts and the closing (a window much longer
/// than the closing would squash both).
const WINDOW_REACH: f64 = 3.0;

/// The plotted window of a run: `until` (default: a quarter past its last contact and,
/// with a grasp, 15 % past the closing `t_c` and past the capture window `W` when that is
/// at most [`WINDOW_REACH`] times further), at most the run's end; a given `until` past
/// the end of a run that separated shows its free motion after it. (A run that ended
/// otherwise is shown whole, and its title says so.)
fn window(sim: &Simulation, until: Option<f64>) -> f64 {
    if let Some(w) = until.filter(|_| sim.stop_reason == StopReason::Separated) {
        return w;
    }
    until
        .unwrap_or_else(|| {
            let w = default_window([sim]);
            match &sim.capture {
                Some(c) => {
                    let base = w.max(1.15 * c.grasp.closing_end());
                    match c.window {
                        Ok(t) if t <= WINDOW_REACH * base => base.max(1.15 * t),
                        _ => base,
                    }
                }
                None => w,
            }
        })
        .min(plot_end(sim))
}

/// The latest time a trace shows: the run's end; with a grasp, after a final separation,
/// also 15 % past `t_c` and `W`, the free motion that the run followed to find them
/// ([`free_tail`]).
fn plot_end(sim: &Simulation) -> f64 {
    match &sim.capture {
        Some(c) if sim.stop_reason == StopReason::Separated => {
            let end = c
                .window
                .map_or(c.grasp.closing_end(), |w| w.max(c.grasp.closing_end()));
            sim.final_time.max(1.15 * end)
        }
        _ => sim.final_time,
    }
}

/// The free motion after the final separation of `sim`, from its end to `until`: the
/// target at its final velocity, the hand relaxing as its oscillator
/// `m_i·ẍ + d_i·ẋ + k_i·x = 0` in the equilibrium point's frame (docs/physics.md
/// section 1), [`SAMPLES_PER_WINDOW`] rows.
fn free_tail(sim: &Simulation, until: f64) -> Vec<TraceRow> {
    let (h, u, x, t0) = (
        sim.scenario.hand,
        sim.scenario.equilibrium_velocity,
        sim.final_state,
        sim.final_time,
    );
    if until.is_nan() || until <= t0 {
        return Vec::new();
    }
    let n = SAMPLES_PER_WINDOW as usize;
    (1..=n)
        .map(|i| {
            let t = if i == n {
                until
            } else {
                t0 + (until - t0) * i as f64 / n as f64
            };
            let tau = t - t0;
            let p = oscillator_propagator(h.mass, h.damping, h.stiffness, tau);
            let state = State::new(
                p[0][0] * x[0] + p[0][1] * x[2],
                x[1] + x[3] * tau,
                p[1][0] * x[0] + p[1][1] * x[2],
                x[3],
            );
            TraceRow::at(t, &state, u, 0.0, false)
        })
        .collect()
}

/// The trace of `sim` over `[0, until]` from [`Simulation::trace`], sampled finely enough
/// for its shortest contact.
fn rows(sim: &Simulation, until: f64) -> Result<Vec<TraceRow>> {
    rows_by(sim, until, |step| sim.trace(step))
}

/// [`rows`] with the trace of any engine (`trace(step)`).
fn rows_by(
    sim: &Simulation,
    until: f64,
    trace: impl Fn(f64) -> Result<Vec<TraceRow>>,
) -> Result<Vec<TraceRow>> {
    let shortest = sim
        .contacts
        .iter()
        .filter(|c| c.start <= until)
        .filter_map(|c| c.duration)
        .filter(|d| *d > 0.0)
        .fold(f64::INFINITY, f64::min);
    let mut step = (until / SAMPLES_PER_WINDOW).min(shortest / SAMPLES_PER_CONTACT);
    step = step.max(until.max(sim.final_time) / MAX_ROWS);
    if !(step.is_finite() && step > 0.0) {
        step = sim.final_time.max(1e-9) / SAMPLES_PER_WINDOW;
    }
    let mut rows = trace(step)?;
    rows.retain(|r| r.t <= until * (1.0 + 1e-12));
    Ok(rows)
}

/// Keeps, in each of [`BUCKETS`] time buckets over `[0, until]`, the first, smallest,
/// largest and last point, in time order.
fn decimate(points: &[(f64, f64)], until: f64) -> Vec<(f64, f64)> {
    if points.len() <= 4 * BUCKETS {
        return points.to_vec();
    }
    let mut keep = vec![false; points.len()];
    let bucket = |t: f64| ((t / until * BUCKETS as f64) as usize).min(BUCKETS - 1);
    let mut start = 0;
    while start < points.len() {
        let b = bucket(points[start].0);
        let mut end = start;
        let (mut lo, mut hi) = (start, start);
        while end < points.len() && bucket(points[end].0) == b {
            if points[end].1 < points[lo].1 {
                lo = end;
            }
            if points[end].1 > points[hi].1 {
                hi = end;
            }
            end += 1;
        }
        for i in [start, lo, hi, end - 1] {
            keep[i] = true;
        }
        start = end;
    }
    points
        .iter()
        .zip(keep)
        .filter_map(|(p, k)| k.then_some(*p))
        .collect()
}

fn series_of(
    label: &str,
    color: &str,
    rows: &[TraceRow],
    until: f64,
    f: fn(&TraceRow) -> f64,
) -> Series {
    let pts: Vec<(f64, f64)> = rows.iter().map(|r| (r.t, f(r))).collect();
    Series {
        label: label.into(),
        color: color.into(),
        segments: vec![decimate(&pts, until)],
    }
}

fn panel(title: &str, x_label: &str, y_label: &str, x: Axis, series: Vec<Series>) -> Panel {
    let y = Axis::fit(series.iter().flat_map(|s| s.points().map(|p| p.1)));
    Panel {
        title: title.into(),
        x_label: x_label.into(),
        y_label: y_label.into(),
        x,
        y,
        pixel_x: (0, 0),
        pixel_y: (0, 0),
        series,
        references: Vec::new(),
        bands: Vec::new(),
        markers: Vec::new(),
    }
}

fn scenario_caption(s: &Scenario) -> String {
    format!(
        "m_t = {} kg, v0 = {} m/s, k_c = {} N/m, d_c = {} N·s/m, {} rule",
        num(s.target.mass),
        num(s.target.approach_speed),
        num(s.contact.stiffness),
        num(s.contact.damping),
        s.contact.separation.as_str()
    )
}

fn hand_caption(s: &Scenario) -> String {
    format!(
        "m_i = {} kg, d_i = {} N·s/m, k_i = {} N/m",
        num(s.hand.mass),
        num(s.hand.damping),
        num(s.hand.stiffness)
    )
}

/// The trace of a run: hand and target position, velocity and contact force over
/// `[0, until]` (default: a quarter past the end of the last contact, so every contact
/// is shown; at most the whole run), one panel each, from
/// [`Simulation::trace`]. Positions and velocities are in the approach frame.
///
/// With a grasp ([`Simulation::capture`], docs/physics.md section 10) the default window
/// also reaches 15 % past the closing `t_c`, and past the capture window `W` when that
/// is at most 3 times further, every panel shades
/// the closing `[t_l, t_c]` ([`GRIPPER_CLOSING`]), and a fourth panel draws the gap
/// `g = max(x_h − x_t, 0)` of the motion without the fingers against the capture depth
/// `D`, with `W` marked where the gap first exceeds it.
///
/// A realized run ([`crate::realize`], docs/physics.md section 11) is traced by its own
/// engine, its free motion after a final separation too, and the velocity panel draws
/// the commanded hand velocity `v_c` beside the hand's.
pub fn trace(sim: &Simulation, until: Option<f64>) -> Result<Figure> {
    check_window(until)?;
    let mut w = window(sim, until);
    let realized = sim.engine() == EngineKind::Sampled;
    // A realized trace draws every sample (the command's steps): a window of at most
    // MAX_ROWS / 2 control periods. The default window is cut there (the title says how
    // far it shows); a given `until` beyond it is refused.
    let period = sim.scenario.controller.map_or(0.0, |c| c.period());
    if realized && until.is_none() {
        w = w.min(MAX_ROWS / 2.0 * period);
    }
    let rows = if realized {
        if w / period > MAX_ROWS / 2.0 {
            return Err(Error::invalid(
                "until",
                crate::error::number(w),
                format!(
                    "at most {} s for a realized trace, which draws each of its samples: {} \
                     control periods at most",
                    crate::error::number(MAX_ROWS / 2.0 * period),
                    MAX_ROWS / 2.0
                ),
            ));
        }
        rows_by(sim, w, |step| sim.realized_trace(step, w))?
    } else {
        let mut rows = rows(sim, w.min(sim.final_time))?;
        if w > sim.final_time {
            rows.extend(free_tail(sim, w));
        }
        rows
    };
    trace_figure(sim, w, &rows)
}

/// Label of the commanded hand velocity in a realized trace's velocity panel.
pub const COMMANDED_VELOCITY: &str = "commanded v_c";

/// The servo of a controller, for a caption.
fn servo_caption(c: &crate::Controller) -> String {
    match c.servo {
        Some(sv) => format!(
            "servo {} rad/s, arm {} kg",
            num(sv.bandwidth),
            num(sv.arm_mass)
        ),
        None => "ideal servo".into(),
    }
}

/// Legend label (its start) of the shaded closing interval of a trace with a grasp.
pub const GRIPPER_CLOSING: &str = "gripper closing";
/// Title of the gap panel of a trace with a grasp.
pub const GAP_PANEL: &str = "Gap to the hand face (motion without the fingers)";
/// Colour of the closing band.
const BAND_COLOR: &str = "#FF7F0E";
/// Colour of the gap series.
const GAP_COLOR: &str = "#2CA02C";
/// Colour of the capture window marker.
const WINDOW_COLOR: &str = "#8C564B";

/// The third title line of a trace with a grasp: the gripper and the outcome.
fn capture_caption(c: &Capture) -> String {
    let g = &c.grasp;
    let tc = g.closing_end();
    let window = match c.window {
        Ok(w) => format!("W = {} s", num(w)),
        Err(open) => format!("W open ({})", open.reason()),
    };
    let outcome = match c.miss {
        None => "captured".to_string(),
        Some(Miss::Escaped) => "missed: the target escaped before t_c".to_string(),
        Some(Miss::TooFast) => format!(
            "missed: |δ̇(t_c)| = {} m/s over max_catch_speed",
            c.relative_speed_at_closure.map_or("–".into(), num)
        ),
        Some(Miss::RunEnded) => "the run ended before t_c".to_string(),
    };
    format!(
        "gripper t_l = {} s, t_g = {} s, t_c = {} s, D = {} m; {window}: {outcome}",
        num(g.latency),
        num(g.closing_time),
        num(tc),
        num(g.capture_depth)
    )
}

/// The closing `[t_l, t_c]` as a band.
fn closing_band(c: &Capture) -> Band {
    let g = &c.grasp;
    Band {
        label: format!(
            "{GRIPPER_CLOSING} t_l = {} s to t_c = {} s",
            num(g.latency),
            num(g.closing_end())
        ),
        color: BAND_COLOR.into(),
        from: g.latency,
        to: g.closing_end(),
    }
}

/// The gap panel: `g = max(x_h − x_t, 0)` against `D`, `W` marked when it is shown.
fn gap_panel(c: &Capture, x: Axis, rows: &[TraceRow], w: f64) -> Panel {
    let d = c.grasp.capture_depth;
    let gap = series_of("gap g = max(x_h − x_t, 0)", GAP_COLOR, rows, w, |r| {
        (r.x_h - r.x_t).max(0.0)
    });
    // Room above D for the legend.
    let y = Axis::fit(gap.points().map(|p| p.1).chain([0.0, 1.5 * d]));
    let mut p = panel(GAP_PANEL, "time t [s]", "gap g [m]", x, vec![gap]);
    p.y = y;
    let beyond = match c.window {
        Ok(t) if t > x.hi => format!(" (W = {} s, after the plotted window)", num(t)),
        Ok(_) => String::new(),
        Err(_) => " (W open: the gap stays within D)".into(),
    };
    p.references.push(Reference {
        label: format!("capture depth D = {} m{beyond}", num(d)),
        color: "#000000".into(),
        y: d,
    });
    if let Ok(t) = c.window
        && t <= x.hi
    {
        p.markers.push(Marker {
            label: format!("capture window W = {} s (g > D)", num(t)),
            color: WINDOW_COLOR.into(),
            x: t,
            y: Some(d),
        });
    }
    p
}

fn trace_figure(sim: &Simulation, w: f64, rows: &[TraceRow]) -> Result<Figure> {
    let rows = rows.to_vec();
    let x = Axis::linear(0.0, w);
    let t = "time t [s]";
    let [c_hand, c_target, c_force] = [PALETTE[0], PALETTE[1], PALETTE[3]];
    let first = sim.first_contact();
    // The controller's caption only on the realized run: an ideal run of a scenario with
    // a controller is the ideal impedance's.
    let controller = (sim.scenario.controller).filter(|_| sim.engine() == EngineKind::Sampled);
    let realized = controller.map_or(String::new(), |c| {
        format!(
            "\nrealized hand: {} Hz, delay {}, phase {}, {}",
            num(c.rate),
            c.delay,
            num(c.phase),
            servo_caption(&c)
        )
    });
    let title = format!(
        "Capture trace: {}\n{}{realized}\n{} contact{}, first e_R = {}; {}",
        hand_caption(&sim.scenario),
        scenario_caption(&crate::simulation::linear_stand_in(&sim.scenario)?.0),
        sim.contacts.len(),
        if sim.contacts.len() == 1 { "" } else { "s" },
        first.e_r.map_or("undefined".into(), num),
        if w < sim.final_time {
            format!(
                "shown to t = {} s of a {} s run",
                num(w),
                num(sim.final_time)
            )
        } else if w > sim.final_time {
            format!(
                "the whole {} s run, then its free motion to t = {} s",
                num(sim.final_time),
                num(w)
            )
        } else {
            format!(
                "the whole {} s run{}",
                num(sim.final_time),
                match sim.stop_reason {
                    StopReason::AtRest => " (it ended at rest in contact)",
                    StopReason::Horizon => " (it ended at its horizon)",
                    StopReason::MaxContacts => " (it ended at the contact bound)",
                    StopReason::Unstable => " (an unstable loop: to its first contact's end)",
                    StopReason::Separated => "",
                }
            )
        }
    );
    let mut panels = vec![
        (
            panel(
                "Position (approach frame)",
                t,
                "position [m]",
                x,
                vec![
                    series_of("hand x_h", c_hand, &rows, w, |r| r.x_h),
                    series_of("target x_t", c_target, &rows, w, |r| r.x_t),
                ],
            ),
            LegendAt::UpperLeft,
        ),
        (
            panel(
                "Velocity",
                t,
                "velocity [m/s]",
                x,
                [
                    series_of("hand v_h", c_hand, &rows, w, |r| r.v_h),
                    series_of("target v_t", c_target, &rows, w, |r| r.v_t),
                ]
                .into_iter()
                .chain(rows.iter().any(|r| r.v_c.is_some()).then(|| {
                    series_of(COMMANDED_VELOCITY, PALETTE[2], &rows, w, |r| {
                        r.v_c.unwrap_or(f64::NAN)
                    })
                }))
                .collect(),
            ),
            LegendAt::UpperRight,
        ),
        (
            panel(
                "Contact force",
                t,
                "force F [N]",
                x,
                vec![series_of("contact force F", c_force, &rows, w, |r| r.force)],
            ),
            LegendAt::UpperRight,
        ),
    ];
    let Some(c) = &sim.capture else {
        return render_stack(1000, 1000, &title, panels);
    };
    for (p, _) in &mut panels {
        p.bands.push(closing_band(c));
    }
    let mut gap = gap_panel(c, x, &rows, w);
    gap.bands.push(closing_band(c));
    panels.push((gap, LegendAt::UpperLeft));
    let title = format!("{title}\n{}", capture_caption(c));
    render_stack(1000, 1320, &title, panels)
}

/// The paper's Fig. 5: the target velocity over time for hands `A·[m_i d_i k_i]` of the
/// base scenario, one series per `A` of `values`, over `[0, until]` (default: a quarter
/// past the last contact of any run, at most the longest run). A run that ended before the window's end is
/// continued at its final (free-flight) velocity.
pub fn fig5(
    base: &Scenario,
    settings: &SimulationSettings,
    values: &[f64],
    until: Option<f64>,
) -> Result<Figure> {
    check_window(until)?;
    if values.is_empty() || values.len() > PALETTE.len() {
        return Err(Error::invalid(
            "values",
            values.len(),
            format!("1 to {} magnifications A", PALETTE.len()),
        ));
    }
    let mut runs = Vec::new();
    for &a in values {
        if !(a.is_finite() && a > 0.0) {
            return Err(Error::invalid("values", a, "magnifications A > 0"));
        }
        let s = base.with_hand(base.hand.scaled(a));
        runs.push((a, simulate(&s, settings)?));
    }
    let w = until.unwrap_or_else(|| default_window(runs.iter().map(|(_, r)| r)));
    let mut series = Vec::new();
    for (i, (a, sim)) in runs.iter().enumerate() {
        let end = sim.final_time.min(w);
        let mut pts: Vec<(f64, f64)> = rows(sim, end)?.iter().map(|r| (r.t, r.v_t)).collect();
        let settled = matches!(sim.stop_reason, StopReason::Separated | StopReason::AtRest);
        if sim.final_time < w && settled {
            pts.push((w, sim.final_target_velocity()));
        }
        series.push(Series {
            label: format!(
                "A = {} (e_R = {})",
                num(*a),
                sim.first_contact().e_r.map_or("undefined".into(), num)
            ),
            color: PALETTE[i].into(),
            segments: vec![decimate(&pts, w)],
        });
    }
    let p = panel(
        "",
        "time t [s]",
        "target velocity v_t [m/s]",
        Axis::linear(0.0, w),
        series,
    );
    let title = format!(
        "Fig. 5: target velocity for [m_i d_i k_i] = A·[{} {} {}]\n{}",
        num(base.hand.mass),
        num(base.hand.damping),
        num(base.hand.stiffness),
        scenario_caption(base)
    );
    render_stack(1000, 620, &title, vec![(p, LegendAt::UpperRight)])
}

/// Most points of one curve of Figs. 6, 9 and 10 (`--steps`): two per pixel of the
/// 1000-pixel-wide picture. More draw nothing new and cost a run each (Fig. 6 runs four
/// curves: 100000 steps took minutes).
pub const MAX_FIGURE_STEPS: usize = 2000;

/// Refuses more steps than a figure can show.
fn check_figure_steps(steps: usize) -> Result<()> {
    if steps == 0 || steps > MAX_FIGURE_STEPS {
        return Err(Error::invalid(
            "steps",
            steps,
            format!(
                "a whole number from 1 to {MAX_FIGURE_STEPS} (a figure shows no more points \
                 per curve; sweep --csv tabulates up to 100000)"
            ),
        ));
    }
    Ok(())
}

/// The paper's Fig. 6: first-contact `e_R` against the magnification `A` (from `from` to
/// `to` in `steps` even steps) of `m_i`, `d_i`, `k_i` alone and of all three, by
/// [`crate::sweep::sweep`]. Series in that order; undefined `e_R` breaks a line.
pub fn fig6(
    base: &Scenario,
    settings: &SimulationSettings,
    from: f64,
    to: f64,
    steps: usize,
) -> Result<Figure> {
    let params = [
        (SweepParam::Mi, "m_i scaled"),
        (SweepParam::Di, "d_i scaled"),
        (SweepParam::Ki, "k_i scaled"),
        (SweepParam::All, "all three scaled"),
    ];
    check_figure_steps(steps)?;
    let mut series = Vec::new();
    for (i, (param, label)) in params.iter().enumerate() {
        let spec = SweepSpec {
            param: *param,
            from,
            to,
            steps,
            scale: true,
        };
        let report = sweep(base, settings, &spec)?;
        series.push(Series::from_optional(
            *label,
            PALETTE[i],
            report.rows.iter().map(|r| (r.value, r.e_r)),
        ));
    }
    let mut p = panel(
        "",
        "magnification A [–]",
        "restitution of impedance e_R [–]",
        Axis::linear(from, to),
        series,
    );
    p.y = Axis::fit(
        p.series
            .iter()
            .flat_map(|s| s.points().map(|q| q.1))
            .chain([0.0]),
    );
    p.references.push(Reference {
        label: "e_R = 0 (impedance matching)".into(),
        color: "#000000".into(),
        y: 0.0,
    });
    let title = format!(
        "Fig. 6: e_R against A, base [m_i d_i k_i] = [{} {} {}]\n{}",
        num(base.hand.mass),
        num(base.hand.damping),
        num(base.hand.stiffness),
        scenario_caption(base)
    );
    render_stack(1000, 620, &title, vec![(p, LegendAt::LowerRight)])
}

/// The paper's Figs. 9 and 10: the simulated `m_v` (Eq. 11 inverted) and the impulse-
/// (Eq. 14) and energy-based (Eq. 17) predictions against `d_i` (from `from` to `to` in
/// `steps` even steps), by [`crate::sweep::sweep`]. `name` heads the title (e.g.
/// `Fig. 9`). Undefined values break a line.
pub fn virtual_mass_figure(
    base: &Scenario,
    settings: &SimulationSettings,
    from: f64,
    to: f64,
    steps: usize,
    name: &str,
) -> Result<Figure> {
    check_figure_steps(steps)?;
    let spec = SweepSpec {
        param: SweepParam::Di,
        from,
        to,
        steps,
        scale: false,
    };
    let report = sweep(base, settings, &spec)?;
    let rows = &report.rows;
    let series = vec![
        Series::from_optional(
            "simulated m_v (Eq. 11)",
            PALETTE[0],
            rows.iter().map(|r| (r.value, r.virtual_mass.simulated)),
        ),
        Series::from_optional(
            "impulse-based prediction (Eq. 14)",
            PALETTE[1],
            rows.iter().map(|r| (r.value, r.prediction.impulse)),
        ),
        Series::from_optional(
            "energy-based prediction (Eq. 17)",
            PALETTE[2],
            rows.iter().map(|r| (r.value, r.prediction.energy)),
        ),
    ];
    let p = panel(
        "",
        "hand damping d_i [N·s/m]",
        "virtual mass m_v [kg]",
        Axis::linear(from, to),
        series,
    );
    let title = format!(
        "{name}: virtual mass against d_i, m_i = {} kg, k_i = {} N/m\n{}; m_t/e = {} kg",
        num(base.hand.mass),
        num(base.hand.stiffness),
        scenario_caption(base),
        report
            .boundary
            .virtual_mass_limit
            .map_or("unbounded".into(), num)
    );
    render_stack(1000, 620, &title, vec![(p, LegendAt::UpperLeft)])
}

/// Default number of control rates of [`rate`].
pub const RATE_STEPS: usize = 60;

/// The realized first contact against the control rate (docs/physics.md section 11):
/// `e_R` and the virtual-mass utilization `m_v·e/((1 − γ)·m_t)` of `base` (a scenario
/// with a controller) at `steps` rates spaced evenly in `ln f_c` from `from` to `to` Hz
/// (the controller's delay, servo and phase kept), beside the ideal impedance's values and
/// the margin lines (`e_R = −γ·e/(1 − γ + e)`, utilization 1). A rate whose loop is
/// unstable, whose first contact does not end, or whose run diverges or outgrows the
/// engine's budget is a gap in the lines.
pub fn rate(
    base: &Scenario,
    settings: &SimulationSettings,
    margin: f64,
    from: f64,
    to: f64,
    steps: usize,
) -> Result<Figure> {
    check_figure_steps(steps)?;
    let controller = base.controller.ok_or_else(|| Error::Missing {
        field: "controller".into(),
        hint: "plot rate needs a controller: give --control-rate or a controller section".into(),
    })?;
    // The margin lines are drawn at the linear contact's closed-form boundary, which
    // through a law changes with the approach speed (docs/physics.md section 11).
    if let Some(law) = base.nonlinear_law() {
        return Err(Error::invalid(
            "contact.law",
            law.name(),
            "the linear law for plot rate: its margin lines are drawn at one boundary e, \
             which through a non-linear law changes with the approach speed; use simulate \
             with --control-rate for the realized hand through a non-linear law",
        ));
    }
    crate::error::check_range("margin", margin, 0.0, false, 0.99, "(dimensionless)")?;
    for (field, v) in [("from", from), ("to", to)] {
        crate::error::check_range(
            field,
            v,
            crate::controller::MIN_RATE,
            false,
            crate::controller::MAX_RATE,
            "Hz",
        )?;
    }
    if steps > 1 && from >= to {
        return Err(Error::invalid(
            "to",
            to,
            format!("a rate above from = {} Hz", crate::error::number(from)),
        ));
    }
    let b = crate::restitution::matching_boundary(&base.contact, base.target.mass);
    let (e, mt) = (b.restitution, base.target.mass);
    let utilization = |m: f64| m * e / ((1.0 - margin) * mt);
    let ideal = crate::simulation::simulate(&base.with_controller(None), settings)?;
    let ideal_first = ideal.first_contact();
    let mut e_r = Vec::with_capacity(steps);
    let mut util = Vec::with_capacity(steps);
    for k in 0..steps {
        let f = if steps == 1 {
            from
        } else {
            from * (to / from).powf(k as f64 / (steps - 1) as f64)
        };
        let s = base.with_controller(Some(controller.with_rate(f)));
        // A run that diverges or outgrows the engine's budget is a gap too.
        let (run, loop_) = match crate::simulation::realize(&s, settings) {
            Ok(r) => r,
            Err(crate::Error::Numerical { .. }) => {
                e_r.push((f, None));
                util.push((f, None));
                continue;
            }
            Err(e) => return Err(e),
        };
        let first = run.first_contact();
        let kept = loop_.stable && first.e_r.is_some();
        e_r.push((f, first.e_r.filter(|_| kept)));
        util.push((
            f,
            first
                .virtual_mass(mt, e)
                .ok()
                .filter(|_| kept)
                .map(utilization),
        ));
    }
    let x = Axis::log(from, to);
    let mut top = panel(
        "",
        "control rate f_c [Hz]",
        "restitution of impedance e_R [–]",
        x,
        vec![Series::from_optional("realized e_R", PALETTE[0], e_r)],
    );
    let limit = b.e_r_limit(margin);
    let ideal_e_r = ideal_first.e_r;
    top.y = Axis::fit(
        top.series
            .iter()
            .flat_map(|s| s.points().map(|q| q.1))
            .chain([limit])
            .chain(ideal_e_r),
    );
    top.references.push(Reference {
        label: format!("margin: e_R = {}", num(limit)),
        color: "#000000".into(),
        y: limit,
    });
    if let Some(v) = ideal_e_r {
        top.references.push(Reference {
            label: format!("ideal impedance: e_R = {}", num(v)),
            color: PALETTE[2].into(),
            y: v,
        });
    }
    let mut bottom = panel(
        "",
        "control rate f_c [Hz]",
        "utilization m_v·e/((1 − γ)·m_t) [–]",
        x,
        vec![Series::from_optional(
            "realized utilization",
            PALETTE[1],
            util,
        )],
    );
    let ideal_util = ideal_first.virtual_mass(mt, e).ok().map(utilization);
    bottom.y = Axis::fit(
        bottom
            .series
            .iter()
            .flat_map(|s| s.points().map(|q| q.1))
            .chain([1.0])
            .chain(ideal_util),
    );
    bottom.references.push(Reference {
        label: "margin: utilization = 1".into(),
        color: "#000000".into(),
        y: 1.0,
    });
    if let Some(v) = ideal_util {
        bottom.references.push(Reference {
            label: format!("ideal impedance: {}", num(v)),
            color: PALETTE[2].into(),
            y: v,
        });
    }
    // The controller's own rate, where the window shows it.
    if controller.rate >= from.min(to) && controller.rate <= from.max(to) {
        for p in [&mut top, &mut bottom] {
            p.markers.push(Marker {
                label: format!("the controller's rate f_c = {} Hz", num(controller.rate)),
                color: "#000000".into(),
                x: controller.rate,
                y: None,
            });
        }
    }
    let servo = servo_caption(&controller);
    let title = format!(
        "Realized first contact against the control rate (gaps: an unstable loop)\nhand [m_i d_i k_i] = [{} {} {}], delay {}, phase {}, {servo}, margin γ = {}\n{}",
        num(base.hand.mass),
        num(base.hand.damping),
        num(base.hand.stiffness),
        controller.delay,
        num(controller.phase),
        num(margin),
        scenario_caption(base)
    );
    render_stack(
        1000,
        900,
        &title,
        vec![(top, LegendAt::UpperRight), (bottom, LegendAt::UpperRight)],
    )
}
