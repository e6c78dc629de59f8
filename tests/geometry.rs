//! A rigid target's effective mass along the contact normal and the spin a normal
//! impulse imparts (`vmitune::geometry`), against hand-computed cases; and the shipped
//! problem that uses a target geometry with a nonlinear contact law.

mod common;
use common::cli::{json_of, root, vmitune};

use nalgebra::{Matrix3, Rotation3, Vector3};
use vmitune::collision;
use vmitune::contact_law::ContactLaw;
use vmitune::geometry::{RigidTarget, TargetGeometry};
use vmitune::{Impedance, Scenario, SeparationRule, SimulationSettings};

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Uniform box of mass `m` and edges `a, b, c` along x, y, z: `J = m/12·diag(b²+c², a²+c², a²+b²)`.
fn box_inertia(m: f64, a: f64, b: f64, c: f64) -> [[f64; 3]; 3] {
    [
        [m * (b * b + c * c) / 12.0, 0.0, 0.0],
        [0.0, m * (a * a + c * c) / 12.0, 0.0],
        [0.0, 0.0, m * (a * a + b * b) / 12.0],
    ]
}

#[test]
fn contact_through_the_centre_of_mass_gives_the_mass() {
    let j = box_inertia(200.0, 1.0, 0.8, 0.6);
    for (r, n) in [
        ([0.5, 0.0, 0.0], [-1.0, 0.0, 0.0]),
        ([0.5, 0.4, 0.3], [-0.5, -0.4, -0.3]),
        ([0.0, 0.0, -0.3], [0.0, 0.0, 2.5]),
        ([0.0, 0.0, 0.0], [1.0, 1.0, 1.0]),
    ] {
        let g = TargetGeometry::new(j, r, n);
        let m = g.effective_mass(200.0).unwrap();
        assert!(rel(m, 200.0) < 1e-12, "{r:?} {n:?}: {m}");
        let w = g.spin_imparted(3.0).unwrap();
        assert!(w.norm() < 1e-15, "{w}");
    }
}

#[test]
fn offset_contact_on_a_box() {
    // Box 2 × 1 × 0.5 m, 120 kg: J_zz = 120·(4 + 1)/12 = 50 kg·m². Contact on the +x face
    // at y = 0.3, normal impulse along −x: r × n = (0, 0, 0.3), so
    // m_eff = 1/(1/120 + 0.09/50) = 1/(0.008333… + 0.0018) = 98.684210526… kg
    // (exactly 6000/60.8), and Δω = (0, 0, 0.3/50)·P.
    let (m, a, b, c) = (120.0, 2.0, 1.0, 0.5);
    let g = TargetGeometry::new(box_inertia(m, a, b, c), [1.0, 0.3, 0.0], [-1.0, 0.0, 0.0]);
    let expected = 1.0 / (1.0 / 120.0 + 0.09 / 50.0);
    assert!(rel(expected, 6000.0 / 60.8) < 1e-15);
    assert!(rel(g.effective_mass(m).unwrap(), expected) < 1e-12);
    let w = g.spin_imparted(2.0).unwrap();
    assert!(
        (w - Vector3::new(0.0, 0.0, 0.6 / 50.0)).norm() < 1e-15,
        "{w}"
    );

    // The same face, the normal tilted 45° in the x–y plane at the corner (1, 0.5, 0):
    // n = (−1, −1, 0)/√2, r × n = (0, 0, (−1 + 0.5)/√2) = (0, 0, −0.5/√2):
    // m_eff = 1/(1/120 + 0.125/50).
    let g = TargetGeometry::new(box_inertia(m, a, b, c), [1.0, 0.5, 0.0], [-1.0, -1.0, 0.0]);
    let expected = 1.0 / (1.0 / 120.0 + 0.125 / 50.0);
    assert!(rel(g.effective_mass(m).unwrap(), expected) < 1e-12);
    let w = g.spin_imparted(1.0).unwrap();
    assert!(
        (w - Vector3::new(0.0, 0.0, -0.5 / 2f64.sqrt() / 50.0)).norm() < 1e-15,
        "{w}"
    );
}

