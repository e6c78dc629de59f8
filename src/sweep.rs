//! Parameter sweeps (the paper's Figs. 5, 6, 9 and 10): one impedance parameter, or all
//! three together (Eq. 8), over evenly spaced values, each row a full simulation.

use crate::error::{Error, Result, check_range};
use crate::model::{Impedance, Scenario};
use crate::report::{UndefinedMap, vmi_value};
use crate::simulation::{
    Classification, SimulationSettings, boundary_of, linear_stand_in,
    simulate_counting_later_contacts,
};
use crate::virtual_mass::predict;
use rayon::prelude::*;
use serde::Serialize;

impl SweepRow {
    /// The row of swept value `value` for `hand`: the run `sim`, its simulated virtual
    /// mass `vm` and averages `avg` (Eqs. 11, 14, 17), and the prediction `p`.
    fn new(
        value: f64,
        hand: Impedance,
        sim: &crate::simulation::Simulation,
        vm: &crate::virtual_mass::Vmi,
        avg: &crate::virtual_mass::Averages,
        p: &crate::virtual_mass::Prediction,
    ) -> Self {
        let mut undefined = UndefinedMap::new();
        let first = sim.first_contact();
        SweepRow {
            value,
            hand_mass: hand.mass,
            hand_damping: hand.damping,
            hand_stiffness: hand.stiffness,
            e_r: first.e_r,
            classification: sim.classification(),
            duration: first.duration,
            contacts: sim.contacts.len(),
            virtual_mass: RowVirtualMass {
                simulated: vmi_value(vm, "virtual_mass.simulated", &mut undefined),
                impulse: vmi_value(&avg.impulse, "virtual_mass.impulse", &mut undefined),
                energy: vmi_value(&avg.energy, "virtual_mass.energy", &mut undefined),
            },
            prediction: RowPrediction {
                impulse: vmi_value(&p.impulse, "prediction.impulse", &mut undefined),
                energy: vmi_value(&p.energy, "prediction.energy", &mut undefined),
            },
            undefined,
        }
    }
}

/// Schema name of the `sweep` report.
pub const SWEEP_SCHEMA: &str = "vmitune.sweep/1";
/// Largest number of sweep steps accepted.
pub const MAX_STEPS: usize = 100_000;

/// The swept parameter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SweepParam {
    /// Hand mass `m_i`.
    Mi,
    /// Hand damping `d_i`.
    Di,
    /// Hand stiffness `k_i`.
    Ki,
    /// All three, as multipliers `A` of the base values (Eq. 8).
    All,
}

impl std::str::FromStr for SweepParam {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "mi" => Ok(SweepParam::Mi),
            "di" => Ok(SweepParam::Di),
            "ki" => Ok(SweepParam::Ki),
            "all" => Ok(SweepParam::All),
            other => Err(Error::invalid("param", other, "mi, di, ki or all")),
        }
    }
}

/// What to sweep.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SweepSpec {
    /// The parameter.
    pub param: SweepParam,
    /// First value (or multiplier).
    pub from: f64,
    /// Last value (or multiplier).
    pub to: f64,
    /// Number of values, at least 1 (with 1, only `from`).
    pub steps: usize,
    /// Values are multipliers `A` of the base values.
    pub scale: bool,
}

impl SweepSpec {
    /// Checks the bounds and the number of steps.
    pub fn validate(&self) -> Result<()> {
        check_range("from", self.from, -f64::MAX, false, f64::MAX, "")?;
        check_range("to", self.to, -f64::MAX, false, f64::MAX, "")?;
        if self.steps == 0 || self.steps > MAX_STEPS {
            return Err(Error::invalid(
                "steps",
                self.steps,
                format!("a whole number from 1 to {MAX_STEPS}"),
            ));
        }
        if self.param == SweepParam::All && !self.scale {
            return Err(Error::invalid(
                "param",
                "all",
                "--scale with --param all: the three parameters are scaled together by A",
            ));
        }
        Ok(())
    }

