//! The realized impedance of docs/physics.md section 11: its limits, a closed form derived
//! by hand, the loop's one-period map, and an independent integrator
//! (`tests/common/sampled_reference.rs`).

mod common;

use common::sampled_reference::Setup;
use vmitune::{
    Contact, Controller, Impedance, Scenario, SeparationRule, SimulationSettings, Target, realize,
    simulate,
};

fn realized_e_r(s: &Scenario, c: Controller) -> f64 {
    let (run, _) = realize(&s.with_controller(Some(c)), &SimulationSettings::default()).unwrap();
    run.contacts[0].e_r.unwrap()
}

#[test]
fn the_realized_e_r_converges_to_the_ideal_one_as_one_over_the_rate() {
    let s = Scenario::paper_fig5();
    let ideal = simulate(&s, &SimulationSettings::default())
        .unwrap()
        .contacts[0]
        .e_r
        .unwrap();
    let err: Vec<f64> = [1e3, 2e3, 4e3]
        .iter()
        .map(|&r| (realized_e_r(&s, Controller::new(r)) - ideal).abs())
        .collect();
    // First order in T: halving the period halves the error.
    for w in err.windows(2) {
        let ratio = w[0] / w[1];
        assert!((1.9..2.1).contains(&ratio), "{err:?}");
    }
    assert!(err[0] < 1e-2 && err[2] < 2e-3, "{err:?}");
}

#[test]
fn with_a_stiff_servo_the_arm_mass_stops_mattering() {
    let s = Scenario::paper_fig5();
    let c = Controller::new(1e3);
    let ideal_servo = realized_e_r(&s, c);
    let gap = |ws: f64, ma: f64| (realized_e_r(&s, c.servo(ws, ma)) - ideal_servo).abs();
    // The servo's lag falls as 1/ω_s, whatever the arm's mass.
    for ma in [1.0, 100.0] {
        let (slow, fast) = (gap(1e5, ma), gap(1e7, ma));
        assert!(fast < 1e-5, "m_a = {ma}: {fast}");
        assert!(
            (50.0..200.0).contains(&(slow / fast)),
            "m_a = {ma}: {slow} {fast}"
        );
    }
    // A slow servo with a heavy arm is a different hand.
    assert!(gap(30.0, 100.0) > 1e-2);
}

/// The closed form of docs/physics.md section 11: a free impedance hand, no delay, the
/// ideal servo, an undamped contact. Between samples the hand moves uniformly at the
/// held command, so `δ` is harmonic at `ω_t = sqrt(k_c/m_t)`; at a sample the command
/// grows by `T·k_c·δ/m_i` and `δ̇` drops by as much. Returns `(t_e, ẋ_t(t_e), ẋ_h(t_e))`
/// (the hand's velocity, the held command).
fn free_hand_closed_form(
    m_i: f64,
    m_t: f64,
    k_c: f64,
    v0: f64,
    rate: f64,
    phase: f64,
) -> (f64, f64, f64) {
    let period = 1.0 / rate;
    let omega = (k_c / m_t).sqrt();
    let (mut d, mut dd, mut w, mut t) = (0.0f64, v0, 0.0f64, 0.0f64);
    let mut k = 0u64;
    loop {
        let next = (k as f64 + phase) * period;
        if next > t {
            // δ(τ) = A·cos(ωτ − θ): the downward zero at ωτ − θ = π/2.
            let a = (d * d + (dd / omega).powi(2)).sqrt();
            let theta = (dd / omega).atan2(d);
            let mut tau = (theta + std::f64::consts::FRAC_PI_2) / omega;
            if tau <= 0.0 {
                tau += std::f64::consts::PI / omega;
            }
            if t + tau <= next {
                return (t + tau, w - a * omega, w);
            }
            let span = next - t;
            let (c, s) = ((omega * span).cos(), (omega * span).sin());
            (d, dd) = (d * c + dd / omega * s, -d * omega * s + dd * c);
            t = next;
        }
        let jump = period * k_c * d / m_i;
        w += jump;
        dd -= jump;
        k += 1;
    }
}

#[test]
fn a_free_hand_on_an_undamped_contact_follows_the_recurrence_derived_by_hand() {
    let (m_i, m_t, k_c, v0) = (10.0, 50.0, 5e4, 0.1);
    let s = Scenario::new(
        Impedance::new(m_i, 0.0, 0.0),
        Target::new(m_t, v0),
        Contact::new(k_c, 0.0, SeparationRule::Penetration),
    );
    for (rate, phase) in [(100.0, 0.0), (100.0, 0.6), (333.0, 0.25), (2e3, 0.0)] {
        let (te, vt, _) = free_hand_closed_form(m_i, m_t, k_c, v0, rate, phase);
        let c = Controller::new(rate).phase(phase);
        let (run, _) =
            realize(&s.with_controller(Some(c)), &SimulationSettings::default()).unwrap();
        let first = &run.contacts[0];
        assert!(
            (first.end.unwrap() - te).abs() < 1e-12,
            "{rate} {phase}: {:?} {te}",
            first.end
        );
        assert!(
            (first.e_r.unwrap() + vt / v0).abs() < 1e-10,
            "{rate} {phase}: {:?} {}",
            first.e_r,
            -vt / v0
        );
    }
    // The limit: a free elastic collision with a mass m_i, e_R = (m_i − m_t)/(m_i + m_t).
    let (_, vt, _) = free_hand_closed_form(m_i, m_t, k_c, v0, 1e5, 0.0);
    assert!((-vt / v0 - (m_i - m_t) / (m_i + m_t)).abs() < 1e-3);
}

