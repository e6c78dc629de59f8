//! Recommend a hand impedance from Rust, then check it as `validate` does.
//!
//! The problem is the paper's target (problems/paper-target.json) built in code with
//! [`vmitune::design::DesignProblem::builder`]: a 50 kg target approaching at 0.05–0.15
//! m/s through a contact of 3e4–7e4 N/m and 30 N·s/m, designed with margin γ = 0.2 (the
//! virtual mass at most 80 % of the boundary `m_t/e` in every scenario). `recommend`
//! searches the hand `(m_i, d_i, k_i)` that matches the target best; `validate_design`
//! then simulates the design over the corners, random draws and sweeps of the ranges.
//! Run it with
//!
//! ```text
//! cargo run --release --example recommend_design
//! ```

use vmitune::Impedance;
use vmitune::design::{
    DesignProblem, Objective, RecommendReport, RecommendStatus, ValidationSettings, validate_design,
};
use vmitune::problem::Range;

fn main() -> vmitune::Result<()> {
    let problem = DesignProblem::builder(50.0, 0.1, 5e4, 30.0)
        .approach_speed_range(Range { lo: 0.05, hi: 0.15 })
        .contact_stiffness_range(Range { lo: 3e4, hi: 7e4 })
        .objective(Objective::Match)
        .margin(0.2)
        .build()?;
    let report = RecommendReport::new(&problem)?;
    if report.status != RecommendStatus::Recommended {
        // No design meets every constraint: the report says what conflicts.
        println!("{}", report.to_text());
        return Ok(());
    }
    let d = report.recommended.as_ref().expect("a recommended design");
    println!(
        "recommended: m_i = {:.3} kg, d_i = {:.3} N·s/m, k_i = {:.3} N/m",
        d.hand_mass, d.hand_damping, d.hand_stiffness
    );
    println!(
        "nominal e_R = {:.4}, worst utilization over the search = {:.4}",
        d.e_r.unwrap_or(f64::NAN),
        d.worst_utilization
    );
    // The check `vmitune validate` makes, here with 200 draws.
    let hand = Impedance::new(d.hand_mass, d.hand_damping, d.hand_stiffness);
    let settings = ValidationSettings {
        samples: 200,
        seed: 7,
        sweep_points: 5,
    };
    let v = validate_design(&problem, hand, &settings)?;
    println!(
        "validate: {} over {} scenarios, worst utilization = {:.4}, worst e_R = {:.4}",
        if v.pass { "PASS" } else { "FAIL" },
        v.cases,
        v.worst_utilization,
        v.worst_e_r.unwrap_or(f64::NAN)
    );
    Ok(())
}
