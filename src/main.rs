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
use vmitune::output::{Role, StdoutError, check_distinct};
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
    #[command(after_help = "Examples:
  vmitune simulate --problem problems/paper-fig5.json
  vmitune simulate --problem problems/paper-fig5.json --mi 50 --json
  vmitune simulate --mi 10 --di 300 --ki 50 --mt 50 --v0 0.1 --kc 50000 --dc 30
  vmitune simulate --report report.json --trace run.csv --trace-step 0.001
  vmitune simulate --problem problems/paper-target.json --design 21,867,1821")]
    Simulate(SimulateArgs),
    /// Sweep one impedance parameter (or all three scaled together) and tabulate e_R and m_v.
    #[command(after_help = "Examples:
  vmitune sweep --problem problems/paper-fig9.json --param di --from 0 --to 100 --steps 11
  vmitune sweep --problem problems/paper-fig5.json --param all --scale --from 0.1 --to 10 --steps 100 --csv")]
    Sweep(SweepArgs),
    /// Recommend a hand impedance (m_i, d_i, k_i) that keeps contact with a margin over the target's uncertainty.
    #[command(after_help = "Examples:
  vmitune recommend --problem problems/upper-stage-1500kg.json
  vmitune recommend --problem problems/cubesat-12kg.json --margin 0.3 --max-stroke 0.05 --output report.json
  vmitune template design > mine.json && vmitune recommend --problem mine.json --html report.html")]
    Recommend(RecommendArgs),
    /// Re-verify a design over the problem's uncertainty set (corners, Monte Carlo draws, sweeps); exit 1 if it fails.
    #[command(after_help = "Examples:
  vmitune validate --report report.json
  vmitune validate --problem problems/upper-stage-1500kg.json --design 617,5598,2433 --samples 5000
  vmitune validate --report report.json --cases-csv cases.csv --json")]
    Validate(ValidateArgs),
    /// Draw a picture as SVG: a run's trace, the paper's Figs. 5, 6, 9, 10, or a design map.
    #[command(after_help = "Examples:
  vmitune plot trace --problem problems/paper-fig5.json --out trace.svg
  vmitune plot fig5 --out fig5.svg
  vmitune plot map --problem problems/upper-stage-1500kg.json --design 617,5598,2433 --out map.svg")]
    Plot(PlotArgs),
    /// Print a shell completion script to stdout (bash, zsh or fish).
    #[command(after_help = "Examples:
  vmitune completions bash > ~/.local/share/bash-completion/completions/vmitune
  vmitune completions zsh > ~/.zfunc/_vmitune      # with fpath+=(~/.zfunc) before compinit
  vmitune completions fish > ~/.config/fish/completions/vmitune.fish")]
    Completions(CompletionsArgs),
    /// Print a complete problem file (every key, plausible SI values) to start from.
    #[command(after_help = "Examples:
  vmitune template design > mine.json     # then: vmitune recommend --problem mine.json
  vmitune template scenario > run.json    # then: vmitune simulate --problem run.json")]
    Template(TemplateArgs),
}

#[derive(Args, Debug)]
struct CompletionsArgs {
    /// The shell: bash, zsh or fish.
    #[arg(value_enum, value_name = "SHELL")]
    shell: CompletionShell,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum CompletionShell {
    Bash,
    Zsh,
    Fish,
}

/// The completion script of `shell` for this command line.
fn completions(shell: CompletionShell) -> Result<String, Error> {
    use clap::CommandFactory;
    use clap_complete::Shell;
    let shell = match shell {
        CompletionShell::Bash => Shell::Bash,
        CompletionShell::Zsh => Shell::Zsh,
        CompletionShell::Fish => Shell::Fish,
    };
    let mut out = Vec::new();
    clap_complete::generate(shell, &mut Cli::command(), "vmitune", &mut out);
    String::from_utf8(out).map_err(|e| Error::Numerical {
        what: "completions",
        message: e.to_string(),
    })
}

#[derive(Args, Debug)]
struct TemplateArgs {
    /// design: every key of a design problem, for recommend and validate; scenario: the keys of one scenario, for simulate, sweep and plot.
    #[arg(value_enum, value_name = "KIND")]
    kind: TemplateKind,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum TemplateKind {
    Design,
    Scenario,
}

const TEMPLATE_DESIGN: &str = include_str!("../templates/design.json");
const TEMPLATE_SCENARIO: &str = include_str!("../templates/scenario.json");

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
    grasp: GraspArgs,
    #[command(flatten)]
    controller: ControllerArgs,
    #[command(flatten)]
    uncertainty: UncertaintyArgs,
    #[command(flatten)]
    search: SearchArgs,
    #[command(flatten)]
    refused_hand: RefusedHandArgs,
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
    grasp: GraspArgs,
    #[command(flatten)]
    controller: ControllerArgs,
    #[command(flatten)]
    uncertainty: UncertaintyArgs,
    #[command(flatten)]
    refused_hand: RefusedHandArgs,
    #[command(flatten)]
    refused_search: RefusedSearchArgs,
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
    /// Also write every scenario checked as CSV to FILE (atomically): kind, inputs (kg, m/s, N/m, N·s/m), e, e_R, m_v (kg), utilization, stroke (m), peak force (N), contacts, pass, reasons; header with units.
    #[arg(long = "cases-csv", value_name = "FILE.csv")]
    cases_csv: Option<PathBuf>,
    /// Also write the JSON report to FILE (atomically).
    #[arg(long, value_name = "FILE")]
    output: Option<PathBuf>,
}

/// The uncertainty set, the case constraints and the Monte Carlo settings of a design
/// problem: what `recommend` and `validate` both check.
#[derive(Args, Debug)]
struct UncertaintyArgs {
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
    /// Largest stroke max|x_h − x_hd| over the whole run, m.
    #[arg(long = "max-stroke", value_name = "M", allow_hyphen_values = true)]
    max_stroke: Option<f64>,
    /// Largest peak contact force, N.
    #[arg(long = "max-peak-force", value_name = "N", allow_hyphen_values = true)]
    max_peak_force: Option<f64>,
    /// Margin γ in [0, 1): require m_v ≤ (1 − γ)·m_t/e [default: 0.2].
    #[arg(long, value_name = "GAMMA", allow_hyphen_values = true)]
    margin: Option<f64>,
    /// Monte Carlo samples over the uncertainty set (0 to 100000) [default: 1000, whatever the contact law; with a non-linear one each sample is a run through the law, with a controller the realized hand's].
    #[arg(long, value_name = "N")]
    samples: Option<usize>,
    /// Seed of the Monte Carlo draws [default: 1].
    #[arg(long, value_name = "SEED")]
    seed: Option<u64>,
}

/// Where and how `recommend` searches: bounds on the hand, constraints on the hand
/// alone, the objective, the grid. `validate` checks a given design and has none of them.
#[derive(Args, Debug, Default)]
struct SearchArgs {
    /// Design bounds on the hand mass m_i, kg (LO:HI) [default: m_t/100 : 10·m_t, clipped to 1e-6 : 1e8 kg].
    #[arg(long = "hand-mass-range", value_name = "LO:HI", value_parser = parse_range, allow_hyphen_values = true)]
    hand_mass_range: Option<Range>,
    /// Design bounds on the hand damping d_i, N·s/m (LO:HI) [default: m_t/100 : 100·m_t, numerically in s⁻¹·kg, at most 1e12].
    #[arg(long = "hand-damping-range", value_name = "LO:HI", value_parser = parse_range, allow_hyphen_values = true)]
    hand_damping_range: Option<Range>,
    /// Design bounds on the hand stiffness k_i, N/m (LO:HI) [default: m_t/1000 : 100·m_t, numerically in s⁻²·kg, at most 1e12].
    #[arg(long = "hand-stiffness-range", value_name = "LO:HI", value_parser = parse_range, allow_hyphen_values = true)]
    hand_stiffness_range: Option<Range>,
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
    /// Objective: match (closest to the margin boundary from below), min-force, min-stroke or max-window (the longest worst-case capture window; needs a grasp) [default: match].
    #[arg(long, value_name = "OBJ", value_parser = parse_objective)]
    objective: Option<Objective>,
    /// Grid points per axis of the log-spaced grid (2 to 100) [default: 32].
    #[arg(long, value_name = "N")]
    grid: Option<usize>,
}

/// Flags of other subcommands that cannot matter here: hidden from the help, parsed as
/// text, and refused with the reason (issue 15: no flag is accepted and ignored).
#[derive(Args, Debug)]
struct RefusedHandArgs {
    #[arg(
        long = "hand-mass",
        visible_alias = "mi",
        hide = true,
        allow_hyphen_values = true
    )]
    hand_mass: Option<String>,
    #[arg(
        long = "hand-damping",
        visible_alias = "di",
        hide = true,
        allow_hyphen_values = true
    )]
    hand_damping: Option<String>,
    #[arg(
        long = "hand-stiffness",
        visible_alias = "ki",
        hide = true,
        allow_hyphen_values = true
    )]
    hand_stiffness: Option<String>,
}