    /// The swept values, evenly spaced from `from` to `to`.
    pub fn values(&self) -> Vec<f64> {
        if self.steps == 1 {
            return vec![self.from];
        }
        let n = (self.steps - 1) as f64;
        (0..self.steps)
            .map(|i| self.from + (self.to - self.from) * (i as f64 / n))
            .collect()
    }

    /// The hand at one swept value.
    pub fn hand(&self, base: &Impedance, value: f64) -> Impedance {
        let mut h = *base;
        let pick = |b: f64| if self.scale { value * b } else { value };
        match self.param {
            SweepParam::Mi => h.mass = pick(base.mass),
            SweepParam::Di => h.damping = pick(base.damping),
            SweepParam::Ki => h.stiffness = pick(base.stiffness),
            SweepParam::All => h = base.scaled(value),
        }
        h
    }
}

/// Virtual masses of a sweep row.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RowVirtualMass {
    /// Simulated (Eq. 11 inverted), kg.
    pub simulated: Option<f64>,
    /// Impulse-based average of the simulated contact, kg.
    pub impulse: Option<f64>,
    /// Energy-based average of the simulated contact, kg.
    pub energy: Option<f64>,
}

/// Predicted virtual masses of a sweep row.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RowPrediction {
    /// Impulse-based prediction, kg.
    pub impulse: Option<f64>,
    /// Energy-based prediction, kg.
    pub energy: Option<f64>,
}

/// One row of a sweep.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SweepRow {
    /// The swept value (a multiplier with `--scale`).
    pub value: f64,
    /// `m_i`, kg.
    pub hand_mass: f64,
    /// `d_i`, N·s/m.
    pub hand_damping: f64,
    /// `k_i`, N/m.
    pub hand_stiffness: f64,
    /// First-contact `e_R`.
    pub e_r: Option<f64>,
    /// First-contact classification.
    pub classification: Option<Classification>,
    /// First-contact duration, s.
    pub duration: Option<f64>,
    /// Number of contacts of the full run.
    pub contacts: usize,
    /// Simulated virtual masses.
    pub virtual_mass: RowVirtualMass,
    /// Predicted virtual masses.
    pub prediction: RowPrediction,
    /// Reasons for `null` values, keyed `virtual_mass.impulse` etc.
    pub undefined: UndefinedMap,
}

/// The `sweep` report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SweepReport {
    /// [`SWEEP_SCHEMA`].
    pub schema: &'static str,
    /// The base scenario.
    pub scenario: crate::report::ScenarioEcho,
    /// What was swept.
    pub sweep: SweepSpec,
    /// Matching boundary (independent of the hand).
    pub boundary: crate::report::BoundaryJson,
    /// One row per value, in order.
    pub rows: Vec<SweepRow>,
    /// With a non-linear contact law: the law, as in `simulate`
    /// (`equivalent_stiffness` at the base hand); absent for the linear law.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub contact_law: Option<crate::report::ContactLawJson>,
}

/// Runs a sweep: every row in parallel (rayon), returned in order.
///
/// The paper's Fig. 5: the three impedance parameters scaled together by `A` (Eq. 8).
/// A heavier, stiffer hand (larger `A`) gives a larger virtual mass, and past the
/// boundary `m_t/e` the target bounces off (`e_R > 0`).
///
/// ```
/// use vmitune::{Scenario, SimulationSettings, SweepParam, SweepSpec, sweep};
/// let spec = SweepSpec { param: SweepParam::All, from: 0.5, to: 8.0, steps: 4, scale: true };
/// let report = sweep(&Scenario::paper_fig5(), &SimulationSettings::default(), &spec)?;
/// let e_r: Vec<f64> = report.rows.iter().map(|r| r.e_r.unwrap()).collect();
/// assert!(e_r.windows(2).all(|w| w[0] < w[1]), "{e_r:?}");
/// assert!(e_r[0] < 0.0 && e_r[3] > 0.0);
/// # Ok::<(), vmitune::Error>(())
/// ```
pub fn sweep(
    base: &Scenario,
    settings: &SimulationSettings,
    spec: &SweepSpec,
) -> Result<SweepReport> {
    sweep_with_progress(base, settings, spec, None)
}