#[test]
fn the_one_period_map_apart_is_the_semi_implicit_euler_of_the_hand() {
    // Ideal servo, no delay: apart the map of [x_h, v_c] is
    // [[1, T], [−T·k/m, 1 − T·d/m − T²·k/m]] (x_h integrates the held command, then the
    // reading at the next sample updates it).
    let s = Scenario::paper_fig5();
    let (m, d, k): (f64, f64, f64) = (10.0, 300.0, 50.0);
    for rate in [5.0, 14.0, 16.0, 100.0, 1e3] {
        let t = 1.0 / rate;
        let (tr, det) = (2.0 - t * d / m - t * t * k / m, 1.0 - t * d / m);
        let disc = tr * tr - 4.0 * det;
        // Real eigenvalues (tr ± sqrt(disc))/2, else a complex pair of modulus sqrt(det).
        let radius = if disc >= 0.0 {
            (tr.abs() + disc.sqrt()) / 2.0
        } else {
            det.sqrt()
        };
        let (_, l) = realize(
            &s.with_controller(Some(Controller::new(rate))),
            &SimulationSettings::default(),
        )
        .unwrap();
        assert!(
            (l.spectral_radius_apart - radius).abs() < 1e-9,
            "{rate}: {} {radius}",
            l.spectral_radius_apart
        );
        // Forward Euler on the hand's fast pole d/m = 30 1/s: unstable apart at 5 and
        // 14 Hz (T·d/m > 2); in contact the stiff contact needs more (16 Hz is unstable
        // there), 1 kHz is stable in both.
        assert_eq!(radius > 1.0, rate < 15.0, "{rate}: {radius}");
        assert_eq!(l.stable, l.spectral_radius <= 1.0 + 1e-9);
        assert_eq!(
            l.stable,
            rate >= 100.0,
            "{rate}: {}",
            l.spectral_radius_contact
        );
    }
}

/// The Fig. 5 hand and target of the reference tests and their realization at `rate`
/// (Hz) with `delay` periods, `servo` `(ω_s, m_a)` (`None`: ideal) and clock `phase`: the
/// scenario with its controller, and the independent integrator's setup of the same.
fn reference_case(
    rate: f64,
    delay: u32,
    servo: Option<(f64, f64)>,
    phase: f64,
) -> (Scenario, Setup) {
    let (m_i, d_i, k_i, m_t, k_c, d_c, v0) = (10.0, 300.0, 50.0, 50.0, 5e4, 30.0, 0.1);
    let mut c = Controller::new(rate).delay(delay).phase(phase);
    if let Some((ws, ma)) = servo {
        c = c.servo(ws, ma);
    }
    let s = Scenario::new(
        Impedance::new(m_i, d_i, k_i),
        Target::new(m_t, v0),
        Contact::new(k_c, d_c, SeparationRule::Penetration),
    )
    .with_controller(Some(c));
    let setup = Setup {
        m_i,
        d_i,
        k_i,
        m_t,
        k_c,
        d_c,
        v0,
        rate,
        delay: delay as usize,
        servo,
        phase,
        h_max: 2e-6,
    };
    (s, setup)
}

#[test]
fn the_engine_agrees_with_an_independent_rk4_integrator() {
    let v0 = 0.1;
    let mut cases = 0;
    for rate in [50.0, 200.0, 1000.0] {
        for delay in [0u32, 1, 3] {
            for servo in [None, Some((50.0, 2.0)), Some((500.0, 20.0))] {
                for phase in [0.0, 0.37] {
                    let (s, setup) = reference_case(rate, delay, servo, phase);
                    let reference = setup.first_contact_with_peak(10.0);
                    let (run, _) = realize(&s, &SimulationSettings::default()).unwrap();
                    let first = &run.contacts[0];
                    let (te, vt, vh, peak) = reference.expect("the reference's contact ends");
                    let what = format!("rate {rate} delay {delay} servo {servo:?} phase {phase}");
                    assert!(
                        (first.end.unwrap() - te).abs() < 1e-9,
                        "{what}: {:?} {te}",
                        first.end
                    );
                    assert!(
                        (first.e_r.unwrap() + vt / v0).abs() < 1e-9,
                        "{what}: {:?} {}",
                        first.e_r,
                        -vt / v0
                    );
                    assert!(
                        (first.hand_velocity_after.unwrap() - vh).abs() < 1e-9 * v0,
                        "{what}"
                    );
                    // The peak force: located by the engine, the largest grid value (2 µs
                    // apart) by the reference, below it by O(h²).
                    assert!(
                        (first.peak_force - peak).abs() <= 1e-6 * peak,
                        "{what}: peak force {} {peak}",
                        first.peak_force
                    );
                    cases += 1;
                }
            }
        }
    }
    assert_eq!(cases, 54);
}

/// The paper's design for its target keeps the margin with the ideal impedance and with
/// a 2 kHz controller, fails at 40 Hz, and the minimum control rate the report gives is
/// confirmed by validate just above it (its `rate`) and just below it (`failing_rate`).
#[test]
fn a_design_that_holds_ideally_fails_at_a_low_rate_and_the_minimum_rate_is_confirmed() {
    use common::cli::run_with_timeout;
    use common::tempdir::TempDir;
    let timeout = std::time::Duration::from_secs(120);
    let dir = TempDir::new("realized-design");
    let problem = common::cli::without_grasp(&dir, "problems/paper-target.json", "target.json");
    let design = "21.033147932215247,867.2341902765673,1820.8404281654748";
    let validate = |extra: &[&str]| {
        let mut args = vec![
            "validate",
            "--problem",
            &problem,
            "--design",
            design,
            "--json",
        ];
        args.extend(extra);
        let r = run_with_timeout(&args, timeout);
        let v: serde_json::Value =
            serde_json::from_str(&r.stdout).unwrap_or_else(|e| panic!("{e}: {}", r.stderr));
        (r.code, v)
    };
    let (code, ideal) = validate(&[]);
    assert_eq!(code, Some(0));
    assert_eq!(ideal["pass"], true);
    assert!(ideal.get("realization").is_none());
    let (code, fast) = validate(&["--control-rate", "2000"]);
    assert_eq!(code, Some(0), "{fast}");
    // It holds ideally: the minimum rate means what it says.
    assert_eq!(fast["realization"]["ideal_keeps_margin"], true);
    let (code, slow) = validate(&["--control-rate", "40"]);
    assert_eq!(code, Some(1));
    assert_eq!(slow["pass"], false);
    let m = &fast["realization"]["minimum_control_rate"];
    let (rate, failing) = (
        m["rate"].as_f64().unwrap(),
        m["failing_rate"].as_f64().unwrap(),
    );
    assert!(
        failing < rate && rate / failing <= 1.0 + 1e-3 + 1e-12,
        "{m}"
    );
    assert!((40.0..2000.0).contains(&failing), "{m}");
    let (code, above) = validate(&["--control-rate", &rate.to_string()]);
    assert_eq!(
        (code, &above["pass"]),
        (Some(0), &serde_json::Value::Bool(true))
    );
    let (code, below) = validate(&["--control-rate", &failing.to_string()]);
    assert_eq!(
        (code, &below["pass"]),
        (Some(1), &serde_json::Value::Bool(false))
    );
    // The realization gap is small at 2 kHz: the same virtual mass within 1 % (0.41 %).
    let gap = fast["realization"]["virtual_mass_gap"].as_f64().unwrap();
    let ideal_vm = fast["realization"]["ideal_virtual_mass"].as_f64().unwrap();
    assert!(
        gap.abs() < 1e-2 * ideal_vm && gap != 0.0,
        "{gap} {ideal_vm}"
    );
}

