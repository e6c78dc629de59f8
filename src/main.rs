//! The `vmitune` command: parses and validates arguments, calls the library, prints.
//!
//! Exit codes: 0 success, 1 ran but no design / validation failed, 2 bad input or usage.

use clap::{Args, Parser, Subcommand};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use vmitune::contact_law::ContactLaw;
use vmitune::design::validate::validate_design_with_progress;
use vmitune::design::{
    DesignOverrides, DesignProblem, Objective, RecommendReport, ValidationSettings,
};
use vmitune::plot::{MapAxis, MapInputs, MapSpec};
use vmitune::problem::{ProblemFile, Range, ScenarioOverrides};
use vmitune::progress::Progress;
use vmitune::report::SimulateReport;
use vmitune::sweep::{SweepParam, SweepSpec, sweep_with_progress};
use vmitune::{Error, SeparationRule};

#[derive(Parser, Debug)]
#[command(
    name = "vmitune",
    version,
    about = "Impedance design for free-flying target capture (virtual mass of impedance, Nakanishi–Uyama–Yoshida). SI units throughout."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// No progress bars (they are shown on stderr only when it is a terminal).
    #[arg(long, global = true)]
    quiet: bool,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Simulate one contact scenario exactly: every contact, e_R, virtual masses, a trace.
    Simulate(SimulateArgs),
    /// Sweep one impedance parameter (or all three scaled together) and tabulate e_R and m_v.
    Sweep(SweepArgs),
    /// Recommend a hand impedance (m_i, d_i, k_i) that keeps contact with a margin over the target's uncertainty.
    Recommend(RecommendArgs),
    /// Re-verify a design over the problem's uncertainty set (corners, Monte Carlo draws, sweeps); exit 1 if it fails.
    Validate(ValidateArgs),
    /// Draw a picture as SVG: a run's trace, the paper's Figs. 5, 6, 9, 10, or a design map.
    Plot(PlotArgs),
}

fn parse_range(s: &str) -> Result<Range, String> {
    Range::parse("range", s).map_err(|e| e.to_string())
}

fn parse_objective(s: &str) -> Result<Objective, String> {
    s.parse::<Objective>().map_err(|e| e.to_string())
}

#[derive(Args, Debug)]
struct RecommendArgs {
    #[command(flatten)]
    scenario: ScenarioArgs,
    #[command(flatten)]
    design: DesignArgs,
    /// Print one JSON object (schema vmitune.recommend/1).
    #[arg(long)]
    json: bool,
    /// Also write the JSON report to FILE (atomically).
    #[arg(long, value_name = "FILE")]
    output: Option<PathBuf>,
    /// Also write a self-contained HTML report (inline SVG and CSS) to FILE (atomically).
    #[arg(long, value_name = "FILE.html")]
    html: Option<PathBuf>,
}

#[derive(Args, Debug)]
struct ValidateArgs {
    #[command(flatten)]
    scenario: ScenarioArgs,
    #[command(flatten)]
    design_args: DesignArgs,
    /// The design to validate: m_i, d_i, k_i in kg, N·s/m, N/m.
    #[arg(
        long,
        value_name = "MI,DI,KI",
        conflicts_with = "report",
        allow_hyphen_values = true
    )]
    design: Option<String>,
    /// A recommend report (JSON) to read back: its recommended design, and its problem unless --problem is given.
    #[arg(long, value_name = "REPORT.json")]
    report: Option<PathBuf>,
    /// Points of the sweep across each uncertain range (0 to 10000) [default: 11].
    #[arg(long = "sweep-points", value_name = "N")]
    sweep_points: Option<usize>,
    /// Print one JSON object (schema vmitune.validate/1).
    #[arg(long)]
    json: bool,
    /// Also write the JSON report to FILE (atomically).
    #[arg(long, value_name = "FILE")]
    output: Option<PathBuf>,
}