/// [`sweep`], reporting each finished row to `progress` (one stage, `sweeping`); the
/// report does not depend on `progress`.
///
/// Every row is a full run through the engine of `base`'s contact model
/// ([`crate::simulation::simulate`]). Through the exact engine the contacts after the
/// first are found without their extremes, which a row does not report, on a sampling
/// that may end rounding-level chatter differently (its `contacts`, then, may differ from
/// `simulate`'s). The boundary is the contact model's at the base `m_t` and `v0`
/// ([`crate::simulation::boundary_of`]); the rows' `virtual_mass.impulse`
/// and `energy` are the averages of Eqs. 14 and 17 over the simulated first contact, and
/// their `prediction` the half-sine one — through a non-linear law with its equivalent
/// stiffness at the row's reduced mass ([`crate::simulation::linear_stand_in`]). A
/// non-linear law is echoed in the report's `contact_law`, and the scenario with its
/// linear stand-in at the base hand (`equivalent_stiffness`).
pub fn sweep_with_progress(
    base: &Scenario,
    settings: &SimulationSettings,
    spec: &SweepSpec,
    progress: Option<&dyn crate::progress::Progress>,
) -> Result<SweepReport> {
    spec.validate()?;
    base.validate()?;
    let boundary = boundary_of(base)?;
    // The echo: under a non-linear law its linear stand-in at the base hand (refused
    // here, before any row, when the law has none in range).
    let (echo, k_eq) = linear_stand_in(base)?;
    crate::progress::stage(progress, "sweeping", spec.steps as u64);
    // Collected in place, in order (no per-thread lists to concatenate), and the first
    // failing row in that order reported, whatever the thread count: every row is run,
    // also after one has failed.
    let mut rows = Vec::new();
    spec.values()
        .par_iter()
        .map(|&value| {
            let scenario = base.with_hand(spec.hand(&base.hand, value));
            // A row reports its run's contacts and the first's numbers alone.
            let sim = simulate_counting_later_contacts(&scenario, settings);
            crate::progress::advance(progress, 1);
            let sim = sim?;
            let vm = sim.first_contact_virtual_mass(boundary.restitution);
            let avg = sim.first_contact_averages();
            let p = predict(&linear_stand_in(&scenario)?.0);
            Ok(SweepRow::new(value, scenario.hand, &sim, &vm, &avg, &p))
        })
        .collect_into_vec(&mut rows);
    let rows = rows.into_iter().collect::<Result<Vec<_>>>()?;
    let contact_law = match base.nonlinear_law() {
        Some(law) => Some(crate::report::ContactLawJson {
            name: law.name(),
            law: *law,
            resolved: law.resolve(base.target.approach_speed)?,
            equivalent_stiffness: k_eq,
        }),
        None => None,
    };
    Ok(SweepReport::new(&echo, spec, &boundary, rows, contact_law))
}

impl SweepReport {
    /// The report of the sweep `spec` of `base`, whatever the contact law.
    fn new(
        base: &Scenario,
        spec: &SweepSpec,
        boundary: &crate::restitution::Boundary,
        rows: Vec<SweepRow>,
        contact_law: Option<crate::report::ContactLawJson>,
    ) -> Self {
        SweepReport {
            schema: SWEEP_SCHEMA,
            scenario: base.into(),
            sweep: *spec,
            boundary: boundary.into(),
            rows,
            contact_law,
        }
    }

