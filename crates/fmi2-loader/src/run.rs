//! An fmusim-like simulation run of an FMI 2.0 or FMI 3.0 Co-Simulation FMU, for the CLI's
//! `run-fmu` subcommand; FMI 3.0 folds `fmi2SetupExperiment` into
//! `fmi3EnterInitializationMode`, the rest of the sequence is the same.
//!
//! The sequence is the standard's: instantiate; start values of non-inputs (`--set`);
//! `fmi2SetupExperiment` (tolerance from `DefaultExperiment`); enter initialization mode; start
//! values of inputs and the input table at the start time; exit initialization mode; record the
//! variables ([`Record`]: the outputs unless asked otherwise); then per communication step: inputs at the step's start time (zero-order hold: the
//! last row whose time is not after it), `fmi2DoStep`, record. A final step shorter than the
//! step size is made only if the FMU declares `canHandleVariableCommunicationStepSize`; otherwise
//! the run ends at the last full step. `fmi2Discard` from `fmi2DoStep` ends the run early at
//! `fmi2LastSuccessfulTime` (as fmusim does).

use std::path::{Path, PathBuf};

use fmi2_sys::{fmi2StatusKind, fmi2ValueReference};

use super::assignment::{Assignment, SetError};
use super::error::{Error, LoadError};
use super::fmi3::{Fmu3, Instance3};
use super::fmu::{Fmu, extract, read_model_description};
use super::instance::{Instance, StepOutcome};
use super::logger::LogMessage;
use fmi2_schema::{
    Causality, ModelDescription, ModelDescriptionError, ScalarVariable, Value, VariableType,
};
use timeseries_csv::{Cell, TIME_COLUMNS, Table, TableError, TableWriter, WRITTEN_TIME_COLUMN};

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
    /// Start values (`--set NAME=VALUE`), each parsed as its variable's type.
    pub start_values: Vec<Assignment>,
    /// CSV: a time column (`time` or `time_s`) and one column per input variable.
    pub input_csv: Option<PathBuf>,
    /// Where to write `time` + the recorded variables, one row per communication point.
    pub output_csv: Option<PathBuf>,
    /// Which variables to record (default: the outputs).
    pub record: Record,
    /// `loggingOn` of `fmi2Instantiate`; the messages end up in [`RunReport::log`].
    pub logging_on: bool,
}

/// Which variables a run records at every communication point.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum Record {
    /// Every variable of causality output, in model-description order (as fmusim does).
    #[default]
    Outputs,
    /// Every variable but the independent one (time is the first column anyway), in
    /// model-description order: parameters, inputs, locals and outputs alike.
    All,
    /// These variables, in this order.
    Names(Vec<String>),
}

impl Record {
    /// `all`, or a comma-separated list of names (as `--record` takes it).
    pub fn parse(text: &str) -> Record {
        if text.trim() == "all" {
            Record::All
        } else {
            Record::Names(text.split(',').map(|n| n.trim().to_owned()).collect())
        }
    }

    fn variables<'a>(&self, md: &'a ModelDescription) -> Result<Vec<&'a ScalarVariable>, RunError> {
        Ok(match self {
            Record::Outputs => md.variables_with_causality(Causality::Output).collect(),
            Record::All => md
                .model_variables
                .iter()
                .filter(|v| v.causality != Causality::Independent)
                .collect(),
            Record::Names(names) => names
                .iter()
                .map(|n| {
                    md.variable(n).ok_or_else(|| RunError::UnknownRecord {
                        name: n.clone(),
                        suggestions: crate::assignment::suggest(md, n),
                    })
                })
                .collect::<Result<_, _>>()?,
        })
    }
}

impl RunOptions {
    pub fn new(fmu: impl Into<PathBuf>) -> RunOptions {
        RunOptions {
            fmu: fmu.into(),
            ..RunOptions::default()
        }
    }
}

