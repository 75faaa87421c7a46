//! An fmusim-like simulation run of an FMI 2.0 Co-Simulation FMU, for the CLI's `run`
//! subcommand.
//!
//! The sequence is the standard's: instantiate; start values of non-inputs (`--set`);
//! `fmi2SetupExperiment` (tolerance from `DefaultExperiment`); enter initialization mode; start
//! values of inputs and the input table at the start time; exit initialization mode; record the
//! outputs; then per communication step: inputs at the step's start time (zero-order hold: the
//! last row whose time is not after it), `fmi2DoStep`, record. A final step shorter than the
//! step size is made only if the FMU declares `canHandleVariableCommunicationStepSize`; otherwise
//! the run ends at the last full step. `fmi2Discard` from `fmi2DoStep` ends the run early at
//! `fmi2LastSuccessfulTime` (as fmusim does).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use fmi2_sys::{fmi2StatusKind, fmi2ValueReference};

use super::error::{Error, LoadError};
use super::fmu::Fmu;
use super::instance::{Instance, StepOutcome};
use super::logger::LogMessage;
use fmi2_schema::{Causality, ModelDescription, ScalarVariable, Value, VariableType};

/// What to run and how.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunOptions {
    pub fmu: PathBuf,
    /// Default: `DefaultExperiment.startTime`, else 0.
    pub start_time: Option<f64>,
    /// Default: `DefaultExperiment.stopTime`, else 1.
    pub stop_time: Option<f64>,
    /// Default: `DefaultExperiment.stepSize`, else (stop - start) / 500.
    pub step_size: Option<f64>,
    /// `(name, value)`, the value parsed as the variable's type (`--set name=value`).
    pub start_values: Vec<(String, String)>,
    /// CSV: a first column `time`, then one column per input variable.
    pub input_csv: Option<PathBuf>,
    /// Where to write `time` + every output, one row per communication point.
    pub output_csv: Option<PathBuf>,
    /// `loggingOn` of `fmi2Instantiate`; the messages end up in [`RunReport::log`].
    pub logging_on: bool,
}

impl RunOptions {
    pub fn new(fmu: impl Into<PathBuf>) -> RunOptions {
        RunOptions {
            fmu: fmu.into(),
            ..RunOptions::default()
        }
    }
}

/// The result of a run: the recorded outputs at every communication point.
#[derive(Clone, Debug, PartialEq)]
pub struct RunReport {
    pub model_name: String,
    pub start_time: f64,
    pub stop_time: f64,
    pub step_size: f64,
    /// Completed `fmi2DoStep` calls.
    pub steps: usize,
    /// `Some(time)` if the FMU discarded a step and the run ended at that time.
    pub terminated_early: Option<f64>,
    /// The output variables' names, in model-description order (the CSV's columns after time).
    pub outputs: Vec<String>,
    pub time: Vec<f64>,
    /// One row per entry of `time`, one value per output.
    pub rows: Vec<Vec<Value>>,
    /// What the FMU logged.
    pub log: Vec<LogMessage>,
}

impl RunReport {
    /// The recorded values of one output.
    pub fn series(&self, name: &str) -> Option<Vec<&Value>> {
        let i = self.outputs.iter().position(|n| n == name)?;
        Some(self.rows.iter().map(|r| &r[i]).collect())
    }

    /// The recorded values of a numeric output as f64.
    pub fn real_series(&self, name: &str) -> Option<Vec<f64>> {
        self.series(name)?.into_iter().map(Value::as_f64).collect()
    }
}

/// Why a run failed.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error(transparent)]
    Load(#[from] LoadError),
    #[error(transparent)]
    Fmu(#[from] Error),
    #[error("the FMU has no variable named \"{0}\"")]
    UnknownVariable(String),
    #[error("\"{value}\" is not a valid {expected} value for variable \"{name}\"")]
    InvalidValue {
        name: String,
        value: String,
        expected: VariableType,
    },
    #[error(
        "input file column \"{column}\" is not an input of the FMU (its causality is {causality:?})"
    )]
    NotAnInput {
        column: String,
        causality: Causality,
    },
    #[error("{path}, line {line}: {message}")]
    Csv {
        path: PathBuf,
        line: usize,
        message: String,
    },
    #[error("cannot access {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("invalid experiment: {0}")]
    InvalidExperiment(String),
    #[error("fmi2DoStep returned fmi2Pending: asynchronous FMUs are not supported")]
    Pending,
}