#[test]
fn full_inertia_tensor_by_hand() {
    // J = [[2, −0.5, 0], [−0.5, 3, 0], [0, 0, 4]] (principal moments 2.5 ∓ √0.5 and 4),
    // r = (0, 0, 1), n = (1, 0, 0): r × n = (0, 1, 0). The x–y block's inverse is
    // [[3, 0.5], [0.5, 2]]/5.75, so J⁻¹(r×n) = (2/23, 8/23, 0) and
    // m_eff = 1/(1/10 + 8/23) = 230/103 kg.
    let g = TargetGeometry::new(
        [[2.0, -0.5, 0.0], [-0.5, 3.0, 0.0], [0.0, 0.0, 4.0]],
        [0.0, 0.0, 1.0],
        [1.0, 0.0, 0.0],
    );
    assert!(rel(g.effective_mass(10.0).unwrap(), 230.0 / 103.0) < 1e-12);
    let w = g.spin_imparted(23.0).unwrap();
    assert!((w - Vector3::new(2.0, 8.0, 0.0)).norm() < 1e-13, "{w}");
    // The normal's length does not matter.
    let g5 = TargetGeometry::new(g.inertia, g.contact_point, [5.0, 0.0, 0.0]);
    assert!(rel(g5.effective_mass(10.0).unwrap(), 230.0 / 103.0) < 1e-12);
}

#[test]
fn effective_mass_is_frame_invariant_and_consistent_with_the_impulse_response() {
    let j0 = Matrix3::new(16.7, 0.0, 0.5, 0.0, 22.7, -0.3, 0.5, -0.3, 27.3);
    let r0 = Vector3::new(0.5, 0.2, 0.1);
    let n0 = Vector3::new(-1.0, 0.1, 0.05);
    let to = |m: &Matrix3<f64>| -> [[f64; 3]; 3] {
        std::array::from_fn(|i| std::array::from_fn(|k| m[(i, k)]))
    };
    let g0 = TargetGeometry::new(to(&j0), r0.into(), n0.into());
    let m0 = g0.effective_mass(200.0).unwrap();
    assert!(m0 < 200.0 && m0 > 100.0, "{m0}");
    let w0 = g0.spin_imparted(1.0).unwrap();
    let rot = Rotation3::from_euler_angles(0.3, -1.1, 2.0);
    let rm = rot.matrix();
    let j1 = rm * j0 * rm.transpose();
    let g1 = TargetGeometry::new(to(&j1), (rm * r0).into(), (rm * n0).into());
    assert!(rel(g1.effective_mass(200.0).unwrap(), m0) < 1e-12);
    let w1 = g1.spin_imparted(1.0).unwrap();
    assert!(
        (w1 - rm * w0).norm() < 1e-12 * w0.norm(),
        "{w1} vs {}",
        rm * w0
    );
    // An impulse P along n at r changes the contact point's normal velocity by P/m_eff:
    // Δv_cm·n + (Δω × r)·n, with Δv_cm = P·n/m.
    let n = n0.normalize();
    let p = 4.0;
    let dv = n * p / 200.0 + g0.spin_imparted(p).unwrap().cross(&r0);
    assert!(rel(dv.dot(&n), p / m0) < 1e-12);
    // And the angular momentum about the centre of mass changes by r × (P·n).
    let dl = j0 * g0.spin_imparted(p).unwrap();
    assert!((dl - r0.cross(&(n * p))).norm() < 1e-12);
}