impl RefusedHandArgs {
    fn refuse(&self, why: &str) -> Result<(), Error> {
        refuse("--hand-mass", self.hand_mass.as_ref(), why)?;
        refuse("--hand-damping", self.hand_damping.as_ref(), why)?;
        refuse("--hand-stiffness", self.hand_stiffness.as_ref(), why)
    }
}

/// [`SearchArgs`] in `validate`, refused: it checks one design and does not search.
#[derive(Args, Debug)]
struct RefusedSearchArgs {
    #[arg(long = "hand-mass-range", hide = true, allow_hyphen_values = true)]
    hand_mass_range: Option<String>,
    #[arg(long = "hand-damping-range", hide = true, allow_hyphen_values = true)]
    hand_damping_range: Option<String>,
    #[arg(long = "hand-stiffness-range", hide = true, allow_hyphen_values = true)]
    hand_stiffness_range: Option<String>,
    #[arg(
        long = "max-natural-frequency",
        hide = true,
        allow_hyphen_values = true
    )]
    max_natural_frequency: Option<String>,
    #[arg(long = "damping-ratio-range", hide = true, allow_hyphen_values = true)]
    damping_ratio_range: Option<String>,
    #[arg(long, hide = true, allow_hyphen_values = true)]
    objective: Option<String>,
    #[arg(long, hide = true, allow_hyphen_values = true)]
    grid: Option<String>,
}

impl RefusedSearchArgs {
    fn refuse(&self) -> Result<(), Error> {
        let why = "it is a setting of recommend's search; validate checks the one given \
                   design over the uncertainty set (margin, stroke, peak force) and does not search";
        refuse("--hand-mass-range", self.hand_mass_range.as_ref(), why)?;
        refuse(
            "--hand-damping-range",
            self.hand_damping_range.as_ref(),
            why,
        )?;
        refuse(
            "--hand-stiffness-range",
            self.hand_stiffness_range.as_ref(),
            why,
        )?;
        refuse(
            "--max-natural-frequency",
            self.max_natural_frequency.as_ref(),
            why,
        )?;
        refuse(
            "--damping-ratio-range",
            self.damping_ratio_range.as_ref(),
            why,
        )?;
        refuse("--objective", self.objective.as_ref(), why)?;
        refuse("--grid", self.grid.as_ref(), why)
    }
}

/// The design overrides of `recommend` (`search` given) or `validate` (no search).
fn design_overrides(u: &UncertaintyArgs, search: Option<&SearchArgs>) -> DesignOverrides {
    let none = SearchArgs::default();
    let s = search.unwrap_or(&none);
    DesignOverrides {
        target_mass_range: u.target_mass_range,
        approach_speed_range: u.approach_speed_range,
        contact_stiffness_range: u.contact_stiffness_range,
        contact_damping_range: u.contact_damping_range,
        max_stroke: u.max_stroke,
        max_peak_force: u.max_peak_force,
        margin: u.margin,
        samples: u.samples,
        seed: u.seed,
        hand_mass_range: s.hand_mass_range,
        hand_damping_range: s.hand_damping_range,
        hand_stiffness_range: s.hand_stiffness_range,
        max_natural_frequency: s.max_natural_frequency,
        damping_ratio_range: s.damping_ratio_range,
        objective: s.objective,
        grid: s.grid,
    }
}

/// The scenario: a problem file and flags that fill or override it.
#[derive(Args, Debug, Clone)]
struct ScenarioArgs {
    /// JSON problem file (see problems/); flags override its values.
    #[arg(long, value_name = "FILE")]
    problem: Option<PathBuf>,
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

/// The gripper (docs/physics.md section 10): with a closing time and a capture depth
/// (here or in the problem file's `grasp` section) a run also reports the capture
/// sequence, and a design must capture in every scenario with the time margin.
#[derive(Args, Debug, Clone, Default)]
struct GraspArgs {
    /// Gripper closing time t_g, s (from the start of the closing to the fingers locked).
    #[arg(long = "closing-time", value_name = "S", allow_hyphen_values = true)]
    closing_time: Option<f64>,
    /// Capture depth D, m: the largest gap between the hand's face and the target at which the closing fingers still catch it.
    #[arg(long = "capture-depth", value_name = "M", allow_hyphen_values = true)]
    capture_depth: Option<f64>,
    /// Latency t_l from the first contact to the start of the closing, s [default: 0].
    #[arg(long = "grasp-latency", value_name = "S", allow_hyphen_values = true)]
    grasp_latency: Option<f64>,
    /// Largest relative speed |ẋ_t − ẋ_h| at the closing at which the fingers hold, m/s [default: no limit].
    #[arg(
        long = "max-catch-speed",
        value_name = "M_PER_S",
        allow_hyphen_values = true
    )]
    max_catch_speed: Option<f64>,
    /// Uncertainty range of the closing time t_g, s (LO:HI; the nominal t_g is its middle unless --closing-time is given).
    #[arg(long = "closing-time-range", value_name = "LO:HI", value_parser = parse_range, allow_hyphen_values = true)]
    closing_time_range: Option<Range>,
    /// Time margin μ of the capture requirement W ≥ (1 + μ)·(t_l + t_g) [default: 0.25].
    #[arg(long = "time-margin", value_name = "MU", allow_hyphen_values = true)]
    time_margin: Option<f64>,
}