/// Uncertainty, bounds, constraints and search settings of a design problem.
#[derive(Args, Debug)]
struct DesignArgs {
    /// Uncertainty range of the target mass m_t, kg (LO:HI; with target.geometry: of the body's mass).
    #[arg(long = "target-mass-range", value_name = "LO:HI", value_parser = parse_range, allow_hyphen_values = true)]
    target_mass_range: Option<Range>,
    /// Uncertainty range of the approach speed v0, m/s (LO:HI).
    #[arg(long = "approach-speed-range", value_name = "LO:HI", value_parser = parse_range, allow_hyphen_values = true)]
    approach_speed_range: Option<Range>,
    /// Uncertainty range of the contact stiffness k_c, N/m (LO:HI; with a non-linear contact law: of the law's stiffness k, N/m^n).
    #[arg(long = "contact-stiffness-range", value_name = "LO:HI", value_parser = parse_range, allow_hyphen_values = true)]
    contact_stiffness_range: Option<Range>,
    /// Uncertainty range of the contact damping d_c, N·s/m (LO:HI).
    #[arg(long = "contact-damping-range", value_name = "LO:HI", value_parser = parse_range, allow_hyphen_values = true)]
    contact_damping_range: Option<Range>,
    /// Design bounds on the hand mass m_i, kg (LO:HI) [default: m_t/100 : 10·m_t].
    #[arg(long = "hand-mass-range", value_name = "LO:HI", value_parser = parse_range, allow_hyphen_values = true)]
    hand_mass_range: Option<Range>,
    /// Design bounds on the hand damping d_i, N·s/m (LO:HI) [default: m_t/100 : 100·m_t, numerically in s⁻¹·kg].
    #[arg(long = "hand-damping-range", value_name = "LO:HI", value_parser = parse_range, allow_hyphen_values = true)]
    hand_damping_range: Option<Range>,
    /// Design bounds on the hand stiffness k_i, N/m (LO:HI) [default: m_t/1000 : 100·m_t, numerically in s⁻²·kg].
    #[arg(long = "hand-stiffness-range", value_name = "LO:HI", value_parser = parse_range, allow_hyphen_values = true)]
    hand_stiffness_range: Option<Range>,
    /// Largest stroke max|x_h − x_hd| over the whole run, m.
    #[arg(long = "max-stroke", value_name = "M", allow_hyphen_values = true)]
    max_stroke: Option<f64>,
    /// Largest peak contact force, N.
    #[arg(long = "max-peak-force", value_name = "N", allow_hyphen_values = true)]
    max_peak_force: Option<f64>,
    /// Largest natural frequency sqrt(k_i/m_i) (controller bandwidth), rad/s.
    #[arg(
        long = "max-natural-frequency",
        value_name = "RAD_PER_S",
        allow_hyphen_values = true
    )]
    max_natural_frequency: Option<f64>,
    /// Allowed damping ratio d_i/(2·sqrt(k_i·m_i)) (LO:HI, dimensionless).
    #[arg(long = "damping-ratio-range", value_name = "LO:HI", value_parser = parse_range, allow_hyphen_values = true)]
    damping_ratio_range: Option<Range>,
    /// Margin γ in [0, 1): require m_v ≤ (1 − γ)·m_t/e [default: 0.2].
    #[arg(long, value_name = "GAMMA", allow_hyphen_values = true)]
    margin: Option<f64>,
    /// Objective: match (closest to the margin boundary from below), min-force or min-stroke [default: match].
    #[arg(long, value_name = "OBJ", value_parser = parse_objective)]
    objective: Option<Objective>,
    /// Grid points per axis of the log-spaced grid (2 to 100) [default: 32].
    #[arg(long, value_name = "N")]
    grid: Option<usize>,
    /// Monte Carlo samples over the uncertainty set (0 to 100000) [default: 1000; 200 with a non-linear contact law, each sample a Runge–Kutta run].
    #[arg(long, value_name = "N")]
    samples: Option<usize>,
    /// Seed of the Monte Carlo draws [default: 1].
    #[arg(long, value_name = "SEED")]
    seed: Option<u64>,
}

impl DesignArgs {
    fn overrides(&self) -> DesignOverrides {
        DesignOverrides {
            target_mass_range: self.target_mass_range,
            approach_speed_range: self.approach_speed_range,
            contact_stiffness_range: self.contact_stiffness_range,
            contact_damping_range: self.contact_damping_range,
            hand_mass_range: self.hand_mass_range,
            hand_damping_range: self.hand_damping_range,
            hand_stiffness_range: self.hand_stiffness_range,
            max_stroke: self.max_stroke,
            max_peak_force: self.max_peak_force,
            max_natural_frequency: self.max_natural_frequency,
            damping_ratio_range: self.damping_ratio_range,
            margin: self.margin,
            objective: self.objective,
            grid: self.grid,
            samples: self.samples,
            seed: self.seed,
        }
    }
}

