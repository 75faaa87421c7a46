//! What a model provides to be exported ([`Model`]), what it computes on ([`Values`]) and what
//! it learns at instantiation ([`Environment`]). The glue ([`crate::glue`]) calls these; they
//! know nothing of the glue.

use crate::table::{MeInfo, ModelInfo, VarSpec};

/// The values of an instance, one typed array per storage type, indexed by [`VarSpec::slot`].
/// Enumerations are stored with the Integers (FMI 2.0 accesses them with fmi2Get/SetInteger).
#[derive(Clone, Debug, PartialEq)]
pub struct Values {
    pub real: Vec<f64>,
    pub integer: Vec<i32>,
    pub boolean: Vec<bool>,
    /// UTF-8, without NUL: fmi2SetString accepts only such strings, and fmi2GetString refuses a
    /// model's string with a NUL in it.
    pub string: Vec<String>,
    /// The model's discrete states that no variable holds ([`Model::DISCRETE_STATES`], in its
    /// order; a hybrid system's mode): part of every FMU state and of its serialized bytes, as
    /// the variables are.
    pub discrete: Vec<i32>,
}

/// A discrete state of a model that is no variable of its model description (the mode of a
/// hybrid system under Model Exchange). The glue keeps it in [`Values::discrete`], starts it at
/// `start` in a fresh instance, saves and serializes it with every FMU state, and refuses a
/// deserialized state whose value is not one of its `count` codes `0..count`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DiscreteState {
    /// Its name, for messages.
    pub name: &'static str,
    /// Its value in a fresh instance.
    pub start: i32,
    /// Its values are the codes `0..count`.
    pub count: i32,
}

/// Why a model refused something: its own error type, boxed (`?` converts any
/// `std::error::Error`, and `"text".into()` or `format!(..).into()` make one from a message).
/// The glue logs it with its `Display` and returns fmi2Error.
pub type ModelError = Box<dyn std::error::Error + Send + Sync + 'static>;

/// What fmi2Instantiate tells a model about where it runs.
#[derive(Clone, Debug)]
pub struct Environment<'a> {
    /// `instanceName`, as the importer named this instance (not empty).
    pub instance_name: &'a str,
    /// `fmuResourceLocation` as the importer passed it (a URI), if it passed one.
    pub resource_location: Option<&'a str>,
    /// The FMU's `resources/` directory as a local path: `resource_location` decoded
    /// ([`crate::resource::file_uri_to_path`]). `None` when the importer passed no location or
    /// one that is not a local `file:` URI; a model that needs its resources refuses then.
    pub resource_dir: Option<std::path::PathBuf>,
    /// `visible`: the importer allows the FMU to interact with the user.
    pub visible: bool,
}

/// What a Model Exchange event update ([`Model::event_update`]) reports to the glue, which
/// passes it on in `fmi2EventInfo`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct EventUpdate {
    /// Another update is needed before the discrete states settle (`newDiscreteStatesNeeded`).
    pub again: bool,
    /// The update changed a continuous state (`valuesOfContinuousStatesChanged`).
    pub states_changed: bool,
    /// The simulation must end (`terminateSimulation`).
    pub terminate: bool,
    /// The next time event, if the model has one.
    pub next_time_event: Option<f64>,
}

/// One Co-Simulation step, as the glue asks [`Model::do_step`] for it.
pub struct Step<'a> {
    /// The time at the start of the step.
    pub t: f64,
    /// The step size, `h > 0`.
    pub h: f64,
    /// Present only when the importer enabled the `logEvents` category: receives what happened
    /// inside the step.
    pub events: Option<&'a mut dyn FnMut(String)>,
}

/// What fmi2GetDirectionalDerivative asks of [`Model::directional_derivative`]: the derivatives
/// of the unknowns `unknown` with respect to the knowns `known`, `dv_unknown = J dv_known`, by
/// Real slots.
pub struct Derivatives<'a> {
    /// The instance is one of Model Exchange (its knowns may be continuous states too, and its
    /// outputs are those of its discrete states).
    pub model_exchange: bool,
    pub unknown: &'a [usize],
    pub known: &'a [usize],
    pub dv_known: &'a [f64],
    pub dv_unknown: &'a mut [f64],
}