/// The design `recommend` gives for the shipped controller problem keeps the margin in
/// the nominal scenario and every corner of its uncertainty box (target mass, approach
/// speed, clock phase) by the independent RK4 integrator of the realized hand: the
/// realized first contact's `e_R ≤ −γ·e/(1 − γ + e)` (docs/physics.md section 6).
#[test]
fn the_recommended_realized_design_keeps_the_margin_by_an_independent_integrator() {
    use common::cli::run_with_timeout;
    let r = run_with_timeout(
        &[
            "recommend",
            "--problem",
            "problems/controlled-capture.json",
            "--grid",
            "6",
            "--samples",
            "0",
            "--json",
        ],
        std::time::Duration::from_secs(300),
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    let d = &v["recommended"];
    let (m_i, d_i, k_i) = (
        d["hand_mass"].as_f64().unwrap(),
        d["hand_damping"].as_f64().unwrap(),
        d["hand_stiffness"].as_f64().unwrap(),
    );
    let margin = 0.2;
    let (k_c, d_c) = (3e4, 60.0);
    let mut cases = vec![(150.0, 0.03, 0.45)];
    for m_t in [140.0, 160.0] {
        for v0 in [0.02, 0.04] {
            for phase in [0.0, 0.9] {
                cases.push((m_t, v0, phase));
            }
        }
    }
    for (m_t, v0, phase) in cases {
        let (_, vt, _) = Setup {
            m_i,
            d_i,
            k_i,
            m_t,
            k_c,
            d_c,
            v0,
            rate: 250.0,
            delay: 1,
            servo: Some((60.0, 25.0)),
            phase,
            h_max: 2e-6,
        }
        .first_contact(10.0)
        .expect("the contact ends");
        let e_r = -vt / v0;
        let e =
            vmitune::matching_boundary(&Contact::new(k_c, d_c, SeparationRule::Penetration), m_t)
                .restitution;
        let limit = -margin * e / (1.0 - margin + e);
        assert!(
            e_r <= limit + 1e-9,
            "m_t {m_t} v0 {v0} phase {phase}: e_R {e_r} > {limit}"
        );
    }
}

/// The ideal servo's jump at a sample raises a damped contact's force by `−d_c·Δv_c`:
/// the peak can be the force just after a sample (found in review: 600.1 N was reported
/// where the force reached 694.9 N). The independent integrator's largest force agrees.
#[test]
fn a_peak_force_just_after_a_sample_is_recorded() {
    let (m_i, d_i, k_i, m_t, k_c, d_c, v0) = (10.0, 1000.0, 50.0, 50.0, 5e4, 3000.0, 0.1);
    let s = Scenario::new(
        Impedance::new(m_i, d_i, k_i),
        Target::new(m_t, v0),
        Contact::new(k_c, d_c, SeparationRule::Penetration),
    );
    let c = Controller::new(300.0).delay(1).phase(0.75);
    let (run, _) = realize(&s.with_controller(Some(c)), &SimulationSettings::default()).unwrap();
    let (_, _, _, peak) = Setup {
        m_i,
        d_i,
        k_i,
        m_t,
        k_c,
        d_c,
        v0,
        rate: 300.0,
        delay: 1,
        servo: None,
        phase: 0.75,
        h_max: 2e-6,
    }
    .first_contact_with_peak(10.0)
    .unwrap();
    let engine = run.contacts[0].peak_force;
    assert!(peak > 690.0, "{peak}");
    assert!((engine - peak).abs() <= 1e-6 * peak, "{engine} {peak}");
}

/// `simulate --trace` with a controller writes the realized run (docs/physics.md section
/// 11, the realized trace): inside the first contact its states, force and commanded
/// velocity agree with the independent integrator; the command is held between samples
/// and each sample inside the contact is a row twice, before and after its update.
#[test]
fn the_realized_trace_agrees_with_an_independent_integrator() {
    use common::cli::{json_of, num};
    let dir = common::tempdir::TempDir::new("realized-trace");
    let csv = dir.path("t.csv");
    let cases = [
        (200.0, 1u32, Some((300.0, 5.0)), 0.3),
        (500.0, 0, None, 0.0),
        (120.0, 2, Some((60.0, 20.0)), 0.7),
    ];
    for (rate, delay, servo, phase) in cases {
        // problems/paper-fig5.json's case, as reference_case's.
        let (_, reference) = reference_case(rate, delay, servo, phase);
        let (k_c, d_c, v0) = (reference.k_c, reference.d_c, reference.v0);
        let (rate_s, delay_s, phase_s) = (rate.to_string(), delay.to_string(), phase.to_string());
        let mut args = vec![
            "simulate",
            "--problem",
            "problems/paper-fig5.json",
            "--json",
            "--trace",
            &csv,
            "--trace-step",
            "1.37e-4",
            "--control-rate",
            &rate_s,
            "--control-delay",
            &delay_s,
            "--control-phase",
            &phase_s,
        ];
        let servo_s = servo.map(|(w, m): (f64, f64)| (w.to_string(), m.to_string()));
        if let Some((w, m)) = &servo_s {
            args.extend(["--servo-bandwidth", w, "--arm-mass", m]);
        }
        let report = json_of(&args);
        let te = num(&report, "realized.first_contact.end");
        let text = std::fs::read_to_string(&csv).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some("t,x_h,x_t,v_h,v_t,force,in_contact,v_c"));
        let rows: Vec<Vec<f64>> = lines
            .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
            .collect();
        let period = 1.0 / rate;
        let samples: Vec<f64> = (0..)
            .map(|k| (k as f64 + phase) * period)
            .take_while(|&t| t < te)
            .collect();
        let near_sample = |t: f64| samples.iter().any(|s| (t - s).abs() <= 1e-9);
        let inside: Vec<&Vec<f64>> = rows
            .iter()
            .filter(|r| r[6] == 1.0 && r[0] > 0.0 && r[0] < te && !near_sample(r[0]))
            .collect();
        assert!(inside.len() > 100, "{} rows inside", inside.len());
        let times: Vec<f64> = inside.iter().map(|r| r[0]).collect();
        let expected = reference.states_at(&times);
        let what = format!("rate {rate} delay {delay} servo {servo:?} phase {phase}");
        let mut worst: f64 = 0.0;
        for (r, (s, w)) in inside.iter().zip(&expected) {
            let force = k_c * (s[1] - s[0]) + d_c * (s[3] - s[2]);
            let errors = [
                (r[1] - s[0]).abs() / (v0 * te),
                (r[2] - s[1]).abs() / (v0 * te),
                (r[3] - s[2]).abs() / v0,
                (r[4] - s[3]).abs() / v0,
                (r[5] - force).abs() / (k_c * v0 * te),
                (r[7] - w).abs() / v0,
            ];
            worst = errors.iter().copied().fold(worst, f64::max);
        }
        eprintln!("realized trace, {what}: worst relative error {worst:e}");
        assert!(worst < 1e-9, "{what}: relative error {worst:e}");
        // The command is held between samples: one value per period.
        for pair in samples.windows(2) {
            let held: Vec<f64> = rows
                .iter()
                .filter(|r| r[0] > pair[0] + 1e-12 && r[0] < pair[1] - 1e-12)
                .map(|r| r[7])
                .collect();
            assert!(held.windows(2).all(|v| v[0] == v[1]), "{what}: {held:?}");
        }
        // Each sample inside the contact (after the first) is a row before and after it.
        for &t in samples.iter().filter(|&&t| t > 0.0) {
            let at = rows.iter().filter(|r| (r[0] - t).abs() <= 1e-12).count();
            assert!(at >= 2, "{what}: the sample at {t} s is {at} rows");
        }
    }
}