/// The scenario: a problem file and flags that fill or override it.
#[derive(Args, Debug, Clone)]
struct ScenarioArgs {
    /// JSON problem file (see problems/); flags override its values.
    #[arg(long, value_name = "FILE")]
    problem: Option<PathBuf>,
    /// Hand impedance mass m_i, kg.
    #[arg(
        long = "hand-mass",
        visible_alias = "mi",
        value_name = "KG",
        allow_hyphen_values = true
    )]
    hand_mass: Option<f64>,
    /// Hand impedance damping d_i, N·s/m (0 with k_i = 0 is a free hand).
    #[arg(
        long = "hand-damping",
        visible_alias = "di",
        value_name = "N_S_PER_M",
        allow_hyphen_values = true
    )]
    hand_damping: Option<f64>,
    /// Hand impedance stiffness k_i, N/m.
    #[arg(
        long = "hand-stiffness",
        visible_alias = "ki",
        value_name = "N_PER_M",
        allow_hyphen_values = true
    )]
    hand_stiffness: Option<f64>,
    /// Target mass m_t along the contact normal, kg (with target.geometry in the problem file: the body's mass, reduced to its effective mass).
    #[arg(
        long = "target-mass",
        visible_alias = "mt",
        value_name = "KG",
        allow_hyphen_values = true
    )]
    target_mass: Option<f64>,
    /// Approach speed v0 > 0 of the target relative to the equilibrium point, m/s.
    #[arg(
        long = "approach-speed",
        visible_alias = "v0",
        value_name = "M_PER_S",
        allow_hyphen_values = true
    )]
    approach_speed: Option<f64>,
    /// Contact stiffness k_c, N/m.
    #[arg(
        long = "contact-stiffness",
        visible_alias = "kc",
        value_name = "N_PER_M",
        allow_hyphen_values = true
    )]
    contact_stiffness: Option<f64>,
    /// Contact damping d_c, N·s/m [default: 0].
    #[arg(
        long = "contact-damping",
        visible_alias = "dc",
        value_name = "N_S_PER_M",
        allow_hyphen_values = true
    )]
    contact_damping: Option<f64>,
    /// Contact force law (Eq. 2), replacing the problem file's contact model: JSON as in problem files' contact.law (e.g. '{"hunt_crossley": {"stiffness": 2e7, "restitution": 0.8}}'), or hertz:K[:N] (F = K·δ^N, N/m^N, N default 1.5) or linear:K[:D] (N/m, N·s/m). Non-linear laws run in simulate, sweep, recommend, validate and plot trace (Runge–Kutta engine).
    #[arg(long = "contact-law", value_name = "LAW", value_parser = parse_contact_law)]
    contact_law: Option<ContactLaw>,
    /// End-of-contact rule: penetration (δ returns to 0, the paper's) or force (F would turn negative) [default: penetration].
    #[arg(long, value_name = "RULE", value_parser = parse_rule)]
    separation: Option<SeparationRule>,
    /// Measured restitution coefficient e of the contact surface (0 < e <= 1), replacing the computed one for the matching boundary.
    #[arg(long, value_name = "E", allow_hyphen_values = true)]
    restitution: Option<f64>,
    /// Equilibrium point velocity u, m/s [default: 0].
    #[arg(
        long = "equilibrium-velocity",
        visible_alias = "u",
        value_name = "M_PER_S",
        allow_hyphen_values = true
    )]
    equilibrium_velocity: Option<f64>,
    /// Time horizon of a run, s [default: 200 × the slowest time scale of the scenario].
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    horizon: Option<f64>,
    /// Bound on the number of contacts of a run [default: 1000].
    #[arg(long = "max-contacts", value_name = "N")]
    max_contacts: Option<usize>,
}

/// `--contact-law`: a JSON law (`{"hertz": {...}}`), `hertz:K[:N]` or `linear:K[:D]`.
fn parse_contact_law(s: &str) -> Result<ContactLaw, String> {
    let t = s.trim();
    if t.starts_with('{') {
        return serde_json::from_str::<ContactLaw>(t).map_err(|e| {
            format!("{e} (expected a law as in problem files' contact.law, e.g. {{\"hertz\": {{\"stiffness\": 2e8}}}})")
        });
    }
    let expected = "expected JSON as in problem files' contact.law, hertz:K[:N] or linear:K[:D]";
    let mut parts = t.split(':');
    let name = parts.next().unwrap_or_default().trim();
    let nums: Vec<f64> = parts
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("{t}: {expected} (the values are numbers)"))?;
    match (name, nums.as_slice()) {
        ("hertz", [k]) => Ok(ContactLaw::Hertz {
            stiffness: *k,
            exponent: 1.5,
        }),
        ("hertz", [k, n]) => Ok(ContactLaw::Hertz {
            stiffness: *k,
            exponent: *n,
        }),
        ("linear", [k]) => Ok(ContactLaw::Linear {
            stiffness: *k,
            damping: 0.0,
        }),
        ("linear", [k, d]) => Ok(ContactLaw::Linear {
            stiffness: *k,
            damping: *d,
        }),
        _ => Err(format!("{t}: {expected}")),
    }
}

fn parse_rule(s: &str) -> Result<SeparationRule, String> {
    s.parse::<SeparationRule>().map_err(|e| e.to_string())
}

fn parse_param(s: &str) -> Result<SweepParam, String> {
    s.parse::<SweepParam>().map_err(|e| e.to_string())
}

impl ScenarioArgs {
    fn overrides(&self) -> ScenarioOverrides {
        ScenarioOverrides {
            hand_mass: self.hand_mass,
            hand_damping: self.hand_damping,
            hand_stiffness: self.hand_stiffness,
            target_mass: self.target_mass,
            approach_speed: self.approach_speed,
            contact_stiffness: self.contact_stiffness,
            contact_damping: self.contact_damping,
            contact_law: self.contact_law,
            separation: self.separation,
            restitution: self.restitution,
            equilibrium_velocity: self.equilibrium_velocity,
            horizon: self.horizon,
            max_contacts: self.max_contacts,
        }
    }