/// What a model provides to be exported. Everything it sees is safe Rust.
///
/// A value of the type is the model's per-instance data (what it needs beyond [`Values`]:
/// tables read from its resources, a cursor into them); a model without any is a unit struct.
/// That data is not part of an FMU state: what depends on the values (a table chosen by a
/// parameter) is rebuilt in [`Model::initialize`] and [`Model::restored`]. A discrete state
/// that cannot be rebuilt from the values (a hybrid mode between a zero crossing and its event)
/// belongs in [`Values::discrete`] instead ([`Model::DISCRETE_STATES`]).
pub trait Model: Sized + 'static {
    /// The variable table generated from the model description.
    const INFO: &'static ModelInfo;

    /// The discrete states the model keeps in [`Values::discrete`] (no variable holds them).
    /// The default: none.
    const DISCRETE_STATES: &'static [DiscreteState] = &[];

    /// The per-instance data of a new instance (fmi2Instantiate). On `Err` no instance is
    /// created and the importer is told why.
    fn instantiate(env: &Environment<'_>) -> Result<Self, ModelError>;

    /// Checks a Real value beyond the `min`/`max` of the XML (which the glue checks itself).
    fn check_real(_var: &VarSpec, _value: f64) -> Result<(), ModelError> {
        Ok(())
    }

    /// Checks an Integer (or Enumeration) value beyond the XML's `min`/`max`.
    fn check_integer(_var: &VarSpec, _value: i32) -> Result<(), ModelError> {
        Ok(())
    }

    /// Checks that the parameters in `values` fit together (each already passed its own
    /// checks). The glue calls it before every [`Model::initialize`] and on a deserialized
    /// state past initialization.
    fn check_parameters(_values: &Values) -> Result<(), ModelError> {
        Ok(())
    }

    /// Computes the initial state and outputs from the start values (in initialization mode,
    /// and at `fmi2ExitInitializationMode`); the parameters passed
    /// [`Model::check_parameters`]. The place to load what depends on parameters (a table
    /// chosen by an Integer parameter). On `Err` the glue keeps the values as they were.
    fn initialize(&mut self, values: &mut Values) -> Result<(), ModelError>;

    /// Recomputes the outputs from the state and the current inputs (after inputs change).
    fn update_outputs(&mut self, values: &mut Values);

    /// Advances `step.h > 0` seconds from time `step.t` with the inputs held ([`Step`]).
    ///
    /// Reads the inputs, parameters and state, never the outputs: the glue does not recompute
    /// them before the step (they may be stale after an input changed). On `Ok` the outputs must
    /// be those of the new state, as [`Model::update_outputs`] computes them: the glue does not
    /// recompute them after the step either. All or nothing: on `Err` nothing was changed, and
    /// no step may let a non-finite value out (refuse it instead).
    fn do_step(&mut self, values: &mut Values, step: Step<'_>) -> Result<(), ModelError>;

    /// fmi2SetFMUstate is about to put `values` back (`initialized`: the state is past
    /// initialization). Rebuild the per-instance data that depends on them; on `Err` the state
    /// is not set and nothing changes. The default keeps the data as it is.
    fn restored(&mut self, _values: &Values, _initialized: bool) -> Result<(), ModelError> {
        Ok(())
    }

    /// Model Exchange: the states, derivatives and event indicators, from the XML's
    /// `<ModelExchange>` (the generated table's `MODEL_EXCHANGE`). `None`, the default: the model
    /// is Co-Simulation only, fmi2Instantiate refuses fmi2ModelExchange and every Model Exchange
    /// function is refused. A model that sets it implements the `me_*` methods below, and sets its discrete states in
    /// [`Model::initialize`].
    const ME: Option<&'static MeInfo> = None;

    /// Model Exchange: recomputes the derivatives and outputs from the continuous and discrete
    /// states and the inputs (after fmi2SetTime, fmi2SetContinuousStates or an input changed).
    /// The default is [`Model::update_outputs`].
    fn me_update_outputs(&mut self, values: &mut Values) {
        self.update_outputs(values)
    }

    /// Model Exchange: the event indicators (`z.len()` is `ME.n_event_indicators`), from values
    /// whose outputs are up to date. The default refuses.
    fn me_event_indicators(&self, _values: &Values, _z: &mut [f64]) -> Result<(), ModelError> {
        Err("Model Exchange is not provided by this FMU".into())
    }

    /// The event indicators of a Co-Simulation instance, from values whose outputs are up to
    /// date: an FMI 3 model description declares them as variables, which an importer may read
    /// in either interface (fmusim's recorder reads every Float64 after each step). The default
    /// is [`Model::me_event_indicators`]; a model whose discrete states only Model Exchange
    /// keeps derives them from the values here.
    fn cs_event_indicators(&self, values: &Values, z: &mut [f64]) -> Result<(), ModelError> {
        self.me_event_indicators(values, z)
    }

    /// Model Exchange, fmi2NewDiscreteStates at time `t`: the event update of the discrete
    /// (and, after a state event, continuous) states. All or nothing, like [`Model::do_step`].
    /// The default refuses.
    fn me_event_update(
        &mut self,
        _values: &mut Values,
        _t: f64,
    ) -> Result<EventUpdate, ModelError> {
        Err("Model Exchange is not provided by this FMU".into())
    }

    /// Directional derivatives, `dv_unknown = J dv_known` ([`Derivatives`]). The default
    /// refuses.
    fn directional_derivative(&self, _: &Values, _: Derivatives<'_>) -> Result<(), ModelError> {
        Err("directional derivatives are not provided by this FMU".into())
    }
}