/// Runs the FMU as described by `opts`; writes `opts.output_csv` if given.
pub fn run_fmu(opts: &RunOptions) -> Result<RunReport, RunError> {
    let fmu = Fmu::open(&opts.fmu)?;
    let md = fmu.model_description();
    let de = md.default_experiment.unwrap_or_default();
    let start = opts.start_time.or(de.start_time).unwrap_or(0.0);
    let stop = opts.stop_time.or(de.stop_time).unwrap_or(1.0);
    let step = opts
        .step_size
        .or(de.step_size)
        .unwrap_or((stop - start) / 500.0);
    if !(start.is_finite() && stop.is_finite() && stop > start) {
        return Err(RunError::InvalidExperiment(format!(
            "stop time {stop} must be finite and after start time {start}"
        )));
    }
    if !(step.is_finite() && step > 0.0) {
        return Err(RunError::InvalidExperiment(format!(
            "step size {step} must be positive"
        )));
    }
    let can_vary_step = md
        .co_simulation
        .as_ref()
        .is_some_and(|c| c.can_handle_variable_communication_step_size);

    // Parse everything before instantiating, so bad options fail fast and clearly.
    let mut start_values = Vec::with_capacity(opts.start_values.len());
    for (name, text) in &opts.start_values {
        let var = md
            .variable(name)
            .ok_or_else(|| RunError::UnknownVariable(name.clone()))?;
        start_values.push((var, parse_for(var, text, md)?));
    }
    let inputs = match &opts.input_csv {
        Some(path) => Some(InputTable::read(path, md)?),
        None => None,
    };
    let outputs: Vec<&ScalarVariable> = md.variables_with_causality(Causality::Output).collect();
    let recorder = Recorder::new(&outputs);

    let mut inst = fmu.instantiate(&md.model_name, opts.logging_on)?;
    for (var, value) in start_values
        .iter()
        .filter(|(v, _)| v.causality != Causality::Input)
    {
        inst.set_value(&var.name, value)?;
    }
    inst.setup_experiment(de.tolerance, start, Some(stop))?;
    inst.enter_initialization_mode()?;
    for (var, value) in start_values
        .iter()
        .filter(|(v, _)| v.causality == Causality::Input)
    {
        inst.set_value(&var.name, value)?;
    }
    let eps = step * 1e-9;
    let mut cursor = 0;
    if let Some(table) = &inputs {
        table.apply(&mut inst, start, eps, &mut cursor)?;
    }
    inst.exit_initialization_mode()?;

    let mut report = RunReport {
        model_name: md.model_name.clone(),
        start_time: start,
        stop_time: stop,
        step_size: step,
        steps: 0,
        terminated_early: None,
        outputs: outputs.iter().map(|v| v.name.clone()).collect(),
        time: Vec::new(),
        rows: Vec::new(),
        log: Vec::new(),
    };
    report.time.push(start);
    report.rows.push(recorder.record(&mut inst)?);

    let mut t = start;
    let mut k: u64 = 0;
    while t < stop - eps {
        let mut next = (start + (k + 1) as f64 * step).min(stop);
        if (stop - next).abs() < eps {
            next = stop;
        }
        let dt = next - t;
        if dt < step * (1.0 - 1e-9) && !can_vary_step {
            break;
        }
        if let Some(table) = &inputs {
            table.apply(&mut inst, t, eps, &mut cursor)?;
        }
        match inst.do_step(t, dt, true)? {
            StepOutcome::Completed => {
                t = next;
                k += 1;
                report.steps += 1;
                report.time.push(t);
                report.rows.push(recorder.record(&mut inst)?);
            }
            StepOutcome::Discarded => {
                let last = inst
                    .get_real_status(fmi2StatusKind::fmi2LastSuccessfulTime)
                    .unwrap_or(t);
                report.terminated_early = Some(last);
                if last > t {
                    report.time.push(last);
                    report.rows.push(recorder.record(&mut inst)?);
                }
                break;
            }
            StepOutcome::Pending => return Err(RunError::Pending),
        }
    }
    // After a discarded step the FMU may refuse fmi2Terminate; the run has its result anyway.
    match inst.terminate() {
        Err(e) if report.terminated_early.is_none() => return Err(e.into()),
        _ => {}
    }
    report.log = inst.take_log();
    drop(inst);

    if let Some(path) = &opts.output_csv {
        write_csv(path, &report)?;
    }
    Ok(report)
}