    fn problem(&self) -> Result<ProblemFile, Error> {
        match &self.problem {
            Some(p) => ProblemFile::load(p),
            None => Ok(ProblemFile::default()),
        }
    }
}

#[derive(Args, Debug)]
struct SimulateArgs {
    #[command(flatten)]
    scenario: ScenarioArgs,
    /// Print one JSON object (schema vmitune.simulate/1) instead of the summary (with contact_law and target_geometry when the problem gives them).
    #[arg(long)]
    json: bool,
    /// Write a CSV trace (t, x_h, x_t, v_h, v_t, force, in_contact; s, m, m/s, N) with the exact event times included.
    #[arg(long, value_name = "FILE.csv")]
    trace: Option<PathBuf>,
    /// Trace sampling step, s [default: the first contact's duration / 50].
    #[arg(
        long = "trace-step",
        value_name = "S",
        requires = "trace",
        allow_hyphen_values = true
    )]
    trace_step: Option<f64>,
}

#[derive(Args, Debug)]
struct SweepArgs {
    #[command(flatten)]
    scenario: ScenarioArgs,
    /// Swept parameter: mi (m_i, kg), di (d_i, N·s/m), ki (k_i, N/m) or all (the three scaled together; needs --scale).
    #[arg(long, value_name = "PARAM", value_parser = parse_param)]
    param: SweepParam,
    /// First value (in the parameter's unit, or a multiplier with --scale).
    #[arg(long, value_name = "X", allow_hyphen_values = true)]
    from: f64,
    /// Last value (in the parameter's unit, or a multiplier with --scale).
    #[arg(long, value_name = "Y", allow_hyphen_values = true)]
    to: f64,
    /// Number of evenly spaced values from X to Y (1 to 100000).
    #[arg(long, value_name = "N")]
    steps: usize,
    /// Treat the values as multipliers A of the base values (Eq. 8).
    #[arg(long)]
    scale: bool,
    /// Print one JSON object (schema vmitune.sweep/1).
    #[arg(long, conflicts_with = "csv")]
    json: bool,
    /// Print CSV.
    #[arg(long)]
    csv: bool,
}

#[derive(Args, Debug)]
struct PlotArgs {
    #[command(subcommand)]
    kind: PlotKind,
}

#[derive(Subcommand, Debug)]
enum PlotKind {
    /// Hand and target position, velocity and contact force over time, every contact of one run.
    Trace(PlotTraceArgs),
    /// The paper's Fig. 5: target velocity over time for hands A·[m_i d_i k_i] (default: the paper's case).
    Fig5(PlotFig5Args),
    /// The paper's Fig. 6: e_R against A for m_i, d_i, k_i and all three scaled (default: the paper's case).
    Fig6(PlotFig6Args),
    /// The paper's Fig. 9: simulated, impulse- and energy-predicted m_v against d_i (default: k_c = 5000 N/m).
    Fig9(PlotVmArgs),
    /// The paper's Fig. 10: as Fig. 9 (default: k_c = 50000 N/m).
    Fig10(PlotVmArgs),
    /// e_R over a 2-D log slice of the design space with the matching, margin and constraint contours.
    Map(Box<PlotMapArgs>),
}

#[derive(Args, Debug)]
struct PlotOut {
    /// The SVG file to write (atomically).
    #[arg(long, value_name = "FILE.svg")]
    out: PathBuf,
}

#[derive(Args, Debug)]
struct PlotTraceArgs {
    #[command(flatten)]
    scenario: ScenarioArgs,
    #[command(flatten)]
    out: PlotOut,
    /// End of the plotted window, s [default: the whole run].
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    until: Option<f64>,
}

fn parse_values(s: &str) -> Result<Vec<f64>, String> {
    s.split(',')
        .map(|v| {
            v.trim().parse::<f64>().map_err(|_| {
                format!("values = {s}: expected numbers separated by commas, e.g. 0.5,1,3")
            })
        })
        .collect()
}

#[derive(Args, Debug)]
struct PlotFig5Args {
    #[command(flatten)]
    scenario: ScenarioArgs,
    #[command(flatten)]
    out: PlotOut,
    /// Magnifications A, comma-separated (1 to 8) [default: 0.5,1,3,5,10].
    #[arg(long, value_name = "A,A,...", value_parser = parse_values, allow_hyphen_values = true)]
    values: Option<Vec<f64>>,
    /// End of the plotted window, s [default: a quarter past the last contact].
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    until: Option<f64>,
}

#[derive(Args, Debug)]
struct PlotFig6Args {
    #[command(flatten)]
    scenario: ScenarioArgs,
    #[command(flatten)]
    out: PlotOut,
    /// First magnification A [default: 0.1].
    #[arg(long, value_name = "A", allow_hyphen_values = true)]
    from: Option<f64>,
    /// Last magnification A [default: 10].
    #[arg(long, value_name = "A", allow_hyphen_values = true)]
    to: Option<f64>,
    /// Number of evenly spaced values of A (1 to 100000) [default: 100].
    #[arg(long, value_name = "N")]
    steps: Option<usize>,
}