    /// The report as pretty JSON (two-space indents, no final newline): the bytes of
    /// `serde_json::to_string_pretty(self)`, written without its per-value dispatch and
    /// with the rows formatted in parallel (rayon), a few hundred nanoseconds a row
    /// where serde's pretty printer took about two microseconds. The numbers are
    /// serde_json's own (its formatter's `write_f64` and `write_u64`); the head fields and
    /// a row's non-empty `undefined` map go through serde_json itself.
    pub fn to_json(&self) -> Result<String> {
        let mut out = String::with_capacity(self.rows.len() * ROW_BYTES + 4096);
        self.write_json(|part| {
            out.push_str(part);
            Ok::<(), std::convert::Infallible>(())
        })?
        .unwrap_or_else(|never| match never {});
        Ok(out)
    }

    /// [`SweepReport::to_json`] handed to `write` in parts whose concatenation it is —
    /// the head, the rows a chunk at a time, the tail — for a writer that sends them on
    /// as they come (`vmitune sweep --json`): the rows of a batch of chunks are formatted
    /// in parallel (rayon) into buffers that the next batch reuses, so that a report of
    /// many rows is never held whole. The outer `Err` is a formatting failure; the inner
    /// one, the first failure of `write`, after which nothing more is written. Either may
    /// come after parts were written (a report whose rows cannot be formatted is not
    /// known to be one before its batch): a writer to a file should write to a temporary
    /// one.
    ///
    /// ```
    /// use vmitune::{Scenario, SimulationSettings, SweepParam, SweepSpec, sweep};
    /// let spec = SweepSpec { param: SweepParam::All, from: 0.5, to: 8.0, steps: 4, scale: true };
    /// let report = sweep(&Scenario::paper_fig5(), &SimulationSettings::default(), &spec)?;
    /// let mut out = Vec::new();
    /// let written = report.write_json(|part| {
    ///     out.extend_from_slice(part.as_bytes());
    ///     Ok::<(), std::io::Error>(())
    /// })?;
    /// assert!(written.is_ok());
    /// assert_eq!(out, report.to_json()?.into_bytes());
    /// # Ok::<(), vmitune::Error>(())
    /// ```
    pub fn write_json<E>(
        &self,
        mut write: impl FnMut(&str) -> std::result::Result<(), E>,
    ) -> Result<std::result::Result<(), E>> {
        let mut head = String::from("{\n");
        json_field(&mut head, "schema", &self.schema)?;
        json_field(&mut head, "scenario", &self.scenario)?;
        json_field(&mut head, "sweep", &self.sweep)?;
        json_field(&mut head, "boundary", &self.boundary)?;
        head.push_str("  \"rows\": ");
        let mut tail = String::new();
        if self.rows.is_empty() {
            head.push_str("[]");
        } else {
            head.push('[');
            tail.push_str("\n  ]");
        }
        if let Some(law) = &self.contact_law {
            tail.push_str(",\n");
            json_value(&mut tail, "contact_law", law)?;
        }
        tail.push_str("\n}");
        if let Err(e) = write(&head) {
            return Ok(Err(e));
        }
        let batch = ROWS_PER_CHUNK * CHUNKS_PER_THREAD * rayon::current_num_threads();
        let mut buffers: Vec<String> = Vec::new();
        for (b, rows) in self.rows.chunks(batch).enumerate() {
            let chunks = rows.len().div_ceil(ROWS_PER_CHUNK);
            buffers.resize_with(buffers.len().max(chunks), String::new);
            rows.par_chunks(ROWS_PER_CHUNK)
                .zip(buffers.par_iter_mut())
                .enumerate()
                .try_for_each(|(i, (rows, s))| {
                    s.clear();
                    s.reserve(rows.len() * ROW_BYTES);
                    for (j, r) in rows.iter().enumerate() {
                        // Every row opens with ",\n"; the first one with "\n" alone.
                        s.push_str(if b == 0 && i == 0 && j == 0 {
                            "\n"
                        } else {
                            ",\n"
                        });
                        r.write_json(s)?;
                    }
                    Ok::<(), Error>(())
                })?;
            for s in &buffers[..chunks] {
                if let Err(e) = write(s) {
                    return Ok(Err(e));
                }
            }
        }
        Ok(write(&tail))
    }