fn parse_for(var: &ScalarVariable, text: &str, md: &ModelDescription) -> Result<Value, RunError> {
    var.parse_value(text, md)
        .ok_or_else(|| RunError::InvalidValue {
            name: var.name.clone(),
            value: text.to_owned(),
            expected: var.variable_type(),
        })
}

/// Reads the outputs in one get call per type.
struct Recorder {
    /// Per access type: (value references, positions in the row).
    groups: Vec<(VariableType, Vec<fmi2ValueReference>, Vec<usize>)>,
    width: usize,
}

impl Recorder {
    fn new(vars: &[&ScalarVariable]) -> Recorder {
        let mut groups: Vec<(VariableType, Vec<fmi2ValueReference>, Vec<usize>)> = Vec::new();
        for (i, v) in vars.iter().enumerate() {
            let ty = v.variable_type().access_type();
            match groups.iter_mut().find(|g| g.0 == ty) {
                Some(g) => {
                    g.1.push(v.value_reference);
                    g.2.push(i);
                }
                None => groups.push((ty, vec![v.value_reference], vec![i])),
            }
        }
        Recorder {
            groups,
            width: vars.len(),
        }
    }

    fn record(&self, inst: &mut Instance) -> Result<Vec<Value>, Error> {
        let mut row = vec![Value::Real(0.0); self.width];
        for (ty, vrs, pos) in &self.groups {
            let values: Vec<Value> = match ty {
                VariableType::Real => inst.get_real(vrs)?.into_iter().map(Value::Real).collect(),
                VariableType::Boolean => inst
                    .get_boolean(vrs)?
                    .into_iter()
                    .map(Value::Boolean)
                    .collect(),
                VariableType::String => inst
                    .get_string(vrs)?
                    .into_iter()
                    .map(Value::String)
                    .collect(),
                _ => inst
                    .get_integer(vrs)?
                    .into_iter()
                    .map(Value::Integer)
                    .collect(),
            };
            for (p, v) in pos.iter().zip(values) {
                row[*p] = v;
            }
        }
        Ok(row)
    }
}

/// The input table: rows of (time, one value per input column).
struct InputTable {
    columns: Vec<String>,
    rows: Vec<(f64, Vec<Value>)>,
}

impl InputTable {
    fn read(path: &Path, md: &ModelDescription) -> Result<InputTable, RunError> {
        let text = std::fs::read_to_string(path).map_err(|source| RunError::Io {
            path: path.to_owned(),
            source,
        })?;
        let csv_err = |line: usize, message: String| RunError::Csv {
            path: path.to_owned(),
            line,
            message,
        };
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim_end_matches('\r')))
            .filter(|(_, l)| !l.trim().is_empty());
        let (header_line, header) = lines
            .next()
            .ok_or_else(|| csv_err(1, "the file is empty".into()))?;
        let header = split_csv(header).map_err(|m| csv_err(header_line, m))?;
        if header.first().map(String::as_str) != Some("time") {
            return Err(csv_err(
                header_line,
                "the first column must be \"time\"".into(),
            ));
        }
        let mut vars = Vec::new();
        for name in &header[1..] {
            let var = md
                .variable(name)
                .ok_or_else(|| RunError::UnknownVariable(name.clone()))?;
            if var.causality != Causality::Input {
                return Err(RunError::NotAnInput {
                    column: name.clone(),
                    causality: var.causality,
                });
            }
            if vars.iter().any(|v: &&ScalarVariable| v.name == var.name) {
                return Err(csv_err(
                    header_line,
                    format!("column \"{name}\" appears twice"),
                ));
            }
            vars.push(var);
        }
        let mut rows: Vec<(f64, Vec<Value>)> = Vec::new();
        for (line, l) in lines {
            let fields = split_csv(l).map_err(|m| csv_err(line, m))?;
            if fields.len() != header.len() {
                return Err(csv_err(
                    line,
                    format!("{} fields, the header has {}", fields.len(), header.len()),
                ));
            }
            let time: f64 = fields[0]
                .trim()
                .parse()
                .map_err(|_| csv_err(line, format!("time \"{}\" is not a number", fields[0])))?;
            if rows.last().is_some_and(|(t, _)| time < *t) || !time.is_finite() {
                return Err(csv_err(
                    line,
                    format!("time {time} is before the previous row's"),
                ));
            }
            let mut values = Vec::with_capacity(vars.len());
            for (var, text) in vars.iter().zip(&fields[1..]) {
                let value = var.parse_value(text, md).ok_or_else(|| {
                    csv_err(
                        line,
                        format!(
                            "\"{text}\" is not a valid {} value for \"{}\"",
                            var.variable_type(),
                            var.name
                        ),
                    )
                })?;
                values.push(value);
            }
            rows.push((time, values));
        }
        Ok(InputTable {
            columns: header[1..].to_vec(),
            rows,
        })
    }

    /// Sets the inputs of the last row whose time is `<= t + eps` (zero-order hold); before
    /// the first row the inputs keep their start values. `cursor` remembers the row.
    fn apply(
        &self,
        inst: &mut Instance,
        t: f64,
        eps: f64,
        cursor: &mut usize,
    ) -> Result<(), Error> {
        let count = self.rows.partition_point(|(rt, _)| *rt <= t + eps);
        if count == 0 {
            return Ok(());
        }
        *cursor = count - 1;
        let (_, values) = &self.rows[*cursor];
        for (name, value) in self.columns.iter().zip(values) {
            inst.set_value(name, value)?;
        }
        Ok(())
    }
}

