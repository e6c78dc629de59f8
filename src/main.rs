//! The `vmitune` command: parses and validates arguments, calls the library, prints.
//!
//! Exit codes: 0 success, 1 ran but no design / validation failed, 2 bad input or usage.

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;
use vmitune::design::{
    DesignOverrides, DesignProblem, Objective, RecommendReport, ValidationSettings, validate_design,
};
use vmitune::problem::{ProblemFile, Range, ScenarioOverrides};
use vmitune::report::SimulateReport;
use vmitune::sweep::{SweepParam, SweepSpec, sweep};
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
    /// Uncertainty range of the target mass m_t, kg (LO:HI).
    #[arg(long = "target-mass-range", value_name = "LO:HI", value_parser = parse_range, allow_hyphen_values = true)]
    target_mass_range: Option<Range>,
    /// Uncertainty range of the approach speed v0, m/s (LO:HI).
    #[arg(long = "approach-speed-range", value_name = "LO:HI", value_parser = parse_range, allow_hyphen_values = true)]
    approach_speed_range: Option<Range>,
    /// Uncertainty range of the contact stiffness k_c, N/m (LO:HI).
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
    /// Monte Carlo samples over the uncertainty set (0 to 100000) [default: 1000].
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
    /// Target mass m_t along the contact normal, kg.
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
    /// Print one JSON object (schema vmitune.simulate/1) instead of the summary.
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

fn run_simulate(args: &SimulateArgs) -> Result<(), Error> {
    let problem = args.scenario.problem()?;
    let o = args.scenario.overrides();
    let scenario = problem.scenario(&o)?;
    let settings = problem.settings(&o)?;
    let sim = vmitune::simulate(&scenario, &settings)?;
    let report = SimulateReport::from_simulation(&sim);
    if let Some(path) = &args.trace {
        let step = match args.trace_step {
            Some(s) => s,
            None => sim.first_contact().duration.unwrap_or(sim.final_time) / 50.0,
        };
        let rows = sim.trace(step)?;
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

fn run_sweep(args: &SweepArgs) -> Result<(), Error> {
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
    let report = sweep(&scenario, &settings, &spec)?;
    if args.json {
        println!("{}", json(&report)?);
    } else if args.csv {
        print!("{}", report.to_csv());
    } else {
        print!("{}", report.to_text());
    }
    Ok(())
}

fn run_recommend(args: &RecommendArgs) -> Result<bool, Error> {
    let file = args.scenario.problem()?;
    let o = args.design.overrides();
    let problem = DesignProblem::from_file(&file, &args.scenario.overrides(), &o)?;
    let report = RecommendReport::new(&problem)?;
    let text = json(&report)?;
    if let Some(path) = &args.output {
        vmitune::report::write_atomic(path, format!("{text}\n").as_bytes())?;
    }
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

fn run_validate(args: &ValidateArgs) -> Result<bool, Error> {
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
    let report = validate_design(&problem, hand, &settings)?;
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
        Command::Sweep(a) => run_sweep(a).map(|()| true),
        Command::Recommend(a) => run_recommend(a),
        Command::Validate(a) => run_validate(a),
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