/// `--control-delay` refuses what the problem file's `controller.delay` refuses, naming the
/// field and the range: a negative, a fraction, too large a delay.
#[test]
fn a_bad_control_delay_flag_names_the_field_and_the_range() {
    for bad in ["-1", "101", "4294967296", "1.5", "two"] {
        let (code, out, err) = common::cli::vmitune(&[
            "simulate",
            "--problem",
            "problems/paper-fig5.json",
            "--control-rate",
            "500",
            "--control-delay",
            bad,
        ]);
        assert_eq!(code, 2, "{bad}: {out}{err}");
        let wanted =
            format!("controller.delay = {bad}: expected a whole number of periods in [0, 100]");
        assert!(err.contains(&wanted), "{bad}: {err}");
    }
}

// ---------------------------------------------------------------------------------------
// The realized capture sequence (docs/physics.md section 11, "The realized capture
// sequence")
// ---------------------------------------------------------------------------------------

/// The realized run of `s` with controller `c` (its capture sequence with it).
fn realized_run(s: &Scenario, c: Controller) -> vmitune::Simulation {
    realize(&s.with_controller(Some(c)), &SimulationSettings::default())
        .unwrap()
        .0
}

fn assert_rel(got: f64, want: f64, rel: f64, what: &str) {
    assert!(
        (got - want).abs() <= rel * want.abs().max(f64::MIN_POSITIVE),
        "{what}: {got} vs {want} (relative {:e})",
        (got - want).abs() / want.abs()
    );
}