/// The result of a run: the recorded variables at every communication point.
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
    /// The recorded variables' names ([`RunOptions::record`]; the CSV's columns after time).
    pub recorded: Vec<String>,
    pub time: Vec<f64>,
    /// One row per entry of `time`, one value per output.
    pub rows: Vec<Vec<Value>>,
    /// What the FMU logged.
    pub log: Vec<LogMessage>,
}

impl RunReport {
    /// The recorded values of one output.
    pub fn series(&self, name: &str) -> Option<Vec<&Value>> {
        let i = self.recorded.iter().position(|n| n == name)?;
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
    /// A start value the FMU cannot take.
    #[error(transparent)]
    Set(#[from] SetError),
    /// `--record` of a variable the FMU does not have.
    #[error("--record {name}: the FMU has no variable named \"{name}\"{suggestions}")]
    UnknownRecord {
        name: String,
        suggestions: timeseries_csv::Suggestions,
    },
    #[error(
        "{file}: column \"{column}\" is not an input of the FMU (its causality is {causality:?})"
    )]
    NotAnInput {
        file: String,
        column: String,
        causality: Causality,
    },
    /// The input table could not be read, or its header names no input.
    #[error(transparent)]
    Table(#[from] TableError),
    /// A row of the input table with a value the FMU's variable cannot take.
    #[error("{file}:{line}: {message}")]
    InputRow {
        file: String,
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

/// The most communication steps a run makes: its report holds every communication point (ten
/// million rows of the default outputs are about 2 GB).
pub const MAX_STEPS: u64 = 10_000_000;

/// What a run needs of an instance, so that one run loop serves the FMI 2.0 [`Instance`] and
/// the FMI 3.0 [`Instance3`]: values by reference and by name, the initialization, a step, the
/// end.
trait RunInstance {
    fn set_value(&mut self, name: &str, value: &Value) -> Result<(), Error>;
    fn get_real(&mut self, vrs: &[u32]) -> Result<Vec<f64>, Error>;
    fn get_integer(&mut self, vrs: &[u32]) -> Result<Vec<i32>, Error>;
    fn get_boolean(&mut self, vrs: &[u32]) -> Result<Vec<bool>, Error>;
    fn get_string(&mut self, vrs: &[u32]) -> Result<Vec<String>, Error>;
    /// Into initialization mode with the experiment (FMI 2.0: `fmi2SetupExperiment` first).
    fn enter_initialization(&mut self, experiment: &Experiment) -> Result<(), Error>;
    fn exit_initialization_mode(&mut self) -> Result<(), Error>;
    /// One communication step from `t`: `None` when completed, `Some(time)` when the FMU ended
    /// the run at `time` (FMI 2.0 `fmi2Discard`; FMI 3.0 `fmi3Discard` or
    /// `terminateSimulation`).
    fn step(&mut self, t: f64, dt: f64) -> Result<Option<f64>, RunError>;
    fn terminate(&mut self) -> Result<(), Error>;
    fn take_log(&self) -> Vec<LogMessage>;
}

/// The [`RunInstance`] methods that call the instance type's own method: of the same name, but
/// for the Real and Integer getters, which are named in the call (FMI 3.0 has `get_float64`
/// and `get_int32`).
macro_rules! delegate_to_inherent {
    ($ty:ident, get_real: $get_real:ident, get_integer: $get_integer:ident) => {
        fn set_value(&mut self, name: &str, value: &Value) -> Result<(), Error> {
            $ty::set_value(self, name, value)
        }
        fn get_real(&mut self, vrs: &[u32]) -> Result<Vec<f64>, Error> {
            $ty::$get_real(self, vrs)
        }
        fn get_integer(&mut self, vrs: &[u32]) -> Result<Vec<i32>, Error> {
            $ty::$get_integer(self, vrs)
        }
        fn get_boolean(&mut self, vrs: &[u32]) -> Result<Vec<bool>, Error> {
            $ty::get_boolean(self, vrs)
        }
        fn get_string(&mut self, vrs: &[u32]) -> Result<Vec<String>, Error> {
            $ty::get_string(self, vrs)
        }
        fn exit_initialization_mode(&mut self) -> Result<(), Error> {
            $ty::exit_initialization_mode(self)
        }
        fn terminate(&mut self) -> Result<(), Error> {
            $ty::terminate(self)
        }
        fn take_log(&self) -> Vec<LogMessage> {
            $ty::take_log(self)
        }
    };
}

impl RunInstance for Instance {
    delegate_to_inherent!(Instance, get_real: get_real, get_integer: get_integer);
    fn enter_initialization(&mut self, e: &Experiment) -> Result<(), Error> {
        self.setup_experiment(e.tolerance, e.start, Some(e.stop))?;
        self.enter_initialization_mode()
    }
    fn step(&mut self, t: f64, dt: f64) -> Result<Option<f64>, RunError> {
        match self.do_step(t, dt, true)? {
            StepOutcome::Completed => Ok(None),
            StepOutcome::Discarded => Ok(Some(
                self.get_real_status(fmi2StatusKind::fmi2LastSuccessfulTime)
                    .unwrap_or(t),
            )),
            StepOutcome::Pending => Err(RunError::Pending),
        }
    }
}

impl RunInstance for Instance3 {
    delegate_to_inherent!(Instance3, get_real: get_float64, get_integer: get_int32);
    fn enter_initialization(&mut self, e: &Experiment) -> Result<(), Error> {
        self.enter_initialization_mode(e.tolerance, e.start, Some(e.stop))
    }
    fn step(&mut self, t: f64, dt: f64) -> Result<Option<f64>, RunError> {
        let step = self.do_step(t, dt)?;
        Ok(match step.outcome {
            StepOutcome::Completed => None,
            _ => Some(step.last_successful_time),
        })
    }
}

/// Runs the FMU as described by `opts` (an FMI 2.0 or FMI 3.0 Co-Simulation FMU, told apart
/// by its model description's `fmiVersion`); writes `opts.output_csv` if given.
pub fn run_fmu(opts: &RunOptions) -> Result<RunReport, RunError> {
    let dir = extract(&opts.fmu)?;
    let text = read_model_description(&opts.fmu, &dir.root)?;
    if fmi_version(&text).is_some_and(|v| v.starts_with("3.")) {
        let md = ModelDescription::from_fmi3_xml(&text).map_err(LoadError::from)?;
        let fmu = Fmu3::load_parsed(dir, md)?;
        return run_with(opts, fmu.model_description(), |name| {
            fmu.instantiate(name, opts.logging_on)
        });
    }
    match ModelDescription::from_xml(&text) {
        Ok(md) => {
            let fmu = Fmu::load_parsed(dir, md)?;
            run_with(opts, fmu.model_description(), |name| {
                fmu.instantiate(name, opts.logging_on)
            })
        }
        Err(ModelDescriptionError::FmiVersion(v)) => Err(LoadError::FmiVersion(v).into()),
        Err(e) => Err(LoadError::from(e).into()),
    }
}

/// The `fmiVersion` attribute of the model description's root element, read from the text
/// (so that the version decides the parser, whatever else the XML holds).
fn fmi_version(xml: &str) -> Option<&str> {
    let root = &xml[xml.find("<fmiModelDescription")?..];
    let root = &root[..root.find('>')?];
    let at = root.find("fmiVersion")?;
    let rest = root[at + "fmiVersion".len()..]
        .trim_start()
        .strip_prefix('=')?;
    let rest = rest.trim_start();
    let quote = rest.chars().next().filter(|c| *c == '"' || *c == '\'')?;
    let value = &rest[1..];
    Some(value[..value.find(quote)?].trim())
}

/// The experiment of a run: each time from the options, else from `DefaultExperiment`, else
/// the default; the tolerance of `DefaultExperiment`.
#[derive(Clone, Copy, Debug)]
struct Experiment {
    tolerance: Option<f64>,
    start: f64,
    stop: f64,
    step: f64,
}

impl Experiment {
    /// The experiment `opts` make of the FMU of `md`, checked: a finite span, a positive step, at
    /// most [`MAX_STEPS`] steps.
    fn resolve(opts: &RunOptions, md: &ModelDescription) -> Result<Experiment, RunError> {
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
        let points = ((stop - start) / step).ceil();
        if points > MAX_STEPS as f64 {
            return Err(RunError::InvalidExperiment(format!(
                "step size {step} from {start} to {stop} makes more steps than the {MAX_STEPS} a run \
                 takes (it keeps every communication point in memory); give a larger --step or an \
                 earlier --stop"
            )));
        }
        Ok(Experiment {
            tolerance: de.tolerance,
            start,
            stop,
            step,
        })
    }
}

/// The run itself, the same for both versions: `instantiate` makes the instance of the FMU
/// whose model description is `md`.
fn run_with<I: RunInstance>(
    opts: &RunOptions,
    md: &ModelDescription,
    instantiate: impl FnOnce(&str) -> Result<I, Error>,
) -> Result<RunReport, RunError> {
    let experiment = Experiment::resolve(opts, md)?;
    let Experiment {
        start, stop, step, ..
    } = experiment;
    let can_vary_step = md
        .co_simulation
        .as_ref()
        .is_some_and(|c| c.can_handle_variable_communication_step_size);

    // Parse everything before instantiating, so bad options fail fast and clearly.
    let start_values = opts
        .start_values
        .iter()
        .map(|a| a.resolve(md))
        .collect::<Result<Vec<_>, _>>()?;
    let inputs = match &opts.input_csv {
        Some(path) => Some(InputTable::read(path, md)?),
        None => None,
    };
    let recorded = opts.record.variables(md)?;
    let recorder = Recorder::new(&recorded);

    let mut inst = instantiate(&md.model_name)?;
    for (var, value) in start_values
        .iter()
        .filter(|(v, _)| v.causality != Causality::Input)
    {
        inst.set_value(&var.name, value)?;
    }
    inst.enter_initialization(&experiment)?;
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
        recorded: recorded.iter().map(|v| v.name.clone()).collect(),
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
        if next <= t {
            return Err(RunError::InvalidExperiment(format!(
                "step size {step} is below the resolution of the time {t} (give a larger --step)"
            )));
        }
        let dt = next - t;
        if dt < step * (1.0 - 1e-9) && !can_vary_step {
            break;
        }
        if let Some(table) = &inputs {
            table.apply(&mut inst, t, eps, &mut cursor)?;
        }
        match inst.step(t, dt)? {
            None => {
                t = next;
                k += 1;
                report.steps += 1;
                report.time.push(t);
                report.rows.push(recorder.record(&mut inst)?);
            }
            Some(last) => {
                report.terminated_early = Some(last);
                if last > t {
                    report.time.push(last);
                    report.rows.push(recorder.record(&mut inst)?);
                }
                break;
            }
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

/// Reads the recorded variables in one get call per type.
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

    fn record(&self, inst: &mut impl RunInstance) -> Result<Vec<Value>, Error> {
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
        let table = Table::read(path)?;
        let parse_error = |e: timeseries_csv::ParseError| RunError::Table(e.into());
        let time_col = table.time_column().map_err(parse_error)?;
        // A variable that is not an input gets the precise reason; anything else unknown gets
        // the list of accepted names.
        for (i, name) in table.header().iter().enumerate() {
            match md.variable(name) {
                Some(var) if i != time_col && var.causality != Causality::Input => {
                    return Err(RunError::NotAnInput {
                        file: table.file().to_owned(),
                        column: name.clone(),
                        causality: var.causality,
                    });
                }
                _ => {}
            }
        }
        let accepted: Vec<&str> = TIME_COLUMNS
            .into_iter()
            .chain(
                md.variables_with_causality(Causality::Input)
                    .map(|v| v.name.as_str()),
            )
            .collect();
        table.check_columns(&accepted).map_err(parse_error)?;
        let time_name = table.header()[time_col].clone();
        let columns: Vec<(usize, &ScalarVariable)> = table
            .header()
            .iter()
            .enumerate()
            .filter(|&(i, _)| i != time_col)
            .map(|(i, name)| (i, md.variable(name).expect("checked: an input")))
            .collect();
        let row_error = |line: usize, message: String| RunError::InputRow {
            file: table.file().to_owned(),
            line,
            message,
        };
        let mut rows: Vec<(f64, Vec<Value>)> = Vec::new();
        for row in table.rows() {
            let row = row.map_err(parse_error)?;
            let line = row.line();
            let time = row
                .real(time_col, &time_name)
                .map_err(|p| parse_error(table.error(line, p)))?;
            if let Some((previous, _)) = rows.last() {
                if time < *previous {
                    return Err(row_error(
                        line,
                        format!("{time_name} {time} is before the previous row's {previous}"),
                    ));
                }
            }
            let mut values = Vec::with_capacity(columns.len());
            for &(i, var) in &columns {
                let text = row.field(i);
                let value = var.parse_value(text, md).ok_or_else(|| {
                    row_error(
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
            columns: columns.iter().map(|(_, v)| v.name.clone()).collect(),
            rows,
        })
    }

    /// Sets the inputs of the last row whose time is `<= t + eps` (zero-order hold); before
    /// the first row the inputs keep their start values. `cursor` remembers the row.
    fn apply(
        &self,
        inst: &mut impl RunInstance,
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

impl RunReport {
    /// Writes the time and every recorded variable as CSV, one row per communication point:
    /// Reals in the shortest form that reads back bit-exactly, Booleans as 1/0.
    pub fn write_csv<W: std::io::Write>(&self, w: W) -> std::io::Result<W> {
        let mut out = TableWriter::new(w);
        let mut header = vec![WRITTEN_TIME_COLUMN];
        header.extend(self.recorded.iter().map(String::as_str));
        out.header(&header)?;
        let mut cells = Vec::with_capacity(header.len());
        for (t, row) in self.time.iter().zip(&self.rows) {
            cells.clear();
            cells.push(Cell::Real(*t));
            cells.extend(row.iter().map(|v| match v {
                Value::Real(x) => Cell::Real(*x),
                Value::Integer(i) => Cell::Integer(i64::from(*i)),
                Value::Boolean(b) => Cell::Boolean(*b),
                Value::String(s) => Cell::Text(s),
            }));
            out.row(&cells)?;
        }
        out.finish()
    }

    /// [`RunReport::write_csv`] into a string.
    pub fn to_csv(&self) -> String {
        let bytes = self
            .write_csv(Vec::new())
            .expect("writing into memory cannot fail");
        String::from_utf8(bytes).expect("the table is UTF-8")
    }
}

fn write_csv(path: &Path, report: &RunReport) -> Result<(), RunError> {
    let io = |source| RunError::Io {
        path: path.to_owned(),
        source,
    };
    let file = std::fs::File::create(path).map_err(io)?;
    report
        .write_csv(std::io::BufWriter::new(file))
        .and_then(|w| w.into_inner().map_err(|e| e.into_error()))
        .map(drop)
        .map_err(io)
}

#[cfg(test)]
mod tests {
    use super::fmi_version;

    #[test]
    fn reads_the_root_elements_fmi_version() {
        let xml = "<?xml version=\"1.0\"?>\n<!-- fmiVersion=\"9\" -->\n<fmiModelDescription\n  \
                   modelName=\"M\" fmiVersion = '3.0' guid=\"g\">";
        assert_eq!(fmi_version(xml), Some("3.0"));
        assert_eq!(
            fmi_version("<fmiModelDescription fmiVersion=\"2.0\">"),
            Some("2.0")
        );
        assert_eq!(fmi_version("<fmiModelDescription modelName=\"M\">"), None);
        assert_eq!(fmi_version("<other fmiVersion=\"3.0\">"), None);
    }
}