#[test]
fn rigid_target_reports_the_spin_of_a_contact() {
    let t = RigidTarget::new(
        120.0,
        TargetGeometry::new(
            box_inertia(120.0, 2.0, 1.0, 0.5),
            [1.0, 0.3, 0.0],
            [-1.0, 0.0, 0.0],
        ),
    )
    .unwrap();
    let m_eff = 1.0 / (1.0 / 120.0 + 0.09 / 50.0);
    // The target slows from 0.1 to 0.04 m/s along the normal: P = m_eff·0.06.
    let imp = t.imparted(0.1, 0.04).unwrap();
    assert!(rel(imp.impulse, m_eff * 0.06) < 1e-12);
    assert!(rel(imp.spin[2], 0.3 * m_eff * 0.06 / 50.0) < 1e-12);
    assert!(rel(imp.spin_rate, imp.spin[2].abs()) < 1e-15);
    assert!(rel(imp.velocity_change[0], -m_eff * 0.06 / 120.0) < 1e-12);
}

#[test]
fn bad_geometry_is_refused_naming_the_field() {
    let ok = box_inertia(10.0, 1.0, 1.0, 1.0);
    let cases: [(TargetGeometry, &str); 6] = [
        (
            TargetGeometry::new(
                [[1.0, 0.2, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
                [0.0; 3],
                [1.0, 0.0, 0.0],
            ),
            "symmetric",
        ),
        (
            TargetGeometry::new(
                [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]],
                [0.0; 3],
                [1.0, 0.0, 0.0],
            ),
            "positive definite",
        ),
        (
            TargetGeometry::new(
                [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 3.0]],
                [0.0; 3],
                [1.0, 0.0, 0.0],
            ),
            "sum of",
        ),
        (
            TargetGeometry::new(ok, [0.0; 3], [0.0, 0.0, 0.0]),
            "target.geometry.normal",
        ),
        (
            TargetGeometry::new(ok, [f64::NAN, 0.0, 0.0], [1.0, 0.0, 0.0]),
            "contact_point[0]",
        ),
        (
            TargetGeometry::new(
                [[1.0, 0.0, 0.0], [0.0, f64::INFINITY, 0.0], [0.0, 0.0, 1.0]],
                [0.0; 3],
                [1.0, 0.0, 0.0],
            ),
            "target.geometry.inertia",
        ),
    ];
    for (g, needle) in cases {
        let err = g.effective_mass(10.0).unwrap_err().to_string();
        assert!(err.contains(needle), "{g:?}: {err}");
        assert!(g.validate().is_err());
    }
    let err = TargetGeometry::new(ok, [0.0; 3], [1.0, 0.0, 0.0])
        .effective_mass(-1.0)
        .unwrap_err()
        .to_string();
    assert!(err.contains("target.mass"), "{err}");
}

#[test]
fn geometry_parses_and_refuses_unknown_fields() {
    let g: TargetGeometry = serde_json::from_str(
        r#"{"inertia": [[2, -0.5, 0], [-0.5, 3, 0], [0, 0, 4]], "contact_point": [0, 0, 1], "normal": [1, 0, 0]}"#,
    )
    .unwrap();
    assert!(rel(g.effective_mass(10.0).unwrap(), 230.0 / 103.0) < 1e-12);
    let err = serde_json::from_str::<TargetGeometry>(
        r#"{"inertia": [[1,0,0],[0,1,0],[0,0,1]], "contact_point": [0,0,1], "normal": [1,0,0], "normals": 1}"#,
    )
    .unwrap_err();
    assert!(err.to_string().contains("normals"), "{err}");
    assert!(
        serde_json::from_str::<TargetGeometry>(
            r#"{"inertia": [[1,0,0],[0,1,0]], "contact_point": [0,0,1], "normal": [1,0,0]}"#
        )
        .is_err()
    );
}