/// The closed form of section 11's realized capture: a free impedance hand, the ideal
/// servo, no delay, an undamped contact. After the contact the hand reads 0 at every
/// sample and drifts at its held command `v_c = ẋ_h(t_e)` (the recurrence of
/// [`free_hand_closed_form`]), the target at `ẋ_t(t_e)`, slower: the gap grows at
/// `ẋ_h − ẋ_t`, so `W = t_e + D/(ẋ_h − ẋ_t)`. The ideal servo is a velocity source: a
/// catch at `t_c ∈ (t_e, W)` leaves the pair at `v_p = ẋ_h`, `|J| = m_t·(ẋ_h − ẋ_t)`;
/// held, nothing is read (no stiffness, no damping, the sensor reads 0 between the
/// samples), so the pair drifts at `v_p` for ever: held stroke unbounded, peak load
/// impulsive (`None`), the held loop's map `[[1, T], [0, 1]]` of spectral radius 1.
#[test]
fn a_free_hand_with_the_ideal_servo_catches_and_drifts_as_derived_by_hand() {
    let (m_i, m_t, k_c, v0, depth) = (10.0, 50.0, 5e4, 0.1, 0.01);
    let s = Scenario::new(
        Impedance::new(m_i, 0.0, 0.0),
        Target::new(m_t, v0),
        Contact::new(k_c, 0.0, SeparationRule::Penetration),
    );
    for (rate, phase) in [(100.0, 0.0), (333.0, 0.25), (2e3, 0.6)] {
        let (te, vt, vh) = free_hand_closed_form(m_i, m_t, k_c, v0, rate, phase);
        assert!(
            vh > vt && vt > 0.0,
            "{rate}: the hand leaves the target behind"
        );
        let w = te + depth / (vh - vt);
        let what = format!("rate {rate} phase {phase}");
        // A closing apart, before the window's end: caught.
        let tc = te + 0.5 * (w - te);
        let c = Controller::new(rate).phase(phase);
        let run = realized_run(&s.with_grasp(Some(vmitune::Grasp::new(tc, depth))), c);
        assert_eq!(run.contacts.len(), 1, "{what}");
        let k = run.capture.expect("a grasp has a capture");
        assert_rel(k.window.unwrap(), w, 1e-12, &format!("{what}: W"));
        assert!(k.captured(), "{what}");
        let held = k.held.unwrap();
        assert_rel(held.velocity, vh, 1e-12, &format!("{what}: v_p"));
        assert_rel(
            k.catch_impulse.unwrap(),
            m_t * (vh - vt),
            1e-10,
            &format!("{what}: |J|"),
        );
        assert_rel(
            k.gap_at_closure.unwrap(),
            (vh - vt) * (tc - te),
            1e-9,
            &format!("{what}: gap"),
        );
        assert_eq!(held.stroke, None, "{what}: drifting for ever");
        assert_eq!(held.peak_load, None, "{what}: impulsive");
        // v_p > STOP_TOLERANCE·v0: never settles.
        assert!(vh > 0.05 * v0);
        assert_eq!(held.settling_time, None, "{what}");
        let l = k.held_loop.unwrap();
        assert!(
            l.stable && (l.spectral_radius - 1.0).abs() < 1e-9,
            "{what}: {l:?}"
        );
        assert_eq!(l.end, vmitune::capture::HeldEnd::Drifting, "{what}");
        assert_rel(l.final_velocity, vh, 1e-12, &format!("{what}: drift"));
        // A closing after the window's end: escaped.
        let late = realized_run(&s.with_grasp(Some(vmitune::Grasp::new(1.5 * w, depth))), c);
        let k = late.capture.unwrap();
        assert_rel(k.window.unwrap(), w, 1e-12, &format!("{what}: W (late)"));
        assert!(!k.captured() && k.held.is_none(), "{what}");
    }
}

/// The closed form of the held loop with a servo, a free hand and no delay (section 11):
/// with `a = e^(−ω_p·T)`, `β = T·m_t·ω_p/m_i` and `e = ẋ − v_c`, between samples `e`
/// shrinks by `a`, at a sample `v_c` grows by `β·e`: the map on `(ẋ, v_c)` has
/// eigenvalues 1 and `a·(1 − β)`, and from `e_0 = v_p − v_c` at the catch and the first
/// sample `τ_0` after it the pair ends drifting at
/// `v_c + β·e_0·e^(−ω_p·τ_0)/(1 − a·(1 − β))`, its peak load
/// `m_t·ω_p·|e_0|·max(1, |1 − β|·e^(−ω_p·τ_0))`; `v_p = (m_a·ẋ_h + m_t·ẋ_t)/(m_a + m_t)`.
#[test]
fn the_held_loop_of_a_free_hand_with_a_servo_follows_its_closed_form() {
    use vmitune::capture::{ControllerState, HeldEnd, realized_held};
    let (m_i, m_t, v0) = (10.0, 50.0, 0.1);
    let hand = Impedance::new(m_i, 0.0, 0.0);
    let x = vmitune::State::new(0.002, -0.001, 0.03, -0.02);
    let tc = 0.7;
    let mut cases = 0;
    for (rate, ws, ma) in [(100.0, 50.0, 2.0), (250.0, 500.0, 20.0), (1e3, 40.0, 100.0)] {
        for (command, lag) in [(0.025, 0.3), (0.01, 0.0), (0.04, 0.999)] {
            let c = Controller::new(rate).servo(ws, ma);
            let t = 1.0 / rate;
            let state = ControllerState {
                command,
                line: Vec::new(),
                next_sample: tc + lag * t,
            };
            let (vp, held, l) = realized_held(&hand, &c, m_t, v0, 0.05 * v0, &x, &state, tc);
            let what = format!("rate {rate} servo {ws} {ma} command {command} lag {lag}");
            let om = ma * ws / (ma + m_t);
            let (a, beta) = ((-om * t).exp(), t * m_t * om / m_i);
            assert_rel(vp, (ma * x[2] + m_t * x[3]) / (ma + m_t), 1e-14, &what);
            assert_rel(
                l.spectral_radius,
                1f64.max(a * (1.0 - beta).abs()),
                1e-9,
                &what,
            );
            let stable = a * (1.0 - beta).abs() < 1.0;
            assert_eq!(l.stable, stable, "{what}");
            if !stable {
                assert_eq!(l.end, HeldEnd::Unstable, "{what}");
                assert!(held.stroke.is_none() && held.peak_load.is_none(), "{what}");
                continue;
            }
            let (e0, g0) = (vp - command, (-om * lag * t).exp());
            let drift = command + beta * e0 * g0 / (1.0 - a * (1.0 - beta));
            assert_eq!(l.end, HeldEnd::Drifting, "{what}");
            assert!(
                (l.final_velocity - drift).abs() <= 1e-11 * v0,
                "{what}: {l:?} {drift}"
            );
            assert_rel(
                held.peak_load.unwrap(),
                m_t * om * e0.abs() * 1f64.max((1.0 - beta).abs() * g0),
                1e-12,
                &format!("{what}: peak load"),
            );
            // Drifting at v_c ≠ 0: the held stroke unbounded.
            assert_eq!(held.stroke, None, "{what}");
            cases += 1;
        }
    }
    assert!(cases >= 6, "{cases}");
}