    /// CSV with a header; undefined values are empty cells.
    pub fn to_csv(&self) -> String {
        use std::fmt::Write;
        // Writing to a String cannot fail: the results of `write!` are ignored.
        let c = |out: &mut String, v: Option<f64>| {
            if let Some(x) = v {
                let _ = write!(out, "{x:e}");
            }
        };
        let mut out = String::with_capacity(64 * (self.rows.len() + 2) * 4);
        out.push_str(
            "value,hand_mass,hand_damping,hand_stiffness,e_r,contacts,vm_simulated,vm_impulse,vm_energy,pred_impulse,pred_energy\n",
        );
        for r in &self.rows {
            let _ = write!(
                out,
                "{:e},{:e},{:e},{:e},",
                r.value, r.hand_mass, r.hand_damping, r.hand_stiffness
            );
            c(&mut out, r.e_r);
            let _ = write!(out, ",{},", r.contacts);
            for (i, v) in [
                r.virtual_mass.simulated,
                r.virtual_mass.impulse,
                r.virtual_mass.energy,
                r.prediction.impulse,
                r.prediction.energy,
            ]
            .into_iter()
            .enumerate()
            {
                if i > 0 {
                    out.push(',');
                }
                c(&mut out, v);
            }
            out.push('\n');
        }
        out
    }

    /// An aligned table for people.
    pub fn to_text(&self) -> String {
        let c = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.5}"));
        let mut out = format!(
            "{:>12} {:>10} {:>10} {:>10} {:>9} {:>4} {:>10} {:>10} {:>10} {:>10} {:>10}\n",
            "value",
            "m_i",
            "d_i",
            "k_i",
            "e_R",
            "n",
            "mv_sim",
            "mv_imp",
            "mv_en",
            "pred_imp",
            "pred_en"
        );
        for r in &self.rows {
            out.push_str(&format!(
                "{:>12.6} {:>10.4} {:>10.4} {:>10.4} {:>9} {:>4} {:>10} {:>10} {:>10} {:>10} {:>10}\n",
                r.value,
                r.hand_mass,
                r.hand_damping,
                r.hand_stiffness,
                c(r.e_r),
                r.contacts,
                c(r.virtual_mass.simulated),
                c(r.virtual_mass.impulse),
                c(r.virtual_mass.energy),
                c(r.prediction.impulse),
                c(r.prediction.energy)
            ));
        }
        out.push_str(&format!(
            "boundary: e = {:.6}, m_t/e = {} kg\n",
            self.boundary.restitution,
            self.boundary
                .virtual_mass_limit
                .map_or("unbounded".into(), |m| format!("{m:.6}"))
        ));
        out
    }
}

/// Rows a parallel work item of [`SweepReport::write_json`] formats.
const ROWS_PER_CHUNK: usize = 512;
/// Chunks of rows a batch of [`SweepReport::write_json`] gives each thread.
const CHUNKS_PER_THREAD: usize = 2;
/// About the length of one row's JSON, bytes (a capacity hint).
const ROW_BYTES: usize = 600;

fn json_error(e: serde_json::Error) -> Error {
    Error::Numerical {
        what: "JSON output",
        message: e.to_string(),
    }
}

/// `"key": value` at the first level of a pretty-printed object, with a comma and a
/// newline after it.
fn json_field<T: Serialize>(out: &mut String, key: &str, v: &T) -> Result<()> {
    json_value(out, key, v)?;
    out.push_str(",\n");
    Ok(())
}