#[test]
fn the_shipped_problem_uses_a_geometry_and_a_nonlinear_law() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/hertz-geometry.json");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let geometry: TargetGeometry =
        serde_json::from_value(v["target"]["geometry"].clone()).expect("target.geometry");
    let law: ContactLaw = serde_json::from_value(v["contact"]["law"].clone()).expect("contact.law");
    assert!(!law.is_linear());
    let mass = v["target"]["mass"].as_f64().unwrap();
    let v0 = v["target"]["approach_speed"].as_f64().unwrap();
    let target = RigidTarget::new(mass, geometry).unwrap();
    let m_eff = target.effective_mass().unwrap();
    assert!(
        m_eff < 0.9 * mass,
        "{m_eff}: the contact is meant to be off-centre"
    );
    // A hand that the boundary says captures the target, simulated through the law.
    let b = collision::matching_boundary(&law, SeparationRule::Penetration, m_eff, v0).unwrap();
    let limit = b.virtual_mass_limit.unwrap();
    let s = Scenario::new(
        Impedance::new(0.5 * limit, 0.0, 0.0),
        vmitune::Target::new(m_eff, v0),
        vmitune::Contact::new(1.0, 0.0, SeparationRule::Penetration),
    );
    let sim = vmitune::simulate_with(
        vmitune::EngineKind::RungeKutta,
        &s.with_law(law),
        &SimulationSettings::default(),
    )
    .unwrap();
    let c = sim.first_contact();
    assert!(c.e_r.unwrap() < 0.0, "{c:?}");
    let imp = target
        .imparted(c.target_velocity_before, c.target_velocity_after.unwrap())
        .unwrap();
    assert!(imp.impulse > 0.0 && imp.spin_rate > 0.0, "{imp:?}");
}

// ---------------------------------------------------------------------------------------
// A geometry in problem files: it changes only m_t, so every command takes it.

const MICROSAT: &str = "problems/microsat-offset-contact.json";

/// The microsatellite's effective mass written out: `r × n = (0, −z, y)` for
/// `n = (−1, 0, 0)`, `r = (0.5, y, z)`, and `J⁻¹` by hand from its x–z block.
fn microsat_effective_mass(m: f64) -> f64 {
    let (y, z) = (0.05, -0.02);
    let (jxx, jxz, jyy, jzz) = (16.67, 0.4, 22.67, 27.33);
    let det = jxx * jzz - jxz * jxz;
    // lever l = (0, −z, y): lᵀJ⁻¹l = z²/J_yy + y²·J_xx/det.
    let q = z * z / jyy + y * y * jxx / det;
    1.0 / (1.0 / m + q)
}

#[test]
fn a_geometry_only_problem_reduces_the_target_everywhere() {
    use vmitune::design::DesignProblem;
    use vmitune::problem::ProblemFile;
    let file = ProblemFile::load(&root().join(MICROSAT)).unwrap();
    assert!(file.contact.law.is_none() && file.target.geometry.is_some());
    let m_eff = microsat_effective_mass(200.0);
    assert!(m_eff < 0.99 * 200.0, "{m_eff}: the contact is off-centre");
    // The scenario's m_t is the effective mass (the hand is any).
    let o = vmitune::problem::ScenarioOverrides {
        hand_mass: Some(90.0),
        hand_damping: Some(2000.0),
        hand_stiffness: Some(5000.0),
        ..Default::default()
    };
    let s = file.scenario(&o).unwrap();
    assert!(
        rel(s.target.mass, m_eff) < 1e-12,
        "{} vs {m_eff}",
        s.target.mass
    );
    // `--target-mass` is the body's mass too (inside the file's mass range [190, 210]:
    // a value outside its range is refused by every command, as by recommend).
    let o195 = vmitune::problem::ScenarioOverrides {
        target_mass: Some(195.0),
        ..o.clone()
    };
    let s195 = file.scenario(&o195).unwrap();
    assert!(rel(s195.target.mass, microsat_effective_mass(195.0)) < 1e-12);
    let o180 = vmitune::problem::ScenarioOverrides {
        target_mass: Some(180.0),
        ..o.clone()
    };
    assert_eq!(
        file.scenario(&o180).unwrap_err().to_string(),
        "target_mass = 180: expected a value inside its range [190, 210]"
    );
    // The design problem: nominal and range ends are effective masses; its problem file
    // gives the body back, so it round-trips.
    let p = DesignProblem::from_file(&file, &Default::default(), &Default::default()).unwrap();
    assert!(rel(p.nominal.target.mass, m_eff) < 1e-12);
    let r = p.uncertainty.target_mass.unwrap();
    assert!(rel(r.lo, microsat_effective_mass(190.0)) < 1e-12, "{r:?}");
    assert!(rel(r.hi, microsat_effective_mass(210.0)) < 1e-12, "{r:?}");
    let back = p.to_problem_file();
    assert_eq!(back.target.mass, Some(200.0));
    assert_eq!(back.target.geometry, file.target.geometry);
    let again = DesignProblem::from_file(&back, &Default::default(), &Default::default()).unwrap();
    assert_eq!(again, p);
}