#[derive(Args, Debug)]
struct PlotVmArgs {
    #[command(flatten)]
    scenario: ScenarioArgs,
    #[command(flatten)]
    out: PlotOut,
    /// First d_i, N·s/m [default: 0].
    #[arg(long, value_name = "N_S_PER_M", allow_hyphen_values = true)]
    from: Option<f64>,
    /// Last d_i, N·s/m [default: 100].
    #[arg(long, value_name = "N_S_PER_M", allow_hyphen_values = true)]
    to: Option<f64>,
    /// Number of evenly spaced values of d_i (1 to 100000) [default: 51].
    #[arg(long, value_name = "N")]
    steps: Option<usize>,
}

fn parse_map_axis(s: &str) -> Result<MapAxis, String> {
    s.parse::<MapAxis>().map_err(|e| e.to_string())
}

#[derive(Args, Debug)]
struct PlotMapArgs {
    #[command(flatten)]
    scenario: ScenarioArgs,
    #[command(flatten)]
    out: PlotOut,
    /// Parameter along x: mi (m_i, kg), di (d_i, N·s/m) or ki (k_i, N/m) [default: mi].
    #[arg(long, value_name = "PARAM", value_parser = parse_map_axis)]
    x: Option<MapAxis>,
    /// Parameter along y: mi, di or ki [default: di].
    #[arg(long, value_name = "PARAM", value_parser = parse_map_axis)]
    y: Option<MapAxis>,
    /// Range of x in its unit (LO:HI, log axis) [default: a factor 10 either side of the design].
    #[arg(long = "x-range", value_name = "LO:HI", value_parser = parse_range, allow_hyphen_values = true)]
    x_range: Option<Range>,
    /// Range of y in its unit (LO:HI, log axis) [default: a factor 10 either side of the design].
    #[arg(long = "y-range", value_name = "LO:HI", value_parser = parse_range, allow_hyphen_values = true)]
    y_range: Option<Range>,
    /// Grid nodes per axis (2 to 200), one full simulation each [default: 80].
    #[arg(long, value_name = "N")]
    resolution: Option<usize>,
    /// The design to mark (m_i, d_i, k_i in kg, N·s/m, N/m); it also fixes the third parameter. Default: the scenario's hand, unmarked.
    #[arg(long, value_name = "MI,DI,KI", allow_hyphen_values = true)]
    design: Option<String>,
    /// Margin γ of the margin contour e_R = −γe/(1−γ+e) [default: the problem's, else 0.2].
    #[arg(long, value_name = "GAMMA", allow_hyphen_values = true)]
    margin: Option<f64>,
    /// Draw the boundary stroke = M (m).
    #[arg(long = "max-stroke", value_name = "M", allow_hyphen_values = true)]
    max_stroke: Option<f64>,
    /// Draw the boundary peak force = N (N).
    #[arg(long = "max-peak-force", value_name = "N", allow_hyphen_values = true)]
    max_peak_force: Option<f64>,
    /// Draw the boundary sqrt(k_i/m_i) = W (rad/s).
    #[arg(
        long = "max-natural-frequency",
        value_name = "RAD_PER_S",
        allow_hyphen_values = true
    )]
    max_natural_frequency: Option<f64>,
    /// Draw the boundaries of the damping ratio range (LO:HI).
    #[arg(long = "damping-ratio-range", value_name = "LO:HI", value_parser = parse_range, allow_hyphen_values = true)]
    damping_ratio_range: Option<Range>,
    /// Draw design bounds on m_i, kg (LO:HI).
    #[arg(long = "hand-mass-range", value_name = "LO:HI", value_parser = parse_range, allow_hyphen_values = true)]
    hand_mass_range: Option<Range>,
    /// Draw design bounds on d_i, N·s/m (LO:HI).
    #[arg(long = "hand-damping-range", value_name = "LO:HI", value_parser = parse_range, allow_hyphen_values = true)]
    hand_damping_range: Option<Range>,
    /// Draw design bounds on k_i, N/m (LO:HI).
    #[arg(long = "hand-stiffness-range", value_name = "LO:HI", value_parser = parse_range, allow_hyphen_values = true)]
    hand_stiffness_range: Option<Range>,
}

fn exit_code(e: &Error) -> u8 {
    match e {
        Error::Numerical { .. } => 1,
        _ => 2,
    }
}

fn json<T: serde::Serialize>(v: &T) -> Result<String, Error> {
    serde_json::to_string_pretty(v).map_err(|e| Error::Numerical {
        what: "JSON output",
        message: e.to_string(),
    })
}

/// A progress bar on stderr, shown only when stderr is a terminal and not `--quiet`.
struct Bar(indicatif::ProgressBar);