/// `"key": value` at the first level of a pretty-printed object: serde_json's pretty
/// form of `v` alone, its lines indented one level further (a JSON string never holds a
/// raw newline, so every newline is a line break of the layout).
fn json_value<T: Serialize>(out: &mut String, key: &str, v: &T) -> Result<()> {
    out.push_str("  \"");
    out.push_str(key);
    out.push_str("\": ");
    indented(
        out,
        &serde_json::to_string_pretty(v).map_err(json_error)?,
        "\n  ",
    );
    Ok(())
}

/// `text` into `out` with every newline followed by `indent`'s spaces (`indent` is
/// `"\n"` and the spaces).
fn indented(out: &mut String, text: &str, indent: &str) {
    let mut lines = text.split('\n');
    if let Some(first) = lines.next() {
        out.push_str(first);
    }
    for line in lines {
        out.push_str(indent);
        out.push_str(line);
    }
}

/// A JSON number as serde_json writes it (`null` when not finite).
fn json_f64(out: &mut String, v: f64) {
    use serde_json::ser::Formatter;
    if !v.is_finite() {
        out.push_str("null");
        return;
    }
    let mut buf = [0u8; 40];
    let mut w = &mut buf[..];
    // Cannot fail: the shortest representation of an f64 takes at most 24 bytes.
    let ok = serde_json::ser::CompactFormatter
        .write_f64(&mut w, v)
        .is_ok();
    let n = 40 - w.len();
    match std::str::from_utf8(&buf[..n]) {
        Ok(s) if ok => out.push_str(s),
        _ => out.push_str(&serde_json::Value::from(v).to_string()),
    }
}

/// An optional JSON number: `null` for `None`.
fn json_opt(out: &mut String, v: Option<f64>) {
    match v {
        Some(x) => json_f64(out, x),
        None => out.push_str("null"),
    }
}

