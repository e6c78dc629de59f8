//! The `recommend --html` report: one self-contained HTML page (inline CSS and SVG, no
//! scripts, fonts or links to anything outside) with the inputs, the matching boundary,
//! the recommended design and its alternatives, the robust validation, the trace of the
//! nominal capture (with a grasp, the capture sequence: window, catch and held phase) and
//! the design maps around the design.

use crate::capture::{Capture, Miss};
use crate::design::problem::DesignProblem;
use crate::design::report::{DesignJson, RecommendReport, RecommendStatus};
use crate::error::Result;
use crate::model::Impedance;
use crate::plot::{self, MapAxis, MapInputs, MapSpec, num};
use crate::problem::Range;
use crate::progress::Progress;
use crate::simulation::simulate;
use std::fmt::Write;

/// Grid nodes per axis of the report's design maps.
pub const REPORT_MAP_RESOLUTION: usize = 48;

/// Escapes text for HTML.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '&' => out.push_str("&amp;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

const STYLE: &str = r#"
:root { color-scheme: light; }
body { font-family: "DejaVu Sans", "Liberation Sans", Arial, sans-serif; color: #1d2330;
  background: #f4f5f7; margin: 0; padding: 24px 32px 48px; line-height: 1.45; }
main { max-width: 1100px; margin: 0 auto; }
h1 { font-size: 26px; margin: 0 0 4px; }
h2 { font-size: 19px; margin: 28px 0 10px; border-bottom: 2px solid #d5d9e0; padding-bottom: 4px; }
p.lead { margin: 0 0 16px; color: #4a5263; }
.status { display: inline-block; padding: 3px 12px; border-radius: 12px; font-weight: bold;
  color: #fff; font-size: 15px; vertical-align: middle; margin-left: 10px; }
.ok { background: #1e8e3e; } .bad { background: #c5221f; } .warn { background: #e37400; }
.cards { display: flex; flex-wrap: wrap; gap: 12px; margin: 8px 0 4px; }
.card { background: #fff; border: 1px solid #d5d9e0; border-radius: 8px; padding: 10px 16px;
  min-width: 150px; }
.card .k { font-size: 13px; color: #5f6878; } .card .v { font-size: 20px; font-weight: bold; }
table { border-collapse: collapse; background: #fff; margin: 6px 0 10px; font-size: 14px; }
th, td { border: 1px solid #d5d9e0; padding: 4px 10px; text-align: right; }
table.designs { font-size: 13px; width: 100%; } table.designs th, table.designs td { padding: 4px 5px; }
.scroll { overflow-x: auto; }
.cols { display: flex; flex-wrap: wrap; gap: 0 28px; } .cols section { flex: 1 1 380px; }
th { background: #e9ecf1; } td.l, th.l { text-align: left; }
table.kv th { white-space: nowrap; }
tr.best td { background: #e6f4ea; font-weight: bold; }
ul.warnings li { color: #8a4b00; }
figure { background: #fff; border: 1px solid #d5d9e0; border-radius: 8px; margin: 10px 0;
  padding: 8px; }
figure svg { display: block; max-width: 100%; height: auto; margin: 0 auto; }
figcaption { font-size: 14px; color: #4a5263; padding: 6px 8px 2px; }
footer { margin-top: 30px; font-size: 12px; color: #6b7385; }
"#;

fn opt(v: Option<f64>) -> String {
    v.map_or("–".into(), num)
}

/// What is known of an input: its uncertainty range, or that it is known exactly (the
/// problem gives it no range).
fn range(r: Option<Range>) -> String {
    r.map_or("known exactly, no range".into(), |r| {
        format!("range {} … {}", num(r.lo), num(r.hi))
    })
}

fn card(out: &mut String, key: &str, value: &str) {
    let _ = write!(
        out,
        "<div class=\"card\"><div class=\"k\">{}</div><div class=\"v\">{}</div></div>",
        escape(key),
        escape(value)
    );
}

fn outcome(d: &DesignJson) -> String {
    serde_json::to_value(d.outcome)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default()
}

fn design_rows(out: &mut String, rows: &[(&str, &DesignJson, bool)]) {
    out.push_str(
        "<div class=\"scroll\"><table class=\"designs\"><tr><th class=\"l\">design</th><th>m_i [kg]</th><th>d_i [N·s/m]</th>\
         <th>k_i [N/m]</th><th>ω_n [rad/s]</th><th>ζ [–]</th><th>e_R (nominal)</th>\
         <th>m_v simulated [kg]</th><th>m_v predicted [kg]</th><th>peak force [N]</th>\
         <th>stroke [m]</th><th>worst utilization</th><th>contacts</th><th class=\"l\">outcome</th></tr>",
    );
    for (label, d, best) in rows {
        let _ = write!(
            out,
            "<tr{}><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>\
             <td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{:.4}</td><td>{}</td><td class=\"l\">{}</td></tr>",
            if *best { " class=\"best\"" } else { "" },
            escape(label),
            num(d.hand_mass),
            num(d.hand_damping),
            num(d.hand_stiffness),
            num(d.natural_frequency),
            num(d.damping_ratio),
            opt(d.e_r),
            opt(d.virtual_mass.simulated),
            opt(d.virtual_mass.predicted),
            num(d.peak_force),
            opt(d.stroke),
            d.worst_utilization,
            d.contacts,
            escape(&outcome(d))
        );
    }
    out.push_str("</table></div>");
}

fn kv_table(out: &mut String, rows: &[(&str, String)]) {
    out.push_str("<table class=\"kv\">");
    for (k, v) in rows {
        let _ = write!(
            out,
            "<tr><th class=\"l\">{}</th><td class=\"l\">{}</td></tr>",
            escape(k),
            escape(v)
        );
    }
    out.push_str("</table>");
}

/// The time margin `μ` of a problem's capture requirement.
fn time_margin(problem: &DesignProblem) -> f64 {
    problem
        .capture
        .map_or(crate::grasp::DEFAULT_TIME_MARGIN, |c| c.time_margin)
}

/// The "Capture" section of a problem with a grasp: the capture sequence of the design's
/// nominal run `sim` (docs/physics.md section 10) as a table, and its trace `trace_svg`
/// with the gripper's closing shaded.
fn capture_section(
    out: &mut String,
    problem: &DesignProblem,
    sim: &crate::Simulation,
    c: &Capture,
    trace_svg: &str,
) {
    let mu = time_margin(problem);
    let g = &c.grasp;
    let tc = g.closing_end();
    let secs = |v: Option<f64>, none: &str| v.map_or(none.to_string(), |v| format!("{} s", num(v)));
    // The realized hand's held loop (docs/physics.md section 11) may leave a value
    // undefined for a reason of its own: unstable, not at rest within its budget,
    // diverged; else the ideal pair's `ideal` reason.
    let unfollowed = |ideal: &str| {
        c.held_loop
            .as_ref()
            .map(|l| l.end.reason())
            .filter(|r| !r.is_empty())
            .map_or(ideal.to_string(), |r| format!("– ({r})"))
    };
    let captured = match c.miss {
        None => "yes".to_string(),
        Some(Miss::Escaped) => "no: the gap exceeded D before t_c (W < t_c)".into(),
        Some(Miss::TooFast) => "no: the relative speed at t_c exceeds max_catch_speed".into(),
        Some(Miss::RunEnded) => "no: the run ended before t_c".into(),
    };
    let utilization = c.utilization(mu);
    let held = c.held;
    out.push_str("<h2>Capture</h2>");
    let _ = write!(
        out,
        "<p>The nominal scenario with the design and the gripper (docs/physics.md section 10): \
         the fingers close over [t_l, t_c] = [{} s, {} s] after the first contact and catch the \
         target if it is still within D = {} m of the hand's face; the design requirement is \
         W ≥ (1 + μ)·t_c in every scenario of the uncertainty set.</p>",
        num(g.latency),
        num(tc),
        num(g.capture_depth)
    );
    kv_table(
        out,
        &[
            (
                "capture window W",
                match c.window {
                    Ok(w) => format!("{} s", num(w)),
                    Err(open) => format!("open (unbounded): {}", open.reason()),
                },
            ),
            (
                "closing t_c = t_l + t_g",
                format!(
                    "{} s (t_l = {} s, t_g = {} s)",
                    num(tc),
                    num(g.latency),
                    num(g.closing_time)
                ),
            ),
            (
                "required window (1 + μ)·t_c",
                format!("{} s (μ = {})", num((1.0 + mu) * tc), num(mu)),
            ),
            ("captured", captured),
            (
                "capture utilization (1 + μ)·t_c/W",
                format!(
                    "{utilization:.4} ({})",
                    if utilization <= 1.0 {
                        "meets the time margin"
                    } else {
                        "misses the time margin"
                    }
                ),
            ),
            (
                "gap at the closing",
                c.gap_at_closure
                    .map_or("– (the run ended first)".into(), |v| {
                        format!("{} m", num(v))
                    }),
            ),
            (
                "relative speed at the closing |δ̇(t_c)|",
                c.relative_speed_at_closure
                    .map_or("– (the run ended first)".into(), |v| {
                        format!("{} m/s", num(v))
                    }),
            ),
            (
                "catch impulse |J|",
                c.catch_impulse
                    .map_or("– (not caught)".into(), |v| format!("{} N·s", num(v))),
            ),
            (
                "held stroke sup |x_h − x_hd| after t_c",
                match held {
                    None => "– (not caught)".into(),
                    Some(h) => h
                        .stroke
                        .map_or(unfollowed("unbounded (the pair drifts)"), |v| {
                            format!("{} m", num(v))
                        }),
                },
            ),
            (
                "settling time after t_c",
                match held {
                    None => "– (not caught)".into(),
                    Some(h) => secs(
                        h.settling_time,
                        &unfollowed("never (the pair does not settle)"),
                    ),
                },
            ),
            (
                "peak load on the grasp sup m_t·|ẍ|",
                held.map_or("– (not caught)".into(), |h| {
                    h.peak_load
                        .map_or("– (undefined)".into(), |p| format!("{} N", num(p)))
                }),
            ),
            (
                "total stroke (contacts and held phase)",
                match c.total_stroke() {
                    Some(v) => format!(
                        "{} m{}",
                        num(v),
                        problem
                            .constraints
                            .max_stroke
                            .map_or(String::new(), |m| format!(" (max_stroke {} m)", num(m)))
                    ),
                    None if held.is_some() => unfollowed("unbounded (the pair drifts)"),
                    None => "– (not caught)".into(),
                },
            ),
        ],
    );
    if let Some(l) = &c.held_loop {
        let _ = write!(
            out,
            "<p>The realized held loop: {} (spectral radius {} of its one-period map holding \
             the target), followed {} control periods after t_c.</p>",
            if l.stable { "stable" } else { "UNSTABLE" },
            num(l.spectral_radius),
            l.periods
        );
    }
    out.push_str("<figure>");
    out.push_str(trace_svg);
    let _ = write!(
        out,
        "<figcaption>The nominal scenario with the design: hand and target position, velocity \
         and contact force through every contact of the run ({} contact{}, first e_R = {}), \
         the motion without the fingers. The shaded band is the gripper closing [t_l, t_c]; \
         the bottom panel is the gap to the hand's face against the capture depth D, W marked \
         where the gap first exceeds it.</figcaption></figure>",
        sim.contacts.len(),
        if sim.contacts.len() == 1 { "" } else { "s" },
        opt(sim.first_contact().e_r)
    );
}

/// The design's realization (docs/physics.md section 11): the controller, the minimum
/// control rate, and the nominal scenario's ideal and realized results.
fn realization_section(out: &mut String, r: &crate::design::realized::DesignRealization) {
    let sg = |x: f64| crate::report::fmt_sig(x, 6);
    let opt = |x: Option<f64>| x.map_or("undefined".to_string(), sg);
    let servo = match (r.servo_bandwidth, r.arm_mass) {
        (Some(b), Some(m)) => format!("a servo of {} rad/s, an arm of {} kg", sg(b), sg(m)),
        _ => "the ideal servo".into(),
    };
    let m = &r.minimum_control_rate;
    let minimum = match (m.rate, m.failing_rate) {
        (Some(rate), Some(f)) => format!("{} Hz (it fails at {} Hz)", sg(rate), sg(f)),
        (Some(rate), None) => format!("at most {} Hz (it passes down to it)", sg(rate)),
        (None, _) => "none: the design fails at the problem's rate".into(),
    };
    let _ = write!(
        out,
        "<h2>Realization</h2><p>The impedance as the flight computer realizes it: {} Hz, a \
         delay of {} period{}, clock phase {} of a period, {servo}. Every candidate was \
         verified with the realized hand.</p><table>\
         <tr><th></th><th>ideal impedance</th><th>realized hand</th></tr>\
         <tr><td>nominal first-contact e_R</td><td>{}</td><td>{}</td></tr>\
         <tr><td>nominal simulated m_v, kg</td><td>{}</td><td>{}</td></tr>\
         <tr><td>minimum control rate</td><td colspan=\"2\">{minimum}</td></tr>\
         <tr><td>spectral radius of the sampled loop</td><td colspan=\"2\">{}</td></tr>\
         </table>{}",
        sg(r.rate),
        r.delay,
        if r.delay == 1 { "" } else { "s" },
        sg(r.phase),
        opt(r.ideal_e_r),
        opt(r.realized_e_r),
        opt(r.ideal_virtual_mass),
        opt(r.realized_virtual_mass),
        sg(r.spectral_radius),
        if r.ideal_keeps_margin || !r.realized_keeps_margin {
            ""
        } else {
            "<p><strong>The ideal impedance does not keep the margin</strong> in the nominal \
             scenario: the realized hand keeps it through the controller's sampling, delay \
             and servo, so a faster controller, nearer the ideal impedance, may fail. The \
             minimum control rate is not a rate above which the design is safe: validate at \
             the rate the flight computer runs.</p>"
        },
    );
}

/// The report page. `description` is the problem file's free text, if any. The trace and
/// the maps are simulated here (the maps in parallel, reported to `progress` as
/// `mapping`).
pub fn recommend_html(
    problem: &DesignProblem,
    report: &RecommendReport,
    description: Option<&str>,
    progress: Option<&dyn Progress>,
) -> Result<String> {
    if let Some(law) = problem.law {
        // Its trace and design maps are drawn by the exact linear engine.
        return Err(crate::Error::invalid(
            "contact.law",
            law.name(),
            "the linear law for the HTML report (its trace and design maps are drawn by the \
             exact linear engine)",
        ));
    }
    let mut body = String::new();
    let (badge, class) = match report.status {
        RecommendStatus::Recommended => ("design recommended", "ok"),
        RecommendStatus::NoDesign => ("no design", "bad"),
        _ => ("infeasible constraints", "bad"),
    };
    let _ = write!(
        body,
        "<h1>Capture design report<span class=\"status {class}\">{badge}</span></h1>"
    );
    let n = &problem.nominal;
    let _ = write!(
        body,
        "<p class=\"lead\">{}</p>",
        escape(description.unwrap_or(
            "Hand impedance (m_i, d_i, k_i) for capturing a free-flying target with a margin over its uncertainty."
        ))
    );

    // Headline numbers.
    body.push_str("<div class=\"cards\">");
    let shown = report.recommended.as_ref().or(report.closest.as_ref());
    if let Some(d) = shown {
        card(
            &mut body,
            if report.recommended.is_some() {
                "recommended m_i, d_i, k_i"
            } else {
                "closest m_i, d_i, k_i"
            },
            &format!(
                "{} kg, {} N·s/m, {} N/m",
                num(d.hand_mass),
                num(d.hand_damping),
                num(d.hand_stiffness)
            ),
        );
        card(&mut body, "nominal e_R", &opt(d.e_r));
    }
    card(
        &mut body,
        "e_R limit (margin)",
        &num(report.boundary.e_r_limit),
    );
    if let Some(r) = &report.robust {
        card(
            &mut body,
            "robust validation",
            &format!(
                "{} of {} cases",
                if r.pass { "PASS" } else { "FAIL" },
                r.cases
            ),
        );
        card(
            &mut body,
            "margin held at worst case",
            &r.margin_held.map_or("–".into(), |m| format!("{m:.4}")),
        );
    }
    body.push_str("</div>");

    // Inputs and boundary, side by side.
    body.push_str("<div class=\"cols\"><section><h2>Inputs</h2>");
    let u = &problem.uncertainty;
    let c = &problem.constraints;
    let s = &problem.settings;
    let b = &problem.bounds;
    let lim =
        |v: Option<f64>, unit: &str| v.map_or("none".into(), |v| format!("{} {unit}", num(v)));
    let mut inputs = vec![
        (
            "target mass m_t",
            format!("{} kg ({})", num(n.target.mass), range(u.target_mass)),
        ),
        (
            "approach speed v0",
            format!(
                "{} m/s ({})",
                num(n.target.approach_speed),
                range(u.approach_speed)
            ),
        ),
        (
            "contact stiffness k_c",
            format!(
                "{} N/m ({})",
                num(n.contact.stiffness),
                range(u.contact_stiffness)
            ),
        ),
        (
            "contact damping d_c",
            format!(
                "{} N·s/m ({})",
                num(n.contact.damping),
                range(u.contact_damping)
            ),
        ),
        (
            "end-of-contact rule",
            n.contact.separation.as_str().to_string(),
        ),
    ];
    if let Some(g) = &n.grasp {
        inputs.push((
            "gripper",
            format!(
                "closing time t_g = {} s ({}), latency t_l = {} s, capture depth D = {} m, \
                 max catch speed {}, time margin μ = {}",
                num(g.closing_time),
                range(u.closing_time),
                num(g.latency),
                num(g.capture_depth),
                lim(g.max_catch_speed, "m/s"),
                num(time_margin(problem))
            ),
        ));
    }
    inputs.extend([
        ("max stroke", lim(c.max_stroke, "m")),
        ("max peak force", lim(c.max_peak_force, "N")),
        (
            "max natural frequency",
            lim(c.max_natural_frequency, "rad/s"),
        ),
        (
            "damping ratio range",
            c.damping_ratio_range
                .map_or("none".into(), |r| format!("{} … {}", num(r.lo), num(r.hi))),
        ),
        (
            "design bounds",
            format!(
                "m_i {} … {} kg, d_i {} … {} N·s/m, k_i {} … {} N/m",
                num(b.mass.lo),
                num(b.mass.hi),
                num(b.damping.lo),
                num(b.damping.hi),
                num(b.stiffness.lo),
                num(b.stiffness.hi)
            ),
        ),
        (
            "search",
            format!(
                "margin γ = {}, objective {}, grid {}³, {} samples, seed {}",
                num(s.margin),
                s.objective.as_str(),
                s.grid,
                s.samples,
                s.seed
            ),
        ),
    ]);
    kv_table(&mut body, &inputs);

    // Boundary.
    let bd = &report.boundary;
    body.push_str("</section><section><h2>Matching boundary</h2>");
    kv_table(
        &mut body,
        &[
            ("contact restitution e (nominal)", num(bd.restitution)),
            (
                "matching boundary m_t/e",
                format!("{} kg", opt(bd.virtual_mass_limit)),
            ),
            ("margin γ", num(bd.margin)),
            (
                "margin target (1 − γ)·m_t/e",
                format!("{} kg", opt(bd.virtual_mass_target)),
            ),
            ("largest first-contact e_R allowed", num(bd.e_r_limit)),
        ],
    );
    body.push_str("</section></div>");

    // Designs.
    match report.status {
        RecommendStatus::Recommended => {
            body.push_str("<h2>Recommended design and alternatives</h2>");
            let mut rows = Vec::new();
            let labels: Vec<String> = (1..=report.alternatives.len())
                .map(|i| format!("alternative {i}"))
                .collect();
            if let Some(d) = &report.recommended {
                rows.push(("recommended", d, true));
            }
            for (l, a) in labels.iter().zip(&report.alternatives) {
                rows.push((l.as_str(), a, false));
            }
            design_rows(&mut body, &rows);
        }
        RecommendStatus::NoDesign => {
            body.push_str("<h2>No design</h2><p>No design meets the margin and every constraint over the uncertainty set.</p>");
            if let Some(d) = &report.closest {
                design_rows(&mut body, &[("closest", d, false)]);
                body.push_str("<ul class=\"warnings\">");
                for f in &d.failures {
                    let _ = write!(body, "<li>{}</li>", escape(f));
                }
                body.push_str("</ul>");
            }
            if let Some(m) = report.miss {
                let _ = write!(body, "<p>It misses by {} %.</p>", num(100.0 * m));
            }
        }
        _ => {
            let _ = write!(
                body,
                "<h2>Infeasible</h2><p>The constraints conflict: {}.</p>",
                escape(&report.conflicting.join(", "))
            );
        }
    }

    // Robust validation.
    if let Some(r) = &report.robust {
        body.push_str("<h2>Robust validation</h2>");
        let w = &r.worst_case;
        kv_table(
            &mut body,
            &[
                ("verdict", (if r.pass { "PASS" } else { "FAIL" }).into()),
                (
                    "cases",
                    format!(
                        "{} ({} Monte Carlo samples, the rest nominal and corners)",
                        r.cases, r.samples
                    ),
                ),
                ("worst first-contact e_R", opt(r.worst_e_r)),
                (
                    "worst utilization m_v·e/((1−γ)·m_t)",
                    format!("{:.4}", r.worst_utilization),
                ),
                (
                    "margin held at the worst case, 1 − m_v·e/m_t",
                    r.margin_held.map_or("–".into(), |m| format!("{m:.4}")),
                ),
                (
                    "worst case",
                    format!(
                        "m_t = {} kg, v0 = {} m/s, k_c = {} N/m, d_c = {} N·s/m (e = {}, e_R limit {})",
                        num(w.target_mass),
                        num(w.approach_speed),
                        num(w.contact_stiffness),
                        num(w.contact_damping),
                        num(w.restitution),
                        num(w.e_r_limit)
                    ),
                ),
                (
                    "worst case results",
                    format!(
                        "m_v simulated {} kg, predicted {} kg, peak force {} N, {} contacts",
                        opt(w.simulated),
                        opt(w.predicted),
                        num(w.peak_force),
                        w.contacts
                    ),
                ),
            ],
        );
    }
    if !report.warnings.is_empty() {
        body.push_str("<h2>Warnings</h2><ul class=\"warnings\">");
        for w in &report.warnings {
            let _ = write!(body, "<li>{}</li>", escape(w));
        }
        body.push_str("</ul>");
    }
    let st = &report.search;
    let _ = write!(
        body,
        "<h2>Search</h2><p>{} grid points, {} feasible, {} screened in by the VMI prediction, \
         {} verified by simulation over {} nominal and corner cases, {} passing, {} refined \
         trust-region steps, {} validated over the whole set.</p>",
        st.grid_points,
        st.feasible,
        st.screened,
        st.verified,
        st.corner_cases,
        st.passing,
        st.refined,
        st.validated
    );

    // Pictures of the design (recommended, or the closest).
    if let Some(d) = shown {
        let hand = Impedance::new(d.hand_mass, d.hand_damping, d.hand_stiffness);
        let nominal = problem.with_hand(hand);
        // With a controller the realized run (docs/physics.md section 11), which judged
        // the design.
        let sim = match nominal.controller {
            Some(_) => crate::realize(&nominal, &problem.simulation)?.0,
            None => simulate(&nominal, &problem.simulation)?,
        };
        let trace = plot::trace(&sim, None)?;
        if let Some(r) = &report.realization {
            realization_section(&mut body, r);
        }
        if let Some(capture) = &sim.capture {
            capture_section(&mut body, problem, &sim, capture, &trace.svg);
        } else {
            body.push_str("<h2>Nominal capture</h2><figure>");
            body.push_str(&trace.svg);
            let _ = write!(
                body,
                "<figcaption>The nominal scenario with the design{}: hand and target position, \
                 velocity and contact force through every contact of the run ({} contact{}, first e_R = {}).</figcaption></figure>",
                if sim.engine() == crate::simulation::EngineKind::Sampled {
                    ", the realized hand (its commanded velocity v_c beside the hand's)"
                } else {
                    ""
                },
                sim.contacts.len(),
                if sim.contacts.len() == 1 { "" } else { "s" },
                opt(sim.first_contact().e_r)
            );
        }
        let inputs = MapInputs {
            scenario: problem.nominal,
            settings: problem.simulation,
            margin: problem.settings.margin,
            constraints: problem.constraints,
            bounds: Some(problem.bounds),
            design: Some(hand),
            capture: plot::map::MapCapture::of(problem),
        };
        body.push_str("<h2>Design maps around the design</h2>");
        for (x, y) in [(MapAxis::Mi, MapAxis::Di), (MapAxis::Di, MapAxis::Ki)] {
            let spec = MapSpec::around(hand, x, y, plot::map::DEFAULT_SPAN, REPORT_MAP_RESOLUTION);
            let map = plot::design_map(&inputs, &spec, progress)?;
            body.push_str("<figure>");
            body.push_str(&map.figure.svg);
            let _ = write!(
                body,
                "<figcaption>First-contact e_R of the nominal scenario over ({}, {}), a factor 10 \
                 either side of the design, {} fixed at the design's value. Blue: the target \
                 keeps pushing (contact kept); red: it bounces off. The design must lie on the \
                 blue side of the margin contour.{}{}</figcaption></figure>",
                x.symbol(),
                y.symbol(),
                if x == MapAxis::Mi { "k_i" } else { "m_i" },
                if inputs.capture.is_some() {
                    " The purple contour is where the worst capture window over the nominal \
                     and corner scenarios equals the required (1 + μ)·t_c; the shaded side \
                     fails the capture requirement."
                } else {
                    ""
                },
                if report.realization.is_some() {
                    " The map is the ideal impedance's; the design was judged by the realized \
                     hand (Realization, above), whose e_R differs."
                } else {
                    ""
                },
            );
        }
    }
    let _ = write!(
        body,
        "<footer>vmitune {} · schema {} · all values SI (kg, N·s/m, N/m, m/s, m, N, s).</footer>",
        env!("CARGO_PKG_VERSION"),
        report.schema
    );
    Ok(format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>vmitune capture report</title>\n<style>{STYLE}</style>\n</head>\n<body>\n<main>\n{body}\n</main>\n</body>\n</html>\n"
    ))
}