impl Bar {
    fn new(quiet: bool) -> Option<Bar> {
        if quiet || !std::io::stderr().is_terminal() {
            return None;
        }
        let bar = indicatif::ProgressBar::with_draw_target(
            Some(0),
            indicatif::ProgressDrawTarget::stderr(),
        );
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{msg:>11} [{bar:40}] {pos}/{len} ({elapsed}, about {eta} left)",
        ) {
            bar.set_style(style.progress_chars("=> "));
        }
        Some(Bar(bar))
    }
}

impl Progress for Bar {
    fn stage(&self, name: &str, total: u64) {
        self.0.set_message(name.to_string());
        self.0.set_length(total);
        self.0.set_position(0);
    }

    fn advance(&self, n: u64) {
        self.0.inc(n);
    }
}

impl Drop for Bar {
    fn drop(&mut self) {
        self.0.finish_and_clear();
    }
}

fn as_progress(bar: &Option<Bar>) -> Option<&dyn Progress> {
    bar.as_ref().map(|b| b as &dyn Progress)
}

/// Sweeps at least this long show a progress bar.
const SWEEP_BAR_STEPS: usize = 200;

fn run_simulate(args: &SimulateArgs) -> Result<(), Error> {
    let problem = args.scenario.problem()?;
    let o = args.scenario.overrides();
    let scenario = problem.scenario(&o)?;
    let settings = problem.settings(&o)?;
    let rigid = problem.rigid_target(&o)?;
    let step = |first: Option<f64>, total: f64| match args.trace_step {
        Some(s) => s,
        None => vmitune::simulation::auto_trace_step(first, total),
    };
    let (mut report, rows) = match problem.contact_law(&o) {
        Some(law) if !law.is_linear() => {
            let nl = vmitune::nonlinear::simulate(&scenario, &law, &settings)?;
            let report = SimulateReport::from_nonlinear(&nl)?;
            let rows = match &args.trace {
                Some(_) => {
                    Some(nl.trace(step(nl.first_contact().duration, nl.simulation.final_time))?)
                }
                None => None,
            };
            (report, rows)
        }
        law => {
            let sim = vmitune::simulate(&scenario, &settings)?;
            let mut report = SimulateReport::from_simulation(&sim);
            if let Some(law) = law {
                report = report.with_contact_law(&law)?;
            }
            let rows = match &args.trace {
                Some(_) => Some(sim.trace(step(sim.first_contact().duration, sim.final_time))?),
                None => None,
            };
            (report, rows)
        }
    };
    if let Some(target) = &rigid {
        report = report.with_target_geometry(target)?;
    }
    if let (Some(path), Some(rows)) = (&args.trace, rows) {
        let mut csv = String::from("t,x_h,x_t,v_h,v_t,force,in_contact\n");
        for r in rows {
            csv.push_str(&format!(
                "{:e},{:e},{:e},{:e},{:e},{:e},{}\n",
                r.t, r.x_h, r.x_t, r.v_h, r.v_t, r.force, r.in_contact as u8
            ));
        }
        vmitune::report::write_atomic(path, csv.as_bytes())?;
    }
    if args.json {
        println!("{}", json(&report)?);
    } else {
        print!("{}", report.to_text());
    }
    Ok(())
}

fn run_sweep(args: &SweepArgs, quiet: bool) -> Result<(), Error> {
    let problem = args.scenario.problem()?;
    let o = args.scenario.overrides();
    let scenario = problem.scenario(&o)?;
    let settings = problem.settings(&o)?;
    let spec = SweepSpec {
        param: args.param,
        from: args.from,
        to: args.to,
        steps: args.steps,
        scale: args.scale,
    };
    let bar = Bar::new(quiet || args.steps < SWEEP_BAR_STEPS);
    let report = match problem.nonlinear_law(&o) {
        Some(law) => {
            vmitune::sweep::sweep_nonlinear(&scenario, &law, &settings, &spec, as_progress(&bar))?
        }
        None => sweep_with_progress(&scenario, &settings, &spec, as_progress(&bar))?,
    };
    drop(bar);
    if args.json {
        println!("{}", json(&report)?);
    } else if args.csv {
        print!("{}", report.to_csv());
    } else {
        print!("{}", report.to_text());
    }
    Ok(())
}

fn run_recommend(args: &RecommendArgs, quiet: bool) -> Result<bool, Error> {
    let file = args.scenario.problem()?;
    let o = args.design.overrides();
    let problem = DesignProblem::from_file(&file, &args.scenario.overrides(), &o)?;
    if args.html.is_some() {
        // Refused before the search starts.
        file.require_linear_law(
            &args.scenario.overrides(),
            "recommend --html",
            MAP_IS_LINEAR,
        )?;
    }
    let bar = Bar::new(quiet);
    let report = RecommendReport::with_progress(&problem, as_progress(&bar))?;
    let text = json(&report)?;
    if let Some(path) = &args.output {
        vmitune::report::write_atomic(path, format!("{text}\n").as_bytes())?;
    }
    if let Some(path) = &args.html {
        let page = vmitune::html::recommend_html(
            &problem,
            &report,
            file.description.as_deref(),
            as_progress(&bar),
        )?;
        vmitune::report::write_atomic(path, page.as_bytes())?;
    }
    drop(bar);
    if args.json {
        println!("{text}");
    } else {
        print!("{}", report.to_text());
    }
    if !report.found() {
        eprintln!(
            "vmitune: {}",
            report.warnings.last().map_or("no design", |w| w.as_str())
        );
    }
    Ok(report.found())
}