/// Splits one CSV line: comma-separated, fields optionally in double quotes with `""` for a
/// quote; unquoted fields are trimmed. (No newlines inside quoted fields.)
fn split_csv(line: &str) -> Result<Vec<String>, String> {
    let mut fields = Vec::new();
    let mut chars = line.chars().peekable();
    loop {
        while chars.peek().is_some_and(|c| *c == ' ' || *c == '\t') {
            chars.next();
        }
        let mut field = String::new();
        if chars.peek() == Some(&'"') {
            chars.next();
            loop {
                match chars.next() {
                    None => return Err("unterminated quoted field".into()),
                    Some('"') if chars.peek() == Some(&'"') => {
                        chars.next();
                        field.push('"');
                    }
                    Some('"') => break,
                    Some(c) => field.push(c),
                }
            }
            while chars.peek().is_some_and(|c| *c == ' ' || *c == '\t') {
                chars.next();
            }
            match chars.next() {
                None => {
                    fields.push(field);
                    return Ok(fields);
                }
                Some(',') => fields.push(field),
                Some(c) => return Err(format!("unexpected '{c}' after a quoted field")),
            }
        } else {
            loop {
                match chars.next() {
                    None => {
                        fields.push(field.trim().to_owned());
                        return Ok(fields);
                    }
                    Some(',') => break,
                    Some(c) => field.push(c),
                }
            }
            fields.push(field.trim().to_owned());
        }
    }
}

fn csv_quote(s: &str) -> String {
    format!("\"{}\"", s.replace('"', "\"\""))
}

fn csv_name(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) || s.trim() != s {
        csv_quote(s)
    } else {
        s.to_owned()
    }
}

/// Writes `time` + outputs: Reals in shortest round-trip form, Booleans as 1/0, Strings quoted.
impl RunReport {
    /// `time` and every output as CSV, one row per communication point; Reals in the shortest
    /// form that reads back bit-exactly, Booleans as 0/1.
    pub fn to_csv(&self) -> String {
        let mut out = String::from("time");
        for name in &self.outputs {
            out.push(',');
            out.push_str(&csv_name(name));
        }
        out.push('\n');
        for (t, row) in self.time.iter().zip(&self.rows) {
            let _ = write!(out, "{t:?}");
            for v in row {
                out.push(',');
                match v {
                    Value::Real(x) => {
                        let _ = write!(out, "{x:?}");
                    }
                    Value::Integer(i) => {
                        let _ = write!(out, "{i}");
                    }
                    Value::Boolean(b) => out.push(if *b { '1' } else { '0' }),
                    Value::String(s) => out.push_str(&csv_quote(s)),
                }
            }
            out.push('\n');
        }
        out
    }
}

fn write_csv(path: &Path, report: &RunReport) -> Result<(), RunError> {
    std::fs::write(path, report.to_csv()).map_err(|source| RunError::Io {
        path: path.to_owned(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splits_csv() {
        assert_eq!(
            split_csv("time, u ,\"a,\"\"b\"\"\"").unwrap(),
            ["time", "u", "a,\"b\""]
        );
        assert_eq!(split_csv("1,,2").unwrap(), ["1", "", "2"]);
        assert!(split_csv("\"open").is_err());
    }
}