/// The flight computer realizing the impedance (docs/physics.md section 11): with a
/// control rate (here or in the problem file's `controller` section) simulate also runs
/// the realized hand, and recommend and validate verify with it.
#[derive(Args, Debug, Clone, Default)]
struct ControllerArgs {
    /// Control rate f_c of the sampled impedance controller, Hz (the period T = 1/f_c).
    #[arg(long = "control-rate", value_name = "HZ", allow_hyphen_values = true)]
    control_rate: Option<f64>,
    /// Delay of the force and state readings, whole control periods [default: 0].
    #[arg(
        long = "control-delay",
        value_name = "PERIODS",
        allow_hyphen_values = true,
        value_parser = parse_delay
    )]
    control_delay: Option<u32>,
    /// Velocity servo bandwidth ω_s, rad/s (with --arm-mass; neither: an ideal servo, ẋ_h = v_c).
    #[arg(
        long = "servo-bandwidth",
        value_name = "RAD_PER_S",
        allow_hyphen_values = true
    )]
    servo_bandwidth: Option<f64>,
    /// The arm's apparent mass at the hand along the normal m_a, kg (with --servo-bandwidth).
    #[arg(long = "arm-mass", value_name = "KG", allow_hyphen_values = true)]
    arm_mass: Option<f64>,
    /// Phase of the sampling clock, periods in [0, 1): samples at (k + phase)·T after the first contact's start [default: 0].
    #[arg(
        long = "control-phase",
        value_name = "PERIODS",
        allow_hyphen_values = true
    )]
    control_phase: Option<f64>,
}

impl ControllerArgs {
    fn overrides(&self) -> vmitune::problem::ControllerOverrides {
        vmitune::problem::ControllerOverrides {
            rate: self.control_rate,
            delay: self.control_delay,
            servo_bandwidth: self.servo_bandwidth,
            arm_mass: self.arm_mass,
            phase: self.control_phase,
        }
    }
}

impl GraspArgs {
    fn overrides(&self) -> vmitune::problem::GraspOverrides {
        vmitune::problem::GraspOverrides {
            closing_time: self.closing_time,
            capture_depth: self.capture_depth,
            latency: self.grasp_latency,
            max_catch_speed: self.max_catch_speed,
            closing_time_range: self.closing_time_range,
            time_margin: self.time_margin,
        }
    }
}

/// The hand's impedance, for the subcommands that run a given hand (not `recommend`,
/// which designs it, nor `validate`, which takes `--design` or `--report`).
#[derive(Args, Debug, Clone, Default)]
struct HandArgs {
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
}

/// A hand given as a design or read from a recommend report, in place of the hand's
/// flags (`simulate`, `plot trace`).
#[derive(Args, Debug, Clone, Default)]
struct DesignSource {
    /// The hand to run: m_i, d_i, k_i in kg, N·s/m, N/m (as validate --design).
    #[arg(
        long,
        value_name = "MI,DI,KI",
        allow_hyphen_values = true,
        conflicts_with_all = ["report", "hand_mass", "hand_damping", "hand_stiffness"]
    )]
    design: Option<String>,
    /// A recommend report (JSON) to read back: its recommended hand, and its problem unless --problem is given.
    #[arg(
        long,
        value_name = "REPORT.json",
        conflicts_with_all = ["hand_mass", "hand_damping", "hand_stiffness"]
    )]
    report: Option<PathBuf>,
}

/// The problem file and the overrides of a run of one given hand: the hand's flags, or
/// `--design`, or a recommend report's design (and its problem unless `--problem`).
fn given_hand_run(
    scenario: &ScenarioArgs,
    hand: &HandArgs,
    source: &DesignSource,
) -> Result<(ProblemFile, ScenarioOverrides), Error> {
    let (file, design) = match (&source.report, &source.design) {
        (Some(path), _) => {
            let (file, hand) = vmitune::design::validate::read_report(path)?;
            let file = match &scenario.problem {
                Some(_) => scenario.problem()?,
                None => file,
            };
            (file, Some(hand))
        }
        (None, Some(d)) => (
            scenario.problem()?,
            Some(vmitune::design::validate::parse_design(d)?),
        ),
        (None, None) => (scenario.problem()?, None),
    };
    let hand = match design {
        Some(h) => HandArgs {
            hand_mass: Some(h.mass),
            hand_damping: Some(h.damping),
            hand_stiffness: Some(h.stiffness),
        },
        None => hand.clone(),
    };
    Ok((file, scenario.with_hand(&hand)))
}