/// A loop stable in contact and apart can be unstable holding the target's mass: a
/// light impedance mass reading the held target's inertial load through a fast servo
/// (`β = T·m_t·ω_p/m_i ≫ 1`). Reported as such, its held stroke, settling time and peak
/// load `None`, and `simulate` says so (a warning, the reasons).
#[test]
fn an_unstable_held_loop_is_reported_as_such() {
    let (m_i, m_t, v0) = (1.0, 50.0, 0.1);
    let s = Scenario::new(
        Impedance::new(m_i, 0.0, 0.0),
        Target::new(m_t, v0),
        Contact::new(100.0, 0.0, SeparationRule::Penetration),
    )
    .with_grasp(Some(vmitune::Grasp::new(0.05, 0.01)));
    let (rate, ws, ma) = (100.0, 300.0, 1.0);
    let c = Controller::new(rate).servo(ws, ma);
    let (run, l) = realize(&s.with_controller(Some(c)), &SimulationSettings::default()).unwrap();
    assert!(l.stable, "in contact and apart: {l:?}");
    let k = run.capture.unwrap();
    assert!(k.captured());
    let held = k.held.unwrap();
    let hl = k.held_loop.unwrap();
    let (t, om) = (1.0 / rate, ma * ws / (ma + m_t));
    let radius = (-om * t).exp() * (1.0 - t * m_t * om / m_i).abs();
    assert!(radius > 1.0);
    assert_rel(hl.spectral_radius, radius, 1e-9, "held radius");
    assert!(!hl.stable && hl.end == vmitune::capture::HeldEnd::Unstable);
    assert_eq!(
        (held.stroke, held.settling_time, held.peak_load),
        (None, None, None)
    );
    assert_eq!(k.total_stroke(), None);
    // The CLI: the reasons and the warning.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_vmitune"))
        .args([
            "simulate",
            "--mi",
            "1",
            "--di",
            "0",
            "--ki",
            "0",
            "--mt",
            "50",
            "--v0",
            "0.1",
            "--kc",
            "100",
            "--closing-time",
            "0.05",
            "--capture-depth",
            "0.01",
            "--control-rate",
            "100",
            "--servo-bandwidth",
            "300",
            "--arm-mass",
            "1",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let h = &v["realized"]["capture"]["held"];
    assert_eq!(h["held_loop"]["stable"], false, "{h}");
    assert_eq!(h["held_loop"]["end"], "unstable", "{h}");
    for f in ["stroke", "settling_time", "peak_load"] {
        assert!(h[f].is_null(), "{f}: {h}");
        assert!(
            h["undefined"][f]
                .as_str()
                .unwrap()
                .contains("held loop is unstable"),
            "{f}: {h}"
        );
    }
    assert!(
        v["realized"]["capture"]["undefined"]["total_stroke"]
            .as_str()
            .unwrap()
            .contains("held loop is unstable"),
        "{}",
        v["realized"]["capture"]
    );
    assert!(
        v["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .any(|w| w.as_str().unwrap().contains("held loop is unstable")),
        "{}",
        v["warnings"]
    );
    // The ideal impedance's capture beside it is a number.
    assert!(v["capture"]["held"]["peak_load"].is_number());
}

/// The realized capture sequence against the independent RK4 integrator
/// (tests/common/sampled_reference.rs, [`Setup::capture`]): the window, the catch and the
/// held phase (stroke; with a servo the peak load) to 1e-9 relative, over rates, delays,
/// servos, clock phases and closings in contact and apart.
#[test]
fn the_realized_capture_agrees_with_an_independent_rk4_integrator() {
    let depth = 0.005;
    let (mut cases, mut worst) = (0, 0.0f64);
    for rate in [200.0, 1000.0] {
        for delay in [0u32, 1] {
            for servo in [None, Some((50.0, 2.0)), Some((150.0, 10.0))] {
                for (tc, phase) in [(0.05, 0.0), (0.2, 0.37)] {
                    let (s, setup) = reference_case(rate, delay, servo, phase);
                    let sc = s.with_grasp(Some(vmitune::Grasp::new(tc, depth)));
                    let (run, l) = realize(&sc, &SimulationSettings::default()).unwrap();
                    let what =
                        format!("rate {rate} delay {delay} servo {servo:?} t_c {tc} phase {phase}");
                    if !l.stable {
                        eprintln!("{what}: unstable loop");
                        assert!(run.capture.is_none(), "{what}");
                        continue;
                    }
                    let k = run.capture.expect("a grasp has a capture");
                    let r = setup.capture(tc, depth, 20.0, 4.0);
                    let mut rel = |got: f64, want: f64, what: &str| {
                        let e = (got - want).abs() / want.abs();
                        worst = worst.max(e);
                        assert!(e <= 1e-9, "{what}: {got} vs {want} ({e:e})");
                    };
                    match (k.window, r.window) {
                        (Ok(w), Some(rw)) => rel(w, rw, &format!("{what}: W")),
                        (got, want) => panic!("{what}: W {got:?} vs {want:?}"),
                    }
                    if !k.captured() {
                        eprintln!("{what}: not caught");
                        continue;
                    }
                    let h = k.held.unwrap();
                    let hl = k.held_loop.unwrap();
                    rel(h.velocity, r.velocity, &format!("{what}: v_p"));
                    rel(k.catch_impulse.unwrap(), r.impulse, &format!("{what}: |J|"));
                    if !hl.stable {
                        eprintln!("{what}: unstable held loop");
                        assert!(h.stroke.is_none(), "{what}");
                        continue;
                    }
                    rel(
                        h.stroke.unwrap(),
                        r.held_stroke,
                        &format!("{what}: held stroke"),
                    );
                    match servo {
                        Some(_) => rel(
                            h.peak_load.unwrap(),
                            r.peak_load,
                            &format!("{what}: peak load"),
                        ),
                        None => assert_eq!(h.peak_load, None, "{what}"),
                    }
                    cases += 1;
                }
            }
        }
    }
    eprintln!("{cases} caught cases, worst relative error {worst:e}");
    assert!(cases >= 16, "{cases}");
}

/// As `f_c → ∞` with no delay and the ideal servo (the limit `ω_s → ∞`), the run up to
/// the closing converges to the ideal impedance's at first order in `T`: the window, the
/// relative speed at the closing and the stroke before it; the catch and the held phase
/// converge to the realized hand's own limit (section 11): the ideal servo is a velocity
/// source, `v_p = ẋ_h(t_c)`, and the sensor reads no load between its jumps, so the held
/// pair follows the impedance `m_i·ẍ + d_i·ẋ + k_i·x = 0` from the ideal run's state at
/// `t_c` (section 10's held phase with the target's mass unfelt), again at first order.
/// `t_c` falls on a sample at every rate, so the error's sawtooth has the same phase.
#[test]
fn the_realized_capture_converges_at_first_order_as_the_rate_grows() {
    let s = Scenario::paper_fig5();
    let (tc, depth) = (0.03, 0.002);
    let g = s.with_grasp(Some(vmitune::Grasp::new(tc, depth)));
    let ideal = simulate(&g, &SimulationSettings::default())
        .unwrap()
        .capture
        .unwrap();
    assert!(ideal.captured());
    // The ideal run's state at t_c (in contact there): a run with that horizon.
    let at = simulate(&s, &SimulationSettings::default().horizon(Some(tc))).unwrap();
    assert!((at.final_time - tc).abs() < 1e-12);
    let x = at.final_state;
    let limit = vmitune::capture::held_phase(&s.hand, 0.0, x[0], x[2], 0.05 * 0.1);
    let quantities = |k: &vmitune::Capture| {
        let h = k.held.unwrap();
        [
            k.window.unwrap(),
            k.relative_speed_at_closure.unwrap(),
            k.stroke_before.unwrap(),
            h.velocity,
            h.stroke.unwrap(),
        ]
    };
    let want = {
        let i = quantities(&ideal);
        [i[0], i[1], i[2], x[2], limit.stroke.unwrap()]
    };
    let errors: Vec<[f64; 5]> = [1e3, 2e3, 4e3]
        .iter()
        .map(|&r| {
            let k = realized_run(&g, Controller::new(r)).capture.unwrap();
            assert!(k.captured());
            let q = quantities(&k);
            std::array::from_fn(|i| (q[i] - want[i]).abs() / want[i].abs())
        })
        .collect();
    let names = ["W", "|δ̇(t_c)|", "stroke before", "v_p", "held stroke"];
    for (i, name) in names.iter().enumerate() {
        let e: Vec<f64> = errors.iter().map(|e| e[i]).collect();
        eprintln!("{name}: relative errors at 1, 2, 4 kHz {e:?}");
        for w in e.windows(2) {
            let ratio = w[0] / w[1];
            assert!((1.8..2.2).contains(&ratio), "{name}: {e:?}");
        }
        assert!(e[2] < 1e-2, "{name}: {e:?}");
    }
}

/// The capture sequence's side propagations leave the realized run as it is without
/// fingers, to the bit (section 11, "The realized capture sequence"): its contacts, final
/// state and time, stop reason and stroke, whether the closing falls in contact, apart, or
/// after the run's end.
#[test]
fn a_grasp_leaves_the_realized_run_as_it_is_to_the_bit() {
    let mut cases = 0;
    for (rate, delay, servo) in [
        (1000.0, 0, None),
        (500.0, 1, Some((150.0, 10.0))),
        (2000.0, 2, Some((50.0, 2.0))),
    ] {
        let (s, _) = reference_case(rate, delay, servo, 0.3);
        let (plain, _) = realize(&s, &SimulationSettings::default()).unwrap();
        for (tc, depth) in [(0.02, 0.001), (0.3, 0.005), (40.0, 0.05)] {
            let g = s.with_grasp(Some(vmitune::Grasp::new(tc, depth)));
            let (run, _) = realize(&g, &SimulationSettings::default()).unwrap();
            let what = format!("rate {rate} delay {delay} servo {servo:?} t_c {tc}");
            assert!(run.capture.is_some(), "{what}");
            assert_eq!(run.contacts, plain.contacts, "{what}");
            assert_eq!(run.final_state, plain.final_state, "{what}");
            assert_eq!(run.final_time, plain.final_time, "{what}");
            assert_eq!(run.stop_reason, plain.stop_reason, "{what}");
            assert_eq!(run.stroke, plain.stroke, "{what}");
            cases += 1;
        }
    }
    assert_eq!(cases, 9);
}

/// A held loop that is stable but not at rest within `MAX_HELD_PERIODS` (a lightly damped
/// held pair at a high rate) claims no bound: its held stroke, settling time and peak load
/// are `None`, with the reason (section 11, "The realized capture sequence").
#[test]
fn a_held_pair_not_at_rest_within_the_period_budget_claims_no_bound() {
    use vmitune::capture::{ControllerState, HeldEnd, MAX_HELD_PERIODS, realized_held};
    // A stiff servo: about (m_i + m_t)·ẍ + d_i·ẋ + k_i·x = 0, a decay time
    // 2·(m_i + m_t)/d_i = 1.2e5 s, far beyond 1e7 periods of 10 µs.
    let hand = Impedance::new(10.0, 1e-3, 50.0);
    let c = Controller::new(1e5).servo(1e4, 100.0);
    let x = vmitune::State::new(0.001, 0.0, 0.01, 0.01);
    let state = ControllerState {
        command: 0.01,
        line: Vec::new(),
        next_sample: 1.0,
    };
    let (_, held, l) = realized_held(&hand, &c, 50.0, 0.1, 0.005, &x, &state, 1.0);
    assert!(l.stable, "{l:?}");
    assert_eq!(l.end, HeldEnd::Budget);
    assert_eq!(l.periods, MAX_HELD_PERIODS);
    assert_eq!(
        (held.stroke, held.settling_time, held.peak_load),
        (None, None, None)
    );
    assert!(l.end.reason().contains("1e7 control periods"));
}

/// A quick validate of the shipped controller problem's recommended design.
const VALIDATE_SHIPPED_DESIGN: [&str; 9] = [
    "validate",
    "--problem",
    "problems/controlled-capture.json",
    "--design",
    "10.5374,580.288,80.5036",
    "--samples",
    "5",
    "--sweep-points",
    "2",
];

/// The shipped controller problem's recommended design bounces the target with its ideal
/// impedance: the report says the realized hand keeps the margin only through the
/// controller, so the minimum control rate is no safe floor (it fails at 300 Hz).
#[test]
fn a_design_that_holds_only_through_the_controller_is_flagged() {
    let args = VALIDATE_SHIPPED_DESIGN;
    let v = common::cli::json_of(&[&args[..], &["--json"]].concat());
    assert_eq!(v["pass"], true);
    assert_eq!(v["realization"]["ideal_keeps_margin"], false);
    assert_eq!(v["realization"]["realized_keeps_margin"], true);
    assert!(v["realization"]["ideal_e_r"].as_f64().unwrap() > 0.0);
    let (code, out, _) = common::cli::vmitune(&args);
    assert_eq!(code, 0);
    assert!(
        out.contains("warning    the ideal impedance does not keep the margin"),
        "{out}"
    );
    // And indeed, faster fails.
    let (code, out, _) = common::cli::vmitune(&[&args[..], &["--control-rate", "300"]].concat());
    assert_eq!(code, 1, "{out}");
}

/// With an uncertain clock phase every case names its phase (JSON `control_phase`, the
/// CSV's `control_phase [periods]`, the text's worst case), and `--control-phase`
/// reproduces the worst case.
#[test]
fn every_case_names_its_clock_phase_and_the_worst_case_is_reproduced_by_it() {
    let dir = common::tempdir::TempDir::new("realized-phase");
    let csv = dir.path("cases.csv");
    let base = VALIDATE_SHIPPED_DESIGN;
    let v = common::cli::json_of(&[&base[..], &["--json", "--cases-csv", &csv]].concat());
    let worst = &v["worst_case"];
    let phase = worst["control_phase"]
        .as_f64()
        .expect("the worst case's phase");
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = header
        .iter()
        .position(|h| *h == "control_phase [periods]")
        .unwrap();
    assert_eq!(header[col + 1], "spectral_radius [-]");
    let phases: Vec<f64> = lines
        .map(|l| l.split(',').nth(col).unwrap().parse().unwrap())
        .collect();
    assert!(
        phases.iter().any(|&p| p != phases[0]),
        "the phase is swept: {phases:?}"
    );
    assert!(phases.iter().all(|p| (0.0..0.9 + 1e-12).contains(p)));
    // The worst case again, its target and contact fixed and its clock phase given.
    let m_t = worst["target_mass"].as_f64().unwrap();
    let v0 = worst["approach_speed"].as_f64().unwrap();
    let again = common::cli::json_of(&[
        "simulate",
        "--problem",
        "problems/controlled-capture.json",
        "--design",
        "10.5374,580.288,80.5036",
        "--mt",
        &m_t.to_string(),
        "--v0",
        &v0.to_string(),
        "--control-phase",
        &phase.to_string(),
        "--json",
    ]);
    assert_eq!(again["realized"]["e_r"], worst["e_r"], "{again} {worst}");
    let (_, out, _) = common::cli::vmitune(&base);
    assert!(
        out.contains(&format!(
            "clock phase {} periods",
            vmitune::report::fmt_sig(phase, 6)
        )),
        "{out}"
    );
}

/// A free hand with the ideal servo and a delay line holds the target in a drifting pair:
/// its held loop's radius is 1 exactly for every delay (a Jordan block of eigenvalue 1
/// and a nilpotent line), not the infinity of a QR iteration that stalls on that map
/// (delays 3, 7, 9, 15) nor a computed defective 1 + 1e-8.
#[test]
fn a_free_hand_with_a_delay_line_holds_in_a_neutral_loop() {
    let free = Impedance::new(10.0, 0.0, 0.0);
    for delay in 0..=16 {
        let c = Controller::new(120.0).delay(delay);
        assert_eq!(
            vmitune::capture::held_radius(&free, &c, 50.0),
            1.0,
            "delay {delay}"
        );
    }
    // With a damper the loop is not defective: computed, stable, below 1.
    let damped = Impedance::new(10.0, 30.0, 0.0);
    for delay in [0, 3, 7] {
        let c = Controller::new(120.0).delay(delay);
        let r = vmitune::capture::held_radius(&damped, &c, 50.0);
        assert!(r.is_finite() && r <= 1.0 + 1e-9, "delay {delay}: {r}");
    }
}

/// A capture window whose end the realized engine cannot locate within its budget (a
/// 10 m capture depth at 100 kHz) fails the validation, and the case it comes from is a
/// failing case with that reason: the report's counts agree with its verdict.
#[test]
fn an_unlocated_capture_window_fails_its_own_case() {
    let v = common::cli::run_with_timeout(
        &[
            "validate",
            "--problem",
            "problems/paper-target.json",
            "--design",
            "40.8214,44.1635,710.764",
            "--capture-depth",
            "10",
            "--control-rate",
            "100000",
            "--samples",
            "5",
            "--sweep-points",
            "2",
            "--json",
        ],
        std::time::Duration::from_secs(60),
    );
    assert_eq!(v.code, Some(1), "{}", v.stderr);
    let j: serde_json::Value = serde_json::from_str(&v.stdout).unwrap();
    assert_eq!(j["pass"], false);
    assert!(j["failure_count"].as_u64().unwrap() >= 1, "{j}");
    let reasons = j["failures"][0]["reasons"].to_string();
    assert!(
        reasons.contains("not located within the engine's sampling budget"),
        "{reasons}"
    );
}