fn run_validate(args: &ValidateArgs, quiet: bool) -> Result<bool, Error> {
    let (from_report, report_hand) = match &args.report {
        Some(path) => {
            let (file, hand) = vmitune::design::validate::read_report(path)?;
            (Some(file), Some(hand))
        }
        None => (None, None),
    };
    let file = match (&args.scenario.problem, from_report) {
        (Some(_), _) | (None, None) => args.scenario.problem()?,
        (None, Some(f)) => f,
    };
    let hand = match (&args.design, report_hand) {
        (Some(d), _) => vmitune::design::validate::parse_design(d)?,
        (None, Some(h)) => h,
        (None, None) => {
            return Err(Error::Missing {
                field: "design".into(),
                hint: "give --design MI,DI,KI or --report REPORT.json".into(),
            });
        }
    };
    let o = args.design_args.overrides();
    let problem = DesignProblem::from_file(&file, &args.scenario.overrides(), &o)?;
    let settings = ValidationSettings {
        samples: problem.settings.samples,
        seed: problem.settings.seed,
        sweep_points: args
            .sweep_points
            .unwrap_or(vmitune::design::validate::DEFAULT_SWEEP_POINTS),
    };
    let bar = Bar::new(quiet);
    let report = validate_design_with_progress(&problem, hand, &settings, as_progress(&bar))?;
    drop(bar);
    let text = json(&report)?;
    if let Some(path) = &args.output {
        vmitune::report::write_atomic(path, format!("{text}\n").as_bytes())?;
    }
    if args.json {
        println!("{text}");
    } else {
        print!("{}", report.to_text());
    }
    Ok(report.pass)
}

/// The problem file of a figure: `--problem`, else the paper's case shipped in problems/.
fn figure_problem(scenario: &ScenarioArgs, default: &str) -> Result<ProblemFile, Error> {
    match &scenario.problem {
        Some(p) => ProblemFile::load(p),
        None => ProblemFile::from_json(default, Path::new("built-in paper case")),
    }
}

/// Why the paper's figures refuse a non-linear law.
const PAPER_FIGURES_ARE_LINEAR: &str = "the paper's Figs. 5, 6, 9 and 10 are drawn for \
     its linear contact (Eq. 3), Figs. 9 and 10 against the half-sine prediction, which is \
     linear by construction; use sweep or plot trace for a non-linear law";
/// Why the design map refuses a non-linear law.
const MAP_IS_LINEAR: &str = "the map's e_R = 0 and margin contours are drawn at one \
     boundary e, which through a non-linear law changes with the approach speed, and it \
     shades thousands of exact linear runs; use validate or sweep for a non-linear law";

const PAPER_FIG5: &str = include_str!("../problems/paper-fig5.json");
const PAPER_FIG9: &str = include_str!("../problems/paper-fig9.json");
const PAPER_FIG10: &str = include_str!("../problems/paper-fig10.json");

fn write_svg(out: &PlotOut, svg: &str) -> Result<(), Error> {
    vmitune::report::write_atomic(&out.out, svg.as_bytes())
}