impl SweepRow {
    /// The row as [`SweepReport::to_json`] writes it (the bytes serde_json's pretty
    /// printer writes for it inside the report's `rows`), after a newline.
    fn write_json(&self, out: &mut String) -> Result<()> {
        // Each value after the layout and key that lead to it, one literal each.
        let vm = &self.virtual_mass;
        let p = &self.prediction;
        out.push_str("    {\n      \"value\": ");
        json_f64(out, self.value);
        out.push_str(",\n      \"hand_mass\": ");
        json_f64(out, self.hand_mass);
        out.push_str(",\n      \"hand_damping\": ");
        json_f64(out, self.hand_damping);
        out.push_str(",\n      \"hand_stiffness\": ");
        json_f64(out, self.hand_stiffness);
        out.push_str(",\n      \"e_r\": ");
        json_opt(out, self.e_r);
        out.push_str(match self.classification {
            Some(Classification::Bounce) => ",\n      \"classification\": \"bounce\"",
            Some(Classification::Matched) => ",\n      \"classification\": \"matched\"",
            Some(Classification::Push) => ",\n      \"classification\": \"push\"",
            None => ",\n      \"classification\": null",
        });
        out.push_str(",\n      \"duration\": ");
        json_opt(out, self.duration);
        out.push_str(",\n      \"contacts\": ");
        {
            use std::fmt::Write;
            // Writing to a String cannot fail.
            let _ = write!(out, "{}", self.contacts);
        }
        out.push_str(",\n      \"virtual_mass\": {\n        \"simulated\": ");
        json_opt(out, vm.simulated);
        out.push_str(",\n        \"impulse\": ");
        json_opt(out, vm.impulse);
        out.push_str(",\n        \"energy\": ");
        json_opt(out, vm.energy);
        out.push_str("\n      },\n      \"prediction\": {\n        \"impulse\": ");
        json_opt(out, p.impulse);
        out.push_str(",\n        \"energy\": ");
        json_opt(out, p.energy);
        out.push_str("\n      },\n      \"undefined\": ");
        if self.undefined.is_empty() {
            out.push_str("{}");
        } else {
            let map = serde_json::to_string_pretty(&self.undefined).map_err(json_error)?;
            indented(out, &map, "\n      ");
        }
        out.push_str("\n    }");
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact_law::ContactLaw;
    use crate::virtual_mass::Undefined;

    /// `write_json` hands the report over in its parts, and after a failed write hands
    /// over nothing more.
    #[test]
    fn the_json_writer_stops_at_the_first_failed_write() {
        let spec = SweepSpec {
            param: SweepParam::All,
            from: 0.5,
            to: 8.0,
            steps: 600,
            scale: true,
        };
        let report = sweep(
            &Scenario::paper_fig5(),
            &SimulationSettings::default(),
            &spec,
        )
        .unwrap();
        // Head, two chunks of rows, tail.
        let mut parts = Vec::new();
        let all = report.write_json(|p| {
            parts.push(p.len());
            Ok::<(), ()>(())
        });
        assert_eq!(all.unwrap(), Ok(()));
        assert_eq!(parts.len(), 4, "{parts:?}");
        let mut calls = 0;
        let failed = report.write_json(|_| {
            calls += 1;
            if calls == 2 { Err("closed") } else { Ok(()) }
        });
        assert_eq!(failed.unwrap(), Err("closed"));
        assert_eq!(calls, 2);
    }

    /// `to_json` writes serde_json's pretty bytes: a linear sweep, one through a
    /// non-linear law (`contact_law` echoed), and rows with every kind of `null` and
    /// reasons in `undefined`.
    #[test]
    fn the_json_writer_writes_serde_jsons_bytes() {
        let settings = SimulationSettings::default();
        let spec = SweepSpec {
            param: SweepParam::All,
            from: 0.5,
            to: 8.0,
            steps: 1100,
            scale: true,
        };
        let mut linear = sweep(&Scenario::paper_fig5(), &settings, &spec).unwrap();
        let serde = |r: &SweepReport| serde_json::to_string_pretty(r).unwrap();
        assert_eq!(linear.to_json().unwrap(), serde(&linear));
        // On one thread the rows come in two batches of chunks (1024 rows, then 76).
        let one_thread = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        assert_eq!(
            one_thread.install(|| linear.to_json().unwrap()),
            serde(&linear)
        );
        // Rows with nulls, undefined reasons, and numbers of every size.
        for (i, row) in linear.rows.iter_mut().enumerate().step_by(7) {
            row.e_r = None;
            row.duration = None;
            row.classification = None;
            let reasons = [Undefined::HandReverses, Undefined::NotConverged];
            row.virtual_mass.impulse = None;
            row.undefined
                .insert("virtual_mass.impulse", reasons[i % 2].reason());
            if i % 3 == 0 {
                row.prediction.energy = None;
                row.undefined
                    .insert("prediction.energy", Undefined::BeyondRigid.reason());
            }
            row.value = [1e-300, -2.5e21, 0.1, f64::NAN][i % 4];
            row.contacts = i * 1000;
        }
        assert_eq!(linear.to_json().unwrap(), serde(&linear));
        let one = SweepSpec { steps: 1, ..spec };
        let single = sweep(&Scenario::paper_fig5(), &settings, &one).unwrap();
        assert_eq!(single.to_json().unwrap(), serde(&single));
        let mut empty = single.clone();
        empty.rows.clear();
        assert_eq!(empty.to_json().unwrap(), serde(&empty));
        let law = ContactLaw::HuntCrossley {
            stiffness: 2e7,
            exponent: 1.5,
            restitution: 0.8,
            reference_speed: None,
        };
        let mut s = Scenario::paper_fig5();
        s.target.mass = 145.0;
        s.target.approach_speed = 0.05;
        let nl_spec = SweepSpec {
            param: SweepParam::Mi,
            from: 100.0,
            to: 160.0,
            steps: 3,
            scale: false,
        };
        let nl = sweep(&s.with_law(law), &settings, &nl_spec).unwrap();
        assert!(nl.contact_law.is_some());
        assert_eq!(nl.to_json().unwrap(), serde(&nl));
    }
}