#[test]
fn recommend_and_simulate_a_geometry_only_problem() {
    let rec = json_of(&[
        "recommend",
        "--problem",
        MICROSAT,
        "--grid",
        "8",
        "--samples",
        "16",
        "--json",
    ]);
    assert_eq!(rec["status"], "recommended", "{rec}");
    assert_eq!(rec["robust"]["pass"], true);
    // The boundary is the effective mass's: m_t/e with m_t = m_eff.
    let m_eff = microsat_effective_mass(200.0);
    let b = &rec["boundary"];
    let limit = b["virtual_mass_limit"].as_f64().unwrap();
    let e = b["restitution"].as_f64().unwrap();
    assert!(rel(limit * e, m_eff) < 1e-12, "{b}");
    // The report's inputs give the body and its geometry back.
    assert_eq!(rec["inputs"]["target"]["mass"], 200.0);
    assert!(rec["inputs"]["target"]["geometry"].is_object());
    assert!(rec["inputs"]["contact"].get("law").is_none());

    // simulate the recommended hand: the linear engine, plus the geometry's report.
    let h = &rec["recommended"];
    let (mi, di, ki) = (
        h["hand_mass"].to_string(),
        h["hand_damping"].to_string(),
        h["hand_stiffness"].to_string(),
    );
    let args = [
        "simulate",
        "--problem",
        MICROSAT,
        "--mi",
        &mi,
        "--di",
        &di,
        "--ki",
        &ki,
        "--json",
    ];
    let v = json_of(&args);
    assert!(
        v.get("contact_law").is_none(),
        "the linear law needs no echo"
    );
    let g = &v["target_geometry"];
    assert_eq!(g["body_mass"], 200.0);
    let file = vmitune::problem::ProblemFile::load(&root().join(MICROSAT)).unwrap();
    let target = RigidTarget::new(200.0, file.target_geometry().unwrap()).unwrap();
    assert_eq!(
        g["effective_mass"].as_f64().unwrap(),
        target.effective_mass().unwrap()
    );
    assert_eq!(
        v["scenario"]["target_mass"].as_f64().unwrap(),
        target.effective_mass().unwrap()
    );
    // The spin: J⁻¹·(r×n)·P, P = m_eff·(v_t − v_t') of the first contact, by nalgebra.
    let c = &v["contacts"][0];
    let p = m_eff
        * (c["target_velocity_before"].as_f64().unwrap()
            - c["target_velocity_after"].as_f64().unwrap());
    assert!(rel(g["impulse"].as_f64().unwrap(), p) < 1e-12);
    let j = Matrix3::new(16.67, 0.0, 0.4, 0.0, 22.67, 0.0, 0.4, 0.0, 27.33);
    let lever = Vector3::new(0.5, 0.05, -0.02).cross(&Vector3::new(-1.0, 0.0, 0.0));
    let w = j.try_inverse().unwrap() * lever * p;
    let got: Vec<f64> = g["spin_imparted"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert!(
        (Vector3::new(got[0], got[1], got[2]) - w).norm() < 1e-12 * w.norm(),
        "{got:?} vs {w}"
    );
    assert!(rel(g["spin_rate"].as_f64().unwrap(), w.norm()) < 1e-12);
    assert!(rel(g["velocity_change"][0].as_f64().unwrap(), -p / 200.0) < 1e-12);
    // The rest of the report is the point mass m_eff's: the same scenario without the
    // geometry, by flags, gives the same bytes but for `target_geometry` (and the
    // capture of the file's gripper, which the flags do not give).
    let m = format!("{:?}", target.effective_mass().unwrap());
    let point = json_of(&[
        "simulate", "--mt", &m, "--v0", "0.03", "--kc", "100000", "--dc", "100", "--mi", &mi,
        "--di", &di, "--ki", &ki, "--json",
    ]);
    let mut without = v.clone();
    let mut point = point;
    for key in ["target_geometry", "capture", "undefined"] {
        without.as_object_mut().unwrap().remove(key);
        point.as_object_mut().unwrap().remove(key);
    }
    assert_eq!(without, point);
    // sweep and the plots take it too.
    let (code, _, err) = vmitune(&[
        "sweep",
        "--problem",
        MICROSAT,
        "--di",
        &di,
        "--ki",
        &ki,
        "--param",
        "mi",
        "--from",
        "50",
        "--to",
        "150",
        "--steps",
        "3",
    ]);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn contact_through_the_centre_of_mass_changes_nothing_but_the_geometry_key() {
    let with = |geometry: &str| {
        format!(
            r#"{{"hand": {{"mass": 10, "damping": 300, "stiffness": 50}},
                "target": {{"mass": 50, "approach_speed": 0.1{geometry}}},
                "contact": {{"stiffness": 50000, "damping": 30}}}}"#
        )
    };
    let dir = std::env::temp_dir();
    let a = dir.join(format!("vmitune-geo-a-{}.json", std::process::id()));
    let b = dir.join(format!("vmitune-geo-b-{}.json", std::process::id()));
    std::fs::write(&a, with("")).unwrap();
    std::fs::write(
        &b,
        with(
            r#", "geometry": {"inertia": [[3, 0, 0], [0, 4, 0], [0, 0, 5]],
                 "contact_point": [0.6, 0, 0], "normal": [-2, 0, 0]}"#,
        ),
    )
    .unwrap();
    let va = json_of(&["simulate", "--problem", a.to_str().unwrap(), "--json"]);
    let mut vb = json_of(&["simulate", "--problem", b.to_str().unwrap(), "--json"]);
    let g = vb
        .as_object_mut()
        .unwrap()
        .remove("target_geometry")
        .unwrap();
    assert_eq!(va, vb);
    assert_eq!(g["effective_mass"], 50.0);
    assert_eq!(g["spin_rate"], 0.0);
    // A bad geometry is refused naming its field.
    std::fs::write(
        &b,
        with(
            r#", "geometry": {"inertia": [[3, 0, 0], [0, 4, 0], [0, 0, 9]],
                 "contact_point": [0.6, 0, 0], "normal": [-1, 0, 0]}"#,
        ),
    )
    .unwrap();
    let (code, _, err) = vmitune(&["simulate", "--problem", b.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("target.geometry.inertia") && err.lines().count() == 1,
        "{err}"
    );
    std::fs::write(
        &b,
        with(r#", "geometry": {"inertia": [[3, 0, 0], [0, 4, 0], [0, 0, 5]], "contact_point": [0.6, 0, 0]}"#),
    )
    .unwrap();
    let (code, _, err) = vmitune(&["simulate", "--problem", b.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("target.geometry") && err.contains("normal"),
        "{err}"
    );
    let _ = std::fs::remove_file(&a);
    let _ = std::fs::remove_file(&b);
}

/// Issue 15 item 19: a normal is a direction of any finite nonzero length. Its norm was
/// taken first, so `[1e308, 1e308, 0]` (norm overflows) and `[1e-320, 0, 0]` (square
/// underflows) were refused as zero; the vector is now scaled by its largest component.
#[test]
fn normals_of_extreme_length_are_directions_like_any_other() {
    let j = box_inertia(200.0, 1.0, 0.8, 0.6);
    let r = [0.5, 0.2, 0.1];
    for (huge, unit) in [
        ([1e308, 1e308, 0.0], [1.0, 1.0, 0.0]),
        ([-1e308, 0.0, 0.0], [-1.0, 0.0, 0.0]),
        ([1e-320, 0.0, 0.0], [1.0, 0.0, 0.0]),
        ([0.0, -5e-324, 5e-324], [0.0, -1.0, 1.0]),
        ([f64::MAX, f64::MAX, f64::MAX], [1.0, 1.0, 1.0]),
    ] {
        let g = TargetGeometry::new(j, r, huge);
        let n = g.unit_normal().unwrap();
        let want = Vector3::from(unit).normalize();
        assert!((n - want).norm() < 1e-15, "{huge:?}: {n}");
        let m = g.effective_mass(200.0).unwrap();
        let m_unit = TargetGeometry::new(j, r, unit)
            .effective_mass(200.0)
            .unwrap();
        assert!(rel(m, m_unit) < 1e-14, "{huge:?}: {m} vs {m_unit}");
    }
    for bad in [[0.0; 3], [f64::INFINITY, 0.0, 0.0], [f64::NAN, 1.0, 0.0]] {
        let err = TargetGeometry::new(j, r, bad).unit_normal().unwrap_err();
        assert!(
            err.to_string()
                .contains("expected three finite numbers, not all zero"),
            "{bad:?}: {err}"
        );
    }
}

/// Issue 15 item 19: principal moments too small for the contact point's lever gave an
/// effective mass of 2.5e-199 kg or NaN, blamed on `target_mass = NaN`; the inertia is
/// named, with its value and what is expected.
#[test]
fn a_tiny_inertia_is_blamed_not_the_target_mass() {
    let tiny = |x: f64| [[x, 0.0, 0.0], [0.0, x, 0.0], [0.0, 0.0, x]];
    for (x, outcome) in [
        (1e-200, "kg·m² leave 2.5e-199 kg)"),
        (1e-310, "kg·m² are too small to invert)"),
    ] {
        let g = TargetGeometry::new(tiny(x), [0.5, 0.2, 0.0], [-1.0, 0.0, 0.0]);
        let err = g.effective_mass(50.0).unwrap_err().to_string();
        assert!(
            err.starts_with(&format!(
                "target.geometry.inertia = {:?}: expected ",
                tiny(x)
            )),
            "{err}"
        );
        assert!(
            err.contains("an effective mass of at least 1e-6 kg along the normal"),
            "{err}"
        );
        assert!(err.ends_with(outcome), "{err}");
        assert!(!err.contains("NaN"), "{err}");
    }
    // Through the centre of mass the lever is zero and any positive inertia will do.
    let g = TargetGeometry::new(tiny(1e-300), [0.5, 0.0, 0.0], [-1.0, 0.0, 0.0]);
    assert_eq!(g.effective_mass(50.0).unwrap(), 50.0);
}

/// The impulse and spin imparted are relative quantities: the same for every `u`, even
/// for an approach of 3 cm/s beside `u = 1e3` m/s (issue 15 item 9).
#[test]
fn imparted_motion_does_not_depend_on_u() {
    let geometry_at = |u: &str| {
        let v = common::cli::json_of(&[
            "simulate",
            "--problem",
            "problems/hertz-geometry.json",
            "--v0",
            "0.03",
            "--u",
            u,
            "--json",
        ]);
        v["target_geometry"].clone()
    };
    let still = geometry_at("0");
    assert!(still["impulse"].as_f64().unwrap() > 0.0);
    for u in ["1e3", "-1e3"] {
        assert_eq!(geometry_at(u), still, "u = {u}");
    }
}