fn run_plot(args: &PlotArgs, quiet: bool) -> Result<(), Error> {
    match &args.kind {
        PlotKind::Trace(a) => {
            let problem = a.scenario.problem()?;
            let o = a.scenario.overrides();
            let scenario = problem.scenario(&o)?;
            let settings = problem.settings(&o)?;
            let svg = match problem.nonlinear_law(&o) {
                Some(law) => {
                    let nl = vmitune::nonlinear::simulate(&scenario, &law, &settings)?;
                    vmitune::plot::trace_nonlinear(&nl, a.until)?.svg
                }
                None => {
                    vmitune::plot::trace(&vmitune::simulate(&scenario, &settings)?, a.until)?.svg
                }
            };
            write_svg(&a.out, &svg)
        }
        PlotKind::Fig5(a) => {
            let problem = figure_problem(&a.scenario, PAPER_FIG5)?;
            let o = a.scenario.overrides();
            problem.require_linear_law(&o, "plot fig5", PAPER_FIGURES_ARE_LINEAR)?;
            let values = a
                .values
                .clone()
                .unwrap_or_else(|| vmitune::plot::DEFAULT_FIG5_VALUES.to_vec());
            let fig = vmitune::plot::fig5(
                &problem.scenario(&o)?,
                &problem.settings(&o)?,
                &values,
                a.until,
            )?;
            write_svg(&a.out, &fig.svg)
        }
        PlotKind::Fig6(a) => {
            let problem = figure_problem(&a.scenario, PAPER_FIG5)?;
            let o = a.scenario.overrides();
            problem.require_linear_law(&o, "plot fig6", PAPER_FIGURES_ARE_LINEAR)?;
            let fig = vmitune::plot::fig6(
                &problem.scenario(&o)?,
                &problem.settings(&o)?,
                a.from.unwrap_or(vmitune::plot::FIG6_FROM),
                a.to.unwrap_or(vmitune::plot::FIG6_TO),
                a.steps.unwrap_or(vmitune::plot::FIG6_STEPS),
            )?;
            write_svg(&a.out, &fig.svg)
        }
        PlotKind::Fig9(a) | PlotKind::Fig10(a) => {
            let (default, name, command) = match &args.kind {
                PlotKind::Fig9(_) => (PAPER_FIG9, "Fig. 9", "plot fig9"),
                _ => (PAPER_FIG10, "Fig. 10", "plot fig10"),
            };
            let problem = figure_problem(&a.scenario, default)?;
            let o = a.scenario.overrides();
            problem.require_linear_law(&o, command, PAPER_FIGURES_ARE_LINEAR)?;
            let fig = vmitune::plot::virtual_mass_figure(
                &problem.scenario(&o)?,
                &problem.settings(&o)?,
                a.from.unwrap_or(0.0),
                a.to.unwrap_or(100.0),
                a.steps.unwrap_or(51),
                name,
            )?;
            write_svg(&a.out, &fig.svg)
        }
        PlotKind::Map(a) => run_map(a, quiet),
    }
}

fn run_map(a: &PlotMapArgs, quiet: bool) -> Result<(), Error> {
    let file = a.scenario.problem()?;
    let so = a.scenario.overrides();
    file.require_linear_law(&so, "plot map", MAP_IS_LINEAR)?;
    let o = DesignOverrides {
        margin: a.margin,
        max_stroke: a.max_stroke,
        max_peak_force: a.max_peak_force,
        max_natural_frequency: a.max_natural_frequency,
        damping_ratio_range: a.damping_ratio_range,
        hand_mass_range: a.hand_mass_range,
        hand_damping_range: a.hand_damping_range,
        hand_stiffness_range: a.hand_stiffness_range,
        ..DesignOverrides::default()
    };
    let problem = DesignProblem::from_file(&file, &so, &o)?;
    let design = a
        .design
        .as_deref()
        .map(vmitune::design::validate::parse_design)
        .transpose()?;
    let center = match design {
        Some(d) => d,
        None => file.scenario(&so)?.hand,
    };
    let explicit_bounds = [
        a.hand_mass_range.or(file.hand.mass_range),
        a.hand_damping_range.or(file.hand.damping_range),
        a.hand_stiffness_range.or(file.hand.stiffness_range),
    ]
    .iter()
    .any(Option::is_some);
    let x = a.x.unwrap_or(MapAxis::Mi);
    let y = a.y.unwrap_or(if x == MapAxis::Di {
        MapAxis::Ki
    } else {
        MapAxis::Di
    });
    let mut spec = MapSpec::around(
        center,
        x,
        y,
        vmitune::plot::map::DEFAULT_SPAN,
        a.resolution
            .unwrap_or(vmitune::plot::map::DEFAULT_RESOLUTION),
    );
    if let Some(r) = a.x_range {
        spec.x_range = (r.lo, r.hi);
    }
    if let Some(r) = a.y_range {
        spec.y_range = (r.lo, r.hi);
    }
    let inputs = MapInputs {
        scenario: problem.nominal,
        settings: problem.simulation,
        margin: problem.settings.margin,
        constraints: problem.constraints,
        bounds: explicit_bounds.then_some(problem.bounds),
        design,
    };
    let bar = Bar::new(quiet);
    let map = vmitune::plot::design_map(&inputs, &spec, as_progress(&bar))?;
    drop(bar);
    write_svg(&a.out, &map.figure.svg)
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion)
                || e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            {
                e.exit();
            }
            // One line, like every other error: clap's first line without its prefix.
            let text = e.to_string();
            let first = text.lines().next().unwrap_or("invalid arguments");
            eprintln!("vmitune: {}", first.trim_start_matches("error: "));
            return ExitCode::from(2);
        }
    };
    let result = match &cli.command {
        Command::Simulate(a) => run_simulate(a).map(|()| true),
        Command::Sweep(a) => run_sweep(a, cli.quiet).map(|()| true),
        Command::Recommend(a) => run_recommend(a, cli.quiet),
        Command::Validate(a) => run_validate(a, cli.quiet),
        Command::Plot(a) => run_plot(a, cli.quiet).map(|()| true),
    };
    match result {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(1),
        Err(e) => {
            eprintln!("vmitune: {e}");
            ExitCode::from(exit_code(&e))
        }
    }
}