/// `--contact-law`: a JSON law (`{"hertz": {...}}`), `hertz:K[:N]` or `linear:K[:D]`.
fn parse_contact_law(s: &str) -> Result<ContactLaw, String> {
    let t = s.trim();
    if t.starts_with('{') {
        return ContactLaw::from_json_text(t).map_err(|e| {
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
    /// The overrides without a hand (`recommend`, `validate`).
    fn overrides(&self) -> ScenarioOverrides {
        self.with_hand(&HandArgs::default())
    }

    /// The overrides with the hand's flags.
    fn with_hand(&self, h: &HandArgs) -> ScenarioOverrides {
        ScenarioOverrides {
            hand_mass: h.hand_mass,
            hand_damping: h.hand_damping,
            hand_stiffness: h.hand_stiffness,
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
            grasp: Default::default(),
            controller: Default::default(),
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
    #[command(flatten)]
    hand: HandArgs,
    #[command(flatten)]
    grasp: GraspArgs,
    #[command(flatten)]
    controller: ControllerArgs,
    #[command(flatten)]
    source: DesignSource,
    /// Print one JSON object (schema vmitune.simulate/1) instead of the summary (with contact_law and target_geometry when the problem gives them, realized and realization with a controller).
    #[arg(long)]
    json: bool,
    /// Write a CSV trace (t, x_h, x_t, v_h, v_t, force, in_contact; s, m, m/s, N) with the exact event times included; with a controller, the realized run's, with the commanded hand velocity v_c (m/s) and every sample's start and end.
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
    #[command(flatten)]
    hand: HandArgs,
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
    /// Hand and target position, velocity and contact force over time, every contact of one run; with a controller the realized run, with the commanded hand velocity.
    #[command(after_help = "Examples:
  vmitune plot trace --problem problems/paper-fig5.json --out trace.svg
  vmitune plot trace --report report.json --until 2 --out trace.svg
  vmitune plot trace --problem problems/controlled-capture.json --design 10.5374,580.288,80.5036 --out realized.svg
  vmitune plot trace --problem problems/paper-fig5.json --control-rate 100 --until 0.2 --out realized.svg")]
    Trace(PlotTraceArgs),
    /// The paper's Fig. 5: target velocity over time for hands A·[m_i d_i k_i] (default: the paper's case).
    #[command(after_help = "Examples:
  vmitune plot fig5 --out fig5.svg
  vmitune plot fig5 --values 0.5,1,3,5,10 --until 5 --out fig5.svg")]
    Fig5(PlotFig5Args),
    /// The paper's Fig. 6: e_R against A for m_i, d_i, k_i and all three scaled (default: the paper's case).
    #[command(after_help = "Examples:
  vmitune plot fig6 --out fig6.svg
  vmitune plot fig6 --from 0.5 --to 5 --steps 50 --out fig6.svg")]
    Fig6(PlotFig6Args),
    /// The paper's Fig. 9: simulated, impulse- and energy-predicted m_v against d_i (default: k_c = 5000 N/m).
    #[command(after_help = "Examples:
  vmitune plot fig9 --out fig9.svg
  vmitune plot fig9 --from 0 --to 200 --steps 41 --kc 20000 --out fig9.svg")]
    Fig9(PlotVmArgs),
    /// The paper's Fig. 10: as Fig. 9 (default: k_c = 50000 N/m).
    #[command(after_help = "Examples:
  vmitune plot fig10 --out fig10.svg")]
    Fig10(PlotVmArgs),
    /// e_R over a 2-D log slice of the design space with the matching, margin and constraint contours.
    #[command(after_help = "Examples:
  vmitune plot map --problem problems/upper-stage-1500kg.json --design 617,5598,2433 --out map.svg
  vmitune plot map --problem problems/paper-fig5.json --x di --y ki --y-range 1:1000 --resolution 40 --out map.svg")]
    Map(Box<PlotMapArgs>),
    /// The realized first contact's e_R and utilization against the control rate, with the margin lines (a controller needed: docs/physics.md section 11).
    #[command(after_help = "Examples:
  vmitune plot rate --problem problems/controlled-capture.json --design 10.5374,580.288,80.5036 --out rate.svg
  vmitune plot rate --problem problems/paper-fig5.json --control-rate 500 --from 20 --to 2000 --out rate.svg")]
    Rate(PlotRateArgs),
}

#[derive(Args, Debug)]
struct PlotRateArgs {
    #[command(flatten)]
    scenario: ScenarioArgs,
    #[command(flatten)]
    hand: HandArgs,
    #[command(flatten)]
    controller: ControllerArgs,
    #[command(flatten)]
    source: DesignSource,
    #[command(flatten)]
    out: PlotOut,
    /// Margin γ of the margin lines [default: the problem's design.margin, else 0.2].
    #[arg(long, value_name = "GAMMA", allow_hyphen_values = true)]
    margin: Option<f64>,
    /// First control rate, Hz [default: the controller's rate / 20].
    #[arg(long, value_name = "HZ", allow_hyphen_values = true)]
    from: Option<f64>,
    /// Last control rate, Hz [default: the controller's rate × 5].
    #[arg(long, value_name = "HZ", allow_hyphen_values = true)]
    to: Option<f64>,
    /// Number of rates, evenly spaced in log (1 to 2000) [default: 60].
    #[arg(long, value_name = "N")]
    steps: Option<usize>,
}

#[derive(Args, Debug)]
struct PlotOut {
    /// The SVG file to write (atomically).
    #[arg(long, value_name = "FILE.svg")]
    out: PathBuf,
}

#[derive(Args, Debug)]
// Refused with the reason at run time; not offered in the help.
#[command(mut_arg("restitution", |a| a.hide(true)))]
#[command(mut_arg("time_margin", |a| a.hide(true)))]
struct PlotTraceArgs {
    #[command(flatten)]
    scenario: ScenarioArgs,
    #[command(flatten)]
    hand: HandArgs,
    #[command(flatten)]
    grasp: GraspArgs,
    #[command(flatten)]
    controller: ControllerArgs,
    #[command(flatten)]
    source: DesignSource,
    #[command(flatten)]
    out: PlotOut,
    /// End of the plotted window, s [default: a quarter past the last contact; with a grasp also past the closing t_c and the capture window W]; past the end of a run that separated, its free motion after it.
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    until: Option<f64>,
}

/// The magnifications of `plot fig5 --values`: one clap value holding the whole list.
/// (A bare `Vec<f64>` would make clap expect many values of type f64 and panic on access.)
#[derive(Clone, Debug)]
struct Values(Vec<f64>);

/// `--control-delay`: a whole number of periods in `[0, MAX_DELAY]`, refused as the
/// problem file's `controller.delay` is (a negative or too large value names the range).
fn parse_delay(s: &str) -> Result<u32, String> {
    let max = vmitune::controller::MAX_DELAY;
    s.trim()
        .parse::<i128>()
        .ok()
        .filter(|d| (0..=i128::from(max)).contains(d))
        .map(|d| d as u32)
        .ok_or_else(|| {
            format!("controller.delay = {s}: expected a whole number of periods in [0, {max}]")
        })
}

fn parse_values(s: &str) -> Result<Values, String> {
    s.split(',')
        .map(|v| {
            v.trim().parse::<f64>().map_err(|_| {
                format!("values = {s}: expected numbers separated by commas, e.g. 0.5,1,3")
            })
        })
        .collect::<Result<_, _>>()
        .map(Values)
}

#[derive(Args, Debug)]
// Refused with the reason at run time; not offered in the help.
#[command(mut_arg("restitution", |a| a.hide(true)))]
struct PlotFig5Args {
    #[command(flatten)]
    scenario: ScenarioArgs,
    #[command(flatten)]
    hand: HandArgs,
    #[command(flatten)]
    out: PlotOut,
    /// Magnifications A, comma-separated (1 to 8) [default: 0.5,1,3,5,10].
    #[arg(long, value_name = "A,A,...", value_parser = parse_values, allow_hyphen_values = true)]
    values: Option<Values>,
    /// End of the plotted window, s [default: a quarter past the last contact].
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    until: Option<f64>,
}

#[derive(Args, Debug)]
// Refused with the reason at run time; not offered in the help.
#[command(mut_arg("restitution", |a| a.hide(true)))]
struct PlotFig6Args {
    #[command(flatten)]
    scenario: ScenarioArgs,
    #[command(flatten)]
    hand: HandArgs,
    #[command(flatten)]
    out: PlotOut,
    /// First magnification A [default: 0.1].
    #[arg(long, value_name = "A", allow_hyphen_values = true)]
    from: Option<f64>,
    /// Last magnification A [default: 10].
    #[arg(long, value_name = "A", allow_hyphen_values = true)]
    to: Option<f64>,
    /// Number of evenly spaced values of A (1 to 2000) [default: 100].
    #[arg(long, value_name = "N")]
    steps: Option<usize>,
}

#[derive(Args, Debug)]
// Refused with the reason at run time; not offered in the help.
#[command(mut_arg("hand_damping", |a| a.hide(true)))]
struct PlotVmArgs {
    #[command(flatten)]
    scenario: ScenarioArgs,
    #[command(flatten)]
    hand: HandArgs,
    #[command(flatten)]
    out: PlotOut,
    /// First d_i, N·s/m [default: 0].
    #[arg(long, value_name = "N_S_PER_M", allow_hyphen_values = true)]
    from: Option<f64>,
    /// Last d_i, N·s/m [default: 100].
    #[arg(long, value_name = "N_S_PER_M", allow_hyphen_values = true)]
    to: Option<f64>,
    /// Number of evenly spaced values of d_i (1 to 2000) [default: 51].
    #[arg(long, value_name = "N")]
    steps: Option<usize>,
}

fn parse_map_axis(s: &str) -> Result<MapAxis, String> {
    s.parse::<MapAxis>().map_err(|e| e.to_string())
}

#[derive(Args, Debug)]
// Refused with the reason at run time (the map draws the capture window's requirement,
// not the catch speed's); not offered in the help.
#[command(mut_arg("max_catch_speed", |a| a.hide(true)))]
struct PlotMapArgs {
    #[command(flatten)]
    scenario: ScenarioArgs,
    #[command(flatten)]
    hand: HandArgs,
    #[command(flatten)]
    grasp: GraspArgs,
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
    #[arg(
        long,
        value_name = "MI,DI,KI",
        allow_hyphen_values = true,
        conflicts_with_all = ["hand_mass", "hand_damping", "hand_stiffness"]
    )]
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

/// `--seed` seeds the Monte Carlo draws; with none drawn (`--samples 0`, or no
/// uncertainty range to draw from) it cannot change the result and is refused. A
/// positive `--samples` or `validate --sweep-points` (`sweep_points`) without a range is
/// a budget with nothing to spend it on: taken, with a warning that says so (returned).
fn unused_draws(
    u: &UncertaintyArgs,
    sweep_points: Option<usize>,
    problem: &DesignProblem,
) -> Result<Vec<String>, Error> {
    let q = &problem.uncertainty;
    let ranges = [
        q.target_mass,
        q.approach_speed,
        q.contact_stiffness,
        q.contact_damping,
        q.closing_time,
    ]
    .into_iter()
    .flatten()
    .any(|r| r.hi > r.lo);
    let no_range = "the problem has no uncertainty range (target mass, approach speed, contact \
                    stiffness or damping, closing time)";
    let why = if problem.settings.samples == 0 {
        "with 0 Monte Carlo samples nothing is drawn".to_string()
    } else if !ranges {
        format!("{no_range}, so no Monte Carlo sample is drawn")
    } else {
        return Ok(Vec::new());
    };
    refuse("--seed", u.seed, &why)?;
    let mut warnings = Vec::new();
    if !ranges {
        if let Some(n) = u.samples.filter(|&n| n > 0) {
            warnings.push(format!(
                "--samples {n}: no Monte Carlo sample is drawn: {no_range}"
            ));
        }
        if let Some(n) = sweep_points.filter(|&n| n > 0) {
            warnings.push(format!("--sweep-points {n}: no range is swept: {no_range}"));
        }
    }
    Ok(warnings)
}

/// Refuses a flag that cannot change the result of this run (issue 15: no flag is
/// accepted and ignored), saying why.
fn refuse<T: std::fmt::Display>(flag: &str, given: Option<T>, why: &str) -> Result<(), Error> {
    match given {
        Some(v) => Err(Error::invalid(flag, v, format!("no {flag} here: {why}"))),
        None => Ok(()),
    }
}

/// The hand flag of one impedance parameter.
fn hand_flag(h: &HandArgs, param: MapAxis) -> (&'static str, Option<f64>) {
    match param {
        MapAxis::Mi => ("--hand-mass", h.hand_mass),
        MapAxis::Di => ("--hand-damping", h.hand_damping),
        MapAxis::Ki => ("--hand-stiffness", h.hand_stiffness),
    }
}

/// `--restitution` moves only the matching boundary m_t/e, which these plots do not draw.
fn refuse_restitution(s: &ScenarioArgs, command: &str) -> Result<(), Error> {
    refuse(
        "--restitution",
        s.restitution,
        &format!(
            "it moves only the matching boundary m_t/e, which {command} does not draw \
             (simulate, sweep, plot fig9/fig10 and plot map use it)"
        ),
    )
}

/// Prints the library's warnings on stderr, one line each (issue 15 item 18).
fn print_warnings(warnings: Vec<String>) {
    for w in warnings {
        err_line(&format!("warning: {w}"));
    }
}

fn exit_code(e: &Error) -> u8 {
    match e {
        Error::Numerical { .. } => 1,
        _ => 2,
    }
}

/// Prints `text` on standard output. A closed pipe (`vmitune … | head -1`) ends the
/// process quietly with success, as a Unix filter does; every file was written before.
fn out(text: &str) -> Result<(), Error> {
    out_parts(&[text])
}

/// [`out`] of the concatenation of `parts`.
fn out_parts<S: AsRef<str>>(parts: &[S]) -> Result<(), Error> {
    stdout_result(vmitune::output::print_stdout_parts(parts))
}

/// [`out`] of text made a part at a time ([`vmitune::output::print_stdout_streamed`]).
fn out_streamed(
    produce: impl FnOnce(
        &mut dyn FnMut(&str) -> std::io::Result<()>,
    ) -> Result<std::io::Result<()>, Error>,
) -> Result<(), Error> {
    stdout_result(vmitune::output::print_stdout_streamed(produce))
}

/// A write to standard output's end: a closed pipe exits quietly with success.
fn stdout_result(r: Result<(), StdoutError>) -> Result<(), Error> {
    match r {
        Ok(()) => Ok(()),
        Err(StdoutError::BrokenPipe) => std::process::exit(0),
        Err(StdoutError::Failed(e)) => Err(e),
    }
}

/// Prints `text` on standard error; a failure to do so has nobody left to tell.
fn stderr_text(text: &str) {
    use std::io::Write;
    let _ = std::io::stderr().lock().write_all(text.as_bytes());
}

/// Prints one line on standard error, after `vmitune: `.
fn err_line(text: &str) {
    stderr_text(&format!("vmitune: {text}\n"));
}

/// The command's input and output paths with their flags, checked before any work:
/// no output may be the same file as an input or as another output.
fn check_paths(paths: &[(&str, &Option<PathBuf>, Role)]) -> Result<(), Error> {
    let given: Vec<(&str, &Path, Role)> = paths
        .iter()
        .filter_map(|(flag, p, role)| p.as_deref().map(|p| (*flag, p, *role)))
        .collect();
    check_distinct(&given)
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
    check_paths(&[
        ("--problem", &args.scenario.problem, Role::Input),
        ("--report", &args.source.report, Role::Input),
        ("--trace", &args.trace, Role::Output),
    ])?;
    let (problem, mut o) = given_hand_run(&args.scenario, &args.hand, &args.source)?;
    o.grasp = args.grasp.overrides();
    o.controller = args.controller.overrides();
    let scenario = problem.scenario(&o)?;
    let settings = problem.settings(&o)?;
    let rigid = problem.rigid_target(&o)?;
    let time_margin = problem.time_margin(&o)?;
    // The realized hand first: a refusal (through a non-linear law) before the ideal run.
    let realized = match scenario.controller {
        Some(_) => Some(vmitune::realize(&scenario, &settings)?),
        None => None,
    };
    let scenario = scenario.with_controller(None);
    let step = |first: Option<f64>, total: f64| match args.trace_step {
        Some(s) => s,
        None => vmitune::simulation::auto_trace_step(first, total),
    };
    // A law without a linear stand-in in range is refused before the run, not after it.
    vmitune::simulation::linear_stand_in(&scenario)?;
    let sim = vmitune::simulate(&scenario, &settings)?;
    let mut report = SimulateReport::from_simulation(&sim)?.with_time_margin(time_margin);
    if let Some((run, loop_)) = &realized {
        report = report.with_realization(run, loop_);
    }
    // With a controller the trace is the realized run's, the report's `realized` part.
    let traced = realized.as_ref().map_or(&sim, |(run, _)| run);
    let rows = match &args.trace {
        Some(_) => Some(traced.trace(step(traced.first_contact().duration, traced.final_time))?),
        None => None,
    };
    if let Some(target) = &rigid {
        report = report.with_target_geometry(target)?;
    }
    if let (Some(path), Some(rows)) = (&args.trace, rows) {
        let commanded = realized.is_some();
        // Streamed: a trace may have millions of rows.
        vmitune::output::write_atomic_with(path, |w| {
            let header = "t,x_h,x_t,v_h,v_t,force,in_contact";
            writeln!(w, "{header}{}", if commanded { ",v_c" } else { "" })?;
            for r in &rows {
                write!(
                    w,
                    "{:e},{:e},{:e},{:e},{:e},{:e},{}",
                    r.t, r.x_h, r.x_t, r.v_h, r.v_t, r.force, r.in_contact as u8
                )?;
                match r.v_c.filter(|_| commanded) {
                    Some(v) => writeln!(w, ",{v:e}")?,
                    None => writeln!(w)?,
                }
            }
            Ok(())
        })?;
    }
    print_warnings(problem.unit_warnings(&o));
    if args.json {
        out(&format!("{}\n", json(&report)?))?;
    } else {
        out(&report.to_text())?;
    }
    Ok(())
}

fn run_sweep(args: &SweepArgs, quiet: bool) -> Result<(), Error> {
    let mut problem = args.scenario.problem()?;
    // Without --scale every row sets the swept parameter itself: its flag would be
    // overwritten (with --scale it is the base the multipliers scale), and the base hand
    // needs none (where the problem has none, the first value stands in).
    let mut hand = args.hand.clone();
    if !args.scale {
        let (flag, slot, in_file, name) = match args.param {
            SweepParam::Mi => (
                "--hand-mass",
                Some(&mut hand.hand_mass),
                problem.hand.mass,
                "mi",
            ),
            SweepParam::Di => (
                "--hand-damping",
                Some(&mut hand.hand_damping),
                problem.hand.damping,
                "di",
            ),
            SweepParam::Ki => (
                "--hand-stiffness",
                Some(&mut hand.hand_stiffness),
                problem.hand.stiffness,
                "ki",
            ),
            SweepParam::All => ("", None, None, "all"),
        };
        if let Some(slot) = slot {
            refuse(
                flag,
                *slot,
                &format!(
                    "--param {name} without --scale takes its values from --from to --to; \
                     give --scale to sweep multipliers of it"
                ),
            )?;
            if in_file.is_none() {
                *slot = Some(args.from);
            }
        }
    }
    let mut unused = unused_grasp(&mut problem, "sweep")?;
    unused.extend(unused_controller(&mut problem, "sweep")?);
    let o = args.scenario.with_hand(&hand);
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
    let report = sweep_with_progress(&scenario, &settings, &spec, as_progress(&bar))?;
    drop(bar);
    print_warnings(problem.unit_warnings(&o));
    print_warnings(unused);
    if args.json {
        out_streamed(|write| Ok(report.write_json(&mut *write)?.and_then(|()| write("\n"))))?;
    } else if args.csv {
        out(&report.to_csv())?;
    } else {
        out(&report.to_text())?;
    }
    Ok(())
}

fn run_recommend(args: &RecommendArgs, quiet: bool) -> Result<bool, Error> {
    args.refused_hand.refuse(
        "recommend designs the hand; bound its search with --hand-mass-range, \
         --hand-damping-range, --hand-stiffness-range, or check a given hand with \
         validate --design MI,DI,KI",
    )?;
    check_paths(&[
        ("--problem", &args.scenario.problem, Role::Input),
        ("--output", &args.output, Role::Output),
        ("--html", &args.html, Role::Output),
    ])?;
    let file = args.scenario.problem()?;
    let o = design_overrides(&args.uncertainty, Some(&args.search));
    let so = ScenarioOverrides {
        grasp: args.grasp.overrides(),
        controller: args.controller.overrides(),
        ..args.scenario.overrides()
    };
    let problem = DesignProblem::from_file(&file, &so, &o)?;
    let draws = unused_draws(&args.uncertainty, None, &problem)?;
    if args.html.is_some() {
        // Refused before the search starts.
        file.require_linear_law(
            &args.scenario.overrides(),
            "recommend --html",
            MAP_IS_LINEAR,
        )?;
    }
    let bar = Bar::new(quiet);
    let report =
        RecommendReport::with_progress(&problem, as_progress(&bar))?.with_realization(&problem)?;
    let text = json(&report)?;
    if let Some(path) = &args.output {
        vmitune::output::write_atomic(path, format!("{text}\n").as_bytes())?;
    }
    if let Some(path) = &args.html {
        let page = vmitune::html::recommend_html(
            &problem,
            &report,
            file.description.as_deref(),
            as_progress(&bar),
        )?;
        vmitune::output::write_atomic(path, page.as_bytes())?;
    }
    drop(bar);
    print_warnings(problem.unit_warnings());
    print_warnings(draws);
    if args.json {
        out(&format!("{text}\n"))?;
    } else {
        out(&report.to_text())?;
    }
    if !report.found() {
        err_line(report.warnings.last().map_or("no design", |w| w.as_str()));
    }
    Ok(report.found())
}

fn run_validate(args: &ValidateArgs, quiet: bool) -> Result<bool, Error> {
    args.refused_hand
        .refuse("validate checks the hand of --design MI,DI,KI or --report REPORT.json")?;
    args.refused_search.refuse()?;
    check_paths(&[
        ("--problem", &args.scenario.problem, Role::Input),
        ("--report", &args.report, Role::Input),
        ("--output", &args.output, Role::Output),
        ("--cases-csv", &args.cases_csv, Role::Output),
    ])?;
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
    let o = design_overrides(&args.uncertainty, None);
    let so = ScenarioOverrides {
        grasp: args.grasp.overrides(),
        controller: args.controller.overrides(),
        ..args.scenario.overrides()
    };
    let problem = DesignProblem::from_file(&file, &so, &o)?;
    let draws = unused_draws(&args.uncertainty, args.sweep_points, &problem)?;
    let settings = ValidationSettings {
        samples: problem.settings.samples,
        seed: problem.settings.seed,
        sweep_points: args
            .sweep_points
            .unwrap_or(vmitune::design::validate::DEFAULT_SWEEP_POINTS),
    };
    let bar = Bar::new(quiet);
    let report = validate_design_with_progress(&problem, hand, &settings, as_progress(&bar))?
        .with_realization(&problem, &settings)?;
    drop(bar);
    print_warnings(problem.unit_warnings());
    print_warnings(draws);
    let text = json(&report)?;
    if let Some(path) = &args.output {
        vmitune::output::write_atomic(path, format!("{text}\n").as_bytes())?;
    }
    if let Some(path) = &args.cases_csv {
        vmitune::output::write_atomic(path, report.cases_csv()?.as_bytes())?;
    }
    if args.json {
        out(&format!("{text}\n"))?;
    } else {
        out(&report.to_text())?;
    }
    Ok(report.pass)
}

/// The problem file of a figure: `--problem`, else the paper's case shipped in problems/;
/// a `grasp` section is dropped (the figures are the paper's first contacts and runs).
fn figure_problem(scenario: &ScenarioArgs, default: &str) -> Result<ProblemFile, Error> {
    let mut file = match &scenario.problem {
        Some(p) => ProblemFile::load(p)?,
        None => ProblemFile::from_json(default, Path::new("built-in paper case"))?,
    };
    unused_grasp(&mut file, "the paper's figures")?;
    print_warnings(unused_controller(&mut file, "the paper's figures")?);
    Ok(file)
}

/// Drops a problem file's `controller` section for `command`, which runs the ideal
/// impedance hand, with the warning that says so (none when there is no such section); a
/// bad section is still refused.
fn unused_controller(file: &mut ProblemFile, command: &str) -> Result<Vec<String>, Error> {
    if file.controller.is_none() {
        return Ok(Vec::new());
    }
    file.controller(&ScenarioOverrides::default())?;
    file.controller = None;
    Ok(vec![format!(
        "the problem's controller section is not used by {command}, which runs the ideal \
         impedance hand (simulate runs the realized one)"
    )])
}

/// Drops a problem file's `grasp` section for `command`, which does not model the
/// capture sequence, with the warning that says so (none when there is no such
/// section); a bad section is still refused.
fn unused_grasp(file: &mut ProblemFile, command: &str) -> Result<Vec<String>, Error> {
    if file.grasp.is_none() {
        return Ok(Vec::new());
    }
    file.grasp(&ScenarioOverrides::default())?;
    file.grasp = None;
    Ok(vec![format!(
        "the problem's grasp section is not used by {command} (simulate, recommend, \
         validate, plot trace and plot map model the capture)"
    )])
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
    vmitune::output::write_atomic(&out.out, svg.as_bytes())
}

fn run_plot(args: &PlotArgs, quiet: bool) -> Result<(), Error> {
    let (scenario, report, svg) = match &args.kind {
        PlotKind::Trace(a) => (&a.scenario, &a.source.report, &a.out),
        PlotKind::Fig5(a) => (&a.scenario, &None, &a.out),
        PlotKind::Fig6(a) => (&a.scenario, &None, &a.out),
        PlotKind::Fig9(a) | PlotKind::Fig10(a) => (&a.scenario, &None, &a.out),
        PlotKind::Map(a) => (&a.scenario, &None, &a.out),
        PlotKind::Rate(a) => (&a.scenario, &a.source.report, &a.out),
    };
    check_paths(&[
        ("--problem", &scenario.problem, Role::Input),
        ("--report", report, Role::Input),
        ("--out", &Some(svg.out.clone()), Role::Output),
    ])?;
    match &args.kind {
        PlotKind::Trace(a) => {
            refuse_restitution(&a.scenario, "plot trace")?;
            refuse(
                "--time-margin",
                a.grasp.time_margin,
                "the trace draws the closing and the window, not the time margin's \
                 requirement (simulate, recommend and validate judge it)",
            )?;
            let (problem, mut o) = given_hand_run(&a.scenario, &a.hand, &a.source)?;
            o.grasp = a.grasp.overrides();
            o.controller = a.controller.overrides();
            let scenario = problem.scenario(&o)?;
            let settings = problem.settings(&o)?;
            vmitune::simulation::linear_stand_in(&scenario)?;
            // With a controller, the realized run (docs/physics.md section 11).
            let sim = match scenario.controller {
                Some(_) => {
                    let (run, _) = vmitune::realize(&scenario, &settings)?;
                    let unstable = vmitune::report::run_warnings(&run)
                        .into_iter()
                        .filter(|_| run.stop_reason == vmitune::StopReason::Unstable);
                    print_warnings(unstable.take(1).collect());
                    run
                }
                None => vmitune::simulate(&scenario, &settings)?,
            };
            let svg = vmitune::plot::trace(&sim, a.until)?.svg;
            print_warnings(problem.unit_warnings(&o));
            write_svg(&a.out, &svg)
        }
        PlotKind::Fig5(a) => {
            refuse_restitution(&a.scenario, "plot fig5")?;
            let problem = figure_problem(&a.scenario, PAPER_FIG5)?;
            let o = a.scenario.with_hand(&a.hand);
            problem.require_linear_law(&o, "plot fig5", PAPER_FIGURES_ARE_LINEAR)?;
            let values = a
                .values
                .clone()
                .map(|v| v.0)
                .unwrap_or_else(|| vmitune::plot::DEFAULT_FIG5_VALUES.to_vec());
            let fig = vmitune::plot::fig5(
                &problem.scenario(&o)?,
                &problem.settings(&o)?,
                &values,
                a.until,
            )?;
            print_warnings(problem.unit_warnings(&o));
            write_svg(&a.out, &fig.svg)
        }
        PlotKind::Fig6(a) => {
            refuse_restitution(&a.scenario, "plot fig6")?;
            let problem = figure_problem(&a.scenario, PAPER_FIG5)?;
            let o = a.scenario.with_hand(&a.hand);
            problem.require_linear_law(&o, "plot fig6", PAPER_FIGURES_ARE_LINEAR)?;
            let fig = vmitune::plot::fig6(
                &problem.scenario(&o)?,
                &problem.settings(&o)?,
                a.from.unwrap_or(vmitune::plot::FIG6_FROM),
                a.to.unwrap_or(vmitune::plot::FIG6_TO),
                a.steps.unwrap_or(vmitune::plot::FIG6_STEPS),
            )?;
            print_warnings(problem.unit_warnings(&o));
            write_svg(&a.out, &fig.svg)
        }
        PlotKind::Fig9(a) | PlotKind::Fig10(a) => {
            let (default, name, command) = match &args.kind {
                PlotKind::Fig9(_) => (PAPER_FIG9, "Fig. 9", "plot fig9"),
                _ => (PAPER_FIG10, "Fig. 10", "plot fig10"),
            };
            refuse(
                "--hand-damping",
                a.hand.hand_damping,
                &format!("{command} draws m_v against d_i from --from to --to (N·s/m)"),
            )?;
            let problem = figure_problem(&a.scenario, default)?;
            let mut o = a.scenario.with_hand(&a.hand);
            // The figure sweeps d_i: a file without one (a design problem) gets a
            // placeholder, not a demand for the flag refused above.
            if problem.hand.damping.is_none() {
                o.hand_damping = Some(0.0);
            }
            problem.require_linear_law(&o, command, PAPER_FIGURES_ARE_LINEAR)?;
            let fig = vmitune::plot::virtual_mass_figure(
                &problem.scenario(&o)?,
                &problem.settings(&o)?,
                a.from.unwrap_or(0.0),
                a.to.unwrap_or(100.0),
                a.steps.unwrap_or(51),
                name,
            )?;
            print_warnings(problem.unit_warnings(&o));
            write_svg(&a.out, &fig.svg)
        }
        PlotKind::Map(a) => run_map(a, quiet),
        PlotKind::Rate(a) => {
            let (mut problem, mut o) = given_hand_run(&a.scenario, &a.hand, &a.source)?;
            let unused = unused_grasp(&mut problem, "plot rate")?;
            o.controller = a.controller.overrides();
            let scenario = problem.scenario(&o)?;
            let settings = problem.settings(&o)?;
            let rate = scenario
                .controller
                .map(|c| c.rate)
                .ok_or_else(|| Error::Missing {
                    field: "controller.rate".into(),
                    hint:
                        "plot rate needs a controller: give --control-rate or \"controller.rate\" \
                       in the problem file"
                            .into(),
                })?;
            let clip =
                |f: f64| f.clamp(vmitune::controller::MIN_RATE, vmitune::controller::MAX_RATE);
            let margin = a
                .margin
                .or(problem.design.margin)
                .unwrap_or(vmitune::design::problem::DEFAULT_MARGIN);
            let fig = vmitune::plot::rate(
                &scenario,
                &settings,
                margin,
                a.from.unwrap_or(clip(rate / 20.0)),
                a.to.unwrap_or(clip(rate * 5.0)),
                a.steps.unwrap_or(vmitune::plot::RATE_STEPS),
            )?;
            print_warnings(problem.unit_warnings(&o));
            print_warnings(unused);
            write_svg(&a.out, &fig.svg)
        }
    }
}

fn run_map(a: &PlotMapArgs, quiet: bool) -> Result<(), Error> {
    refuse(
        "--max-catch-speed",
        a.grasp.max_catch_speed,
        "the map draws the capture window's requirement, not the catch speed's \
         (simulate, recommend, validate and plot trace judge it)",
    )?;
    let mut file = a.scenario.problem()?;
    print_warnings(unused_controller(&mut file, "plot map")?);
    let so = ScenarioOverrides {
        grasp: a.grasp.overrides(),
        ..a.scenario.with_hand(&a.hand)
    };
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
    for (axis, range, range_flag) in [(x, a.x_range, "--x-range"), (y, a.y_range, "--y-range")] {
        if range.is_some() {
            let (flag, v) = hand_flag(&a.hand, axis);
            refuse(
                flag,
                v,
                &format!("{range_flag} gives the map's range of this parameter"),
            )?;
        }
    }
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
        capture: vmitune::plot::map::MapCapture::of(&problem),
    };
    let bar = Bar::new(quiet);
    let map = vmitune::plot::design_map(&inputs, &spec, as_progress(&bar))?;
    drop(bar);
    print_warnings(problem.unit_warnings());
    write_svg(&a.out, &map.figure.svg)
}

/// clap's message for a usage error, `error: ` replaced by `vmitune: `. A bad value
/// (`invalid value 'abc' for '--hand-mass <KG>': …`) is one line, like every other bad
/// input; a usage error whose first line is not the whole story (the missing arguments,
/// "a similar argument exists", the usage line) is printed whole.
fn usage_error_text(rendered: &str) -> String {
    let body = rendered.trim_start_matches("error: ");
    let substantive: Vec<&str> = body
        .lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with("For more information"))
        .collect();
    if substantive.len() <= 1 {
        let line = substantive.first().copied().unwrap_or("invalid arguments");
        format!("vmitune: {line}\n")
    } else {
        let mut text = format!("vmitune: {}", body.trim_end());
        text.push('\n');
        text
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            let code = ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2));
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                // Help and version on stdout, through the same writer as every report
                // (`vmitune --help | head -1` ends quietly).
                return match out(&e.render().to_string()) {
                    Ok(()) => code,
                    Err(err) => {
                        err_line(&err.to_string());
                        ExitCode::from(2)
                    }
                };
            }
            if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
                stderr_text(&e.render().to_string());
                return code;
            }
            stderr_text(&usage_error_text(&e.render().to_string()));
            return ExitCode::from(2);
        }
    };
    let result = match &cli.command {
        Command::Simulate(a) => run_simulate(a).map(|()| true),
        Command::Sweep(a) => run_sweep(a, cli.quiet).map(|()| true),
        Command::Recommend(a) => run_recommend(a, cli.quiet),
        Command::Validate(a) => run_validate(a, cli.quiet),
        Command::Plot(a) => run_plot(a, cli.quiet).map(|()| true),
        Command::Completions(a) => completions(a.shell).and_then(|text| out(&text).map(|()| true)),
        Command::Template(a) => out(match a.kind {
            TemplateKind::Design => TEMPLATE_DESIGN,
            TemplateKind::Scenario => TEMPLATE_SCENARIO,
        })
        .map(|()| true),
    };
    match result {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(1),
        Err(e) => {
            err_line(&e.to_string());
            ExitCode::from(exit_code(&e))
        }
    }
}
