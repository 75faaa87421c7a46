//! The glue on its own, without the vehicle: a toy model with a hand-written table of all four
//! variable types, exported with [`crate::export_fmi2!`] and driven through the exported
//! `extern "C"` functions in-process. These run under Miri too (`scripts/miri`): the logger is
//! then NULL (Miri refuses the transmuted C-variadic logger), and what the log would show is
//! checked on the instance instead.
use crate::glue::{self, DiscreteState, Environment, Model, ModelError, Step, Values};
use crate::state;
use crate::table::*;
use crate::types::*;
use std::ffi::{CStr, c_char, c_void};
use std::path::PathBuf;
use std::ptr::{null, null_mut};

const OK: fmi2Status = fmi2Status::fmi2OK;
const ERROR: fmi2Status = fmi2Status::fmi2Error;
const WARNING: fmi2Status = fmi2Status::fmi2Warning;

/// Slots, one module per storage type (as `fmi2_export::build` generates them).
mod real {
    pub const U: usize = 0;
    pub const K: usize = 1;
    pub const Y: usize = 2;
}
mod integer {
    pub const N: usize = 0;
    pub const COUNT: usize = 1;
    pub const MODE: usize = 2;
}
mod boolean {
    pub const ON: usize = 0;
    pub const POSITIVE: usize = 1;
}
mod string {
    pub const LABEL: usize = 0;
    pub const ECHO: usize = 1;
}

/// One row of the table (the generator writes `VarSpec` literals; a function reads shorter).
#[allow(clippy::too_many_arguments)]
const fn var(
    name: &'static str,
    value_reference: u32,
    ty: VariableType,
    causality: Causality,
    variability: Variability,
    start: Option<Start>,
    min: Option<f64>,
    max: Option<f64>,
    slot: usize,
) -> VarSpec {
    VarSpec {
        name,
        value_reference,
        ty,
        causality,
        variability,
        initial: match causality {
            Causality::Output => Initial::Calculated,
            _ => Initial::Exact,
        },
        start,
        min,
        max,
        unit: None,
        slot,
    }
}

use Causality::{Input, Output, Parameter};
use Variability::{Continuous, Discrete, Fixed, Tunable};
use VariableType::{Boolean, Integer, Real, String as Str};

static VARIABLES: [VarSpec; 10] = [
    var(
        "u",
        0,
        Real,
        Input,
        Continuous,
        Some(Start::Real(0.0)),
        Some(-1.0),
        Some(1.0),
        real::U,
    ),
    var(
        "k",
        1,
        Real,
        Parameter,
        Fixed,
        Some(Start::Real(2.0)),
        Some(0.0),
        None,
        real::K,
    ),
    var("y", 2, Real, Output, Continuous, None, None, None, real::Y),
    var(
        "n",
        0,
        Integer,
        Parameter,
        Fixed,
        Some(Start::Integer(1)),
        Some(1.0),
        Some(3.0),
        integer::N,
    ),
    var(
        "count",
        1,
        Integer,
        Output,
        Discrete,
        None,
        None,
        None,
        integer::COUNT,
    ),
    var(
        "mode",
        2,
        Integer,
        Input,
        Discrete,
        Some(Start::Integer(0)),
        Some(0.0),
        Some(2.0),
        integer::MODE,
    ),
    var(
        "on",
        0,
        Boolean,
        Input,
        Discrete,
        Some(Start::Boolean(true)),
        None,
        None,
        boolean::ON,
    ),
    var(
        "positive",
        1,
        Boolean,
        Output,
        Discrete,
        None,
        None,
        None,
        boolean::POSITIVE,
    ),
    var(
        "label",
        0,
        Str,
        Parameter,
        Tunable,
        Some(Start::String("toy")),
        None,
        None,
        string::LABEL,
    ),
    var(
        "echo",
        1,
        Str,
        Output,
        Discrete,
        None,
        None,
        None,
        string::ECHO,
    ),
];

const NONE: u16 = u16::MAX;
static INFO: ModelInfo = ModelInfo {
    model_name: "Toy",
    model_identifier: "Toy",
    guid: "{toy}",
    log_categories: &[
        glue::LOG_EVENTS,
        glue::LOG_STATUS_WARNING,
        glue::LOG_STATUS_ERROR,
        glue::LOG_STATUS_FATAL,
        glue::LOG_CALLS,
    ],
    variables: &VARIABLES,
    real_by_vr: &[0, 1, 2],
    integer_by_vr: &[3, 4, 5],
    boolean_by_vr: &[6, 7],
    string_by_vr: &[8, 9, NONE, NONE],
    n_real: 3,
    n_integer: 3,
    n_boolean: 2,
    n_string: 2,
};

/// `y' = k u` while `on`, `count` the steps taken, `echo` = "label:n:mode". Its per-instance
/// data stands for what DriveCycle keeps: the resources directory and a table chosen by the
/// Integer parameter `n` at initialization.
struct Toy {
    resource_dir: Option<PathBuf>,
    /// The `n` whose "table" is loaded.
    loaded: Option<i32>,
    restored: usize,
}

impl Toy {
    fn outputs(values: &mut Values) {
        values.boolean[boolean::POSITIVE] = values.real[real::Y] > 0.0;
        values.string[string::ECHO] = format!(
            "{}:{}:{}",
            values.string[string::LABEL],
            values.integer[integer::N],
            values.integer[integer::MODE]
        );
    }
}

impl Model for Toy {
    const INFO: &'static ModelInfo = &INFO;
    /// The parity of the steps taken: a discrete state no variable shows.
    const DISCRETE_STATES: &'static [DiscreteState] = &[DiscreteState {
        name: "parity",
        start: 0,
        count: 2,
    }];

    fn instantiate(env: &Environment<'_>) -> Result<Self, ModelError> {
        if env.instance_name == "refuse" {
            return Err("this toy refuses instances called \"refuse\"".into());
        }
        Ok(Toy {
            resource_dir: env.resource_dir.clone(),
            loaded: None,
            restored: 0,
        })
    }

    fn check_parameters(values: &Values) -> Result<(), ModelError> {
        if values.integer[integer::N] == 2 && values.real[real::K] > 10.0 {
            return Err("n = 2 allows k <= 10 only".into());
        }
        Ok(())
    }

    fn initialize(&mut self, values: &mut Values) -> Result<(), ModelError> {
        self.loaded = Some(values.integer[integer::N]);
        values.real[real::Y] = 0.0;
        values.integer[integer::COUNT] = 0;
        Self::outputs(values);
        Ok(())
    }

    fn update_outputs(&mut self, values: &mut Values) {
        Self::outputs(values);
    }

    fn do_step(&mut self, values: &mut Values, step: Step<'_>) -> Result<(), ModelError> {
        if values.boolean[boolean::ON] {
            values.real[real::Y] += values.real[real::K] * values.real[real::U] * step.h;
        }
        values.integer[integer::COUNT] += 1;
        values.discrete[0] = 1 - values.discrete[0];
        Self::outputs(values);
        Ok(())
    }

    fn restored(&mut self, values: &Values, initialized: bool) -> Result<(), ModelError> {
        self.restored += 1;
        self.loaded = initialized.then_some(values.integer[integer::N]);
        Ok(())
    }
}

crate::export_fmi2!(Toy);
use fmi2_exports::*;

fn callbacks() -> fmi2CallbackFunctions {
    fmi2CallbackFunctions::default()
}

fn instantiate_at(name: &CStr, resources: *const c_char) -> fmi2Component {
    let cb = callbacks();
    unsafe { fmi2Instantiate(name.as_ptr(), 1, c"{toy}".as_ptr(), resources, &cb, 0, 0) }
}

fn new_instance() -> fmi2Component {
    let c = instantiate_at(c"toy", null());
    assert!(!c.is_null());
    c
}

/// The instance behind `c`, to look at the model's data. Only between calls: a reference held
/// across a call would alias the glue's `&mut`.
fn toy(c: fmi2Component) -> &'static glue::Component<Toy> {
    unsafe { &*(c as *const glue::Component<Toy>) }
}

fn initialized() -> fmi2Component {
    let c = new_instance();
    unsafe {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!(fmi2EnterInitializationMode(c), OK);
        assert_eq!(fmi2ExitInitializationMode(c), OK);
    }
    c
}

fn get_r(c: fmi2Component, vr: u32) -> f64 {
    let mut x = f64::NAN;
    assert_eq!(unsafe { fmi2GetReal(c, &vr, 1, &mut x) }, OK);
    x
}

fn get_i(c: fmi2Component, vr: u32) -> i32 {
    let mut x = i32::MIN;
    assert_eq!(unsafe { fmi2GetInteger(c, &vr, 1, &mut x) }, OK);
    x
}

/// fmi2SetReal of one value.
fn set_r(c: fmi2Component, vr: u32, x: f64) -> fmi2Status {
    unsafe { fmi2SetReal(c, &vr, 1, &x) }
}

/// fmi2SetInteger of one value.
fn set_i(c: fmi2Component, vr: u32, x: i32) -> fmi2Status {
    unsafe { fmi2SetInteger(c, &vr, 1, &x) }
}

fn get_b(c: fmi2Component, vr: u32) -> bool {
    let mut x = -1;
    assert_eq!(unsafe { fmi2GetBoolean(c, &vr, 1, &mut x) }, OK);
    x != 0
}

fn get_s(c: fmi2Component, vr: u32) -> String {
    let mut p: fmi2String = null();
    assert_eq!(unsafe { fmi2GetString(c, &vr, 1, &mut p) }, OK);
    unsafe { CStr::from_ptr(p) }.to_str().unwrap().to_string()
}

#[test]
fn start_values_of_all_four_types() {
    let c = initialized();
    assert_eq!(get_r(c, 1), 2.0);
    assert_eq!(get_i(c, 0), 1);
    assert_eq!(get_i(c, 2), 0);
    assert!(get_b(c, 0));
    assert_eq!(get_s(c, 0), "toy");
    assert_eq!(get_s(c, 1), "toy:1:0");
    unsafe { fmi2FreeInstance(c) };
}

#[test]
fn get_and_set_all_four_types() {
    let c = new_instance();
    unsafe {
        assert_eq!(set_i(c, 0, 3), OK);
        assert_eq!(
            fmi2SetString(c, [0].as_ptr(), 1, [c"été".as_ptr()].as_ptr()),
            OK
        );
        assert_eq!(fmi2EnterInitializationMode(c), OK);
        assert_eq!(
            get_s(c, 1),
            "été:3:0",
            "outputs follow in initialization mode"
        );
        assert_eq!(fmi2ExitInitializationMode(c), OK);
        assert_eq!(
            toy(c).model().loaded,
            Some(3),
            "the model saw n at initialization"
        );
        assert_eq!(set_r(c, 0, 0.5), OK);
        assert_eq!(set_i(c, 2, 2), OK);
        assert_eq!(fmi2SetBoolean(c, [0].as_ptr(), 1, [1].as_ptr()), OK);
        assert_eq!(fmi2DoStep(c, 0.0, 1.0, 1), OK);
        assert_eq!(get_r(c, 2), 1.0);
        assert_eq!(get_i(c, 1), 1);
        assert!(get_b(c, 1));
        assert_eq!(get_s(c, 1), "été:3:2");
        // Several at once, in the order asked.
        let mut ints = [0; 3];
        assert_eq!(
            fmi2GetInteger(c, [2, 0, 1].as_ptr(), 3, ints.as_mut_ptr()),
            OK
        );
        assert_eq!(ints, [2, 3, 1]);
        assert_eq!(fmi2SetBoolean(c, [0].as_ptr(), 1, [0].as_ptr()), OK);
        assert_eq!(fmi2DoStep(c, 1.0, 1.0, 1), OK);
        assert_eq!(get_r(c, 2), 1.0, "off: y holds");
        fmi2FreeInstance(c);
    }
}

#[test]
fn integer_and_string_checks_refuse_and_change_nothing() {
    let c = new_instance();
    unsafe {
        // Out of [1, 3], an output, no such reference, a fixed parameter once initialized.
        for bad in [0, 4, i32::MIN, i32::MAX] {
            assert_eq!(set_i(c, 0, bad), ERROR, "n = {bad}");
        }
        assert_eq!(
            fmi2SetInteger(c, [0, 1].as_ptr(), 2, [2, 5].as_ptr()),
            ERROR
        );
        assert_eq!(set_i(c, 7, 1), ERROR);
        assert_eq!(
            fmi2SetString(c, [1].as_ptr(), 1, [c"x".as_ptr()].as_ptr()),
            ERROR
        );
        assert_eq!(
            fmi2SetString(c, [3].as_ptr(), 1, [c"x".as_ptr()].as_ptr()),
            ERROR
        );
        assert_eq!(fmi2SetString(c, [0].as_ptr(), 1, [null()].as_ptr()), ERROR);
        let bad_utf8 = [b'a', 0xff, 0];
        assert_eq!(
            fmi2SetString(
                c,
                [0].as_ptr(),
                1,
                [bad_utf8.as_ptr() as *const c_char].as_ptr()
            ),
            ERROR
        );
        assert_eq!(fmi2EnterInitializationMode(c), OK);
        assert_eq!(get_i(c, 0), 1, "n unchanged by the refused calls");
        assert_eq!(get_s(c, 0), "toy", "label unchanged by the refused calls");
        // The parameters together: n = 2 with k > 10 is refused at exit, which stays in
        // initialization mode.
        assert_eq!(set_i(c, 0, 2), OK);
        assert_eq!(set_r(c, 1, 11.0), OK);
        assert_eq!(fmi2ExitInitializationMode(c), ERROR);
        assert_eq!(set_r(c, 1, 10.0), OK);
        assert_eq!(fmi2ExitInitializationMode(c), OK);
        assert_eq!(set_i(c, 0, 3), ERROR, "fixed");
        // A tunable String parameter stays settable.
        assert_eq!(
            fmi2SetString(c, [0].as_ptr(), 1, [c"b".as_ptr()].as_ptr()),
            OK
        );
        assert_eq!(get_s(c, 1), "b:2:0");
        // Wrong type for a reference: vr 2 is a Real, not a Boolean.
        assert_eq!(fmi2GetBoolean(c, [2].as_ptr(), 1, [0].as_mut_ptr()), ERROR);
        fmi2FreeInstance(c);
    }
}

#[test]
fn get_string_pointers_stay_valid_until_the_next_get_string() {
    let c = initialized();
    unsafe {
        let mut p = [null(); 3];
        assert_eq!(fmi2GetString(c, [0, 1, 0].as_ptr(), 3, p.as_mut_ptr()), OK);
        // Other calls in between leave them valid (FMI requires at least until the next call).
        assert_eq!(get_r(c, 1), 2.0);
        assert_eq!(set_r(c, 0, 0.25), OK);
        let texts: Vec<&str> = p
            .iter()
            .map(|s| CStr::from_ptr(*s).to_str().unwrap())
            .collect();
        assert_eq!(texts, ["toy", "toy:1:0", "toy"]);
        // The importer may hand a pointer it got back to fmi2SetString.
        assert_eq!(fmi2SetString(c, [0].as_ptr(), 1, [p[1]].as_ptr()), OK);
        assert_eq!(get_s(c, 0), "toy:1:0");
        // A refused get writes nothing.
        let mut q = [null(); 2];
        assert_eq!(fmi2GetString(c, [0, 9].as_ptr(), 2, q.as_mut_ptr()), ERROR);
        assert_eq!(q, [null(); 2]);
        fmi2FreeInstance(c);
    }
}

#[test]
fn resource_location_reaches_the_model_as_a_path() {
    let c = instantiate_at(c"toy", c"file:///tmp/a%20b/resources/".as_ptr());
    assert!(!c.is_null());
    assert_eq!(
        toy(c).model().resource_dir.as_deref(),
        Some(std::path::Path::new("/tmp/a b/resources/"))
    );
    unsafe { fmi2FreeInstance(c) };
    let c = instantiate_at(c"toy", c"http://example.org/r".as_ptr());
    assert_eq!(toy(c).model().resource_dir, None);
    unsafe { fmi2FreeInstance(c) };
    let c = new_instance();
    assert_eq!(toy(c).model().resource_dir, None);
    unsafe { fmi2FreeInstance(c) };
    // The model may refuse an instance; the glue then returns NULL.
    assert!(instantiate_at(c"refuse", null()).is_null());
}

/// The bytes of format 2 for the Toy's state `v3` of format 3: the same without the discrete
/// states (its last payload field: their count and values), with format 2's version, length
/// and checksum.
fn format2(v3: &[u8]) -> Vec<u8> {
    let d = Toy::DISCRETE_STATES.len();
    let cut = 4 + 4 * d;
    let end = v3.len() - 8;
    let count = u32::from_le_bytes(v3[end - cut..end - cut + 4].try_into().unwrap());
    assert_eq!(count as usize, d, "the discrete states end the payload");
    let glen = u32::from_le_bytes(v3[12..16].try_into().unwrap()) as usize;
    let plen_at = 16 + glen;
    let mut old = v3[..end - cut].to_vec();
    old[8..12].copy_from_slice(&2u32.to_le_bytes());
    let plen = u64::from_le_bytes(old[plen_at..plen_at + 8].try_into().unwrap()) - cut as u64;
    old[plen_at..plen_at + 8].copy_from_slice(&plen.to_le_bytes());
    let sum = state::fnv1a(&old);
    old.extend_from_slice(&sum.to_le_bytes());
    old
}

#[test]
fn fmu_states_keep_all_four_types() {
    let c = initialized();
    unsafe {
        assert_eq!(set_r(c, 0, 1.0), OK);
        assert_eq!(set_i(c, 2, 1), OK);
        assert_eq!(
            fmi2SetString(c, [0].as_ptr(), 1, [c"saved".as_ptr()].as_ptr()),
            OK
        );
        assert_eq!(fmi2DoStep(c, 0.0, 1.0, 1), OK);
        let mut s = null_mut();
        assert_eq!(fmi2GetFMUstate(c, &mut s), OK);
        let mut n = 0;
        assert_eq!(fmi2SerializedFMUstateSize(c, s, &mut n), OK);
        let mut bytes = vec![0u8; n];
        assert_eq!(
            fmi2SerializeFMUstate(c, s, bytes.as_mut_ptr() as *mut c_char, n),
            OK
        );
        let decoded = state::deserialize(&INFO, Toy::DISCRETE_STATES, &bytes).unwrap();
        assert_eq!(decoded.values.integer, [1, 1, 1]);
        // The discrete state no variable holds is saved too: one step, odd.
        assert_eq!(decoded.values.discrete, [1]);
        assert_eq!(decoded.values.string, ["saved", "saved:1:1"]);
        // Change everything, then restore: through the pointer and through the bytes.
        assert_eq!(set_i(c, 2, 2), OK);
        assert_eq!(
            fmi2SetString(c, [0].as_ptr(), 1, [c"later".as_ptr()].as_ptr()),
            OK
        );
        assert_eq!(fmi2DoStep(c, 1.0, 1.0, 1), OK);
        assert_eq!(toy(c).core.values.discrete, [0]);
        assert_eq!(fmi2SetFMUstate(c, s), OK);
        assert_eq!(toy(c).model().restored, 1, "the model was told");
        assert_eq!(toy(c).core.values.discrete, [1], "restored, not recomputed");
        assert_eq!(
            (get_i(c, 1), get_i(c, 2), get_s(c, 1)),
            (1, 1, "saved:1:1".into())
        );
        let mut t = null_mut();
        assert_eq!(
            fmi2DeSerializeFMUstate(c, bytes.as_ptr() as *const c_char, n, &mut t),
            OK
        );
        assert_eq!(fmi2DoStep(c, 1.0, 1.0, 1), OK);
        assert_eq!(toy(c).core.values.discrete, [0]);
        assert_eq!(fmi2SetFMUstate(c, t), OK);
        assert_eq!(
            (get_r(c, 2), get_i(c, 1), get_s(c, 0)),
            (2.0, 1, "saved".into())
        );
        assert_eq!(toy(c).core.values.discrete, [1], "through the bytes too");
        // A discrete state out of its codes, with a valid checksum, is refused.
        let mut core = decoded.clone();
        core.values.discrete[0] = 2;
        let forged = state::serialize(&INFO, &core);
        assert_eq!(
            state::deserialize(&INFO, Toy::DISCRETE_STATES, &forged),
            Err(state::StateError::BadDiscrete {
                name: "parity",
                value: 2,
                count: 2
            })
        );
        let mut u = null_mut();
        let got =
            fmi2DeSerializeFMUstate(c, forged.as_ptr() as *const c_char, forged.len(), &mut u);
        assert_eq!((got, u), (ERROR, null_mut()));
        // The bytes of format 2 (the same payload without the discrete states) are refused by
        // their version, not misread.
        let old = format2(&bytes);
        assert_eq!(
            state::deserialize(&INFO, Toy::DISCRETE_STATES, &old),
            Err(state::StateError::Version { found: 2 })
        );
        let got = fmi2DeSerializeFMUstate(c, old.as_ptr() as *const c_char, old.len(), &mut u);
        assert_eq!((got, u), (ERROR, null_mut()));
        // A string that is not UTF-8, with a valid checksum, is refused.
        let mut core = decoded.clone();
        core.values.string[0] = "x\0y".into();
        let forged = state::serialize(&INFO, &core);
        let mut u = null_mut();
        let got =
            fmi2DeSerializeFMUstate(c, forged.as_ptr() as *const c_char, forged.len(), &mut u);
        assert_eq!((got, u), (ERROR, null_mut()));
        // An Integer input out of its range, with a valid checksum, is refused.
        let mut core = decoded.clone();
        core.values.integer[integer::N] = 9;
        let forged = state::serialize(&INFO, &core);
        let got =
            fmi2DeSerializeFMUstate(c, forged.as_ptr() as *const c_char, forged.len(), &mut u);
        assert_eq!((got, u), (ERROR, null_mut()));
        // s and t are freed by fmi2FreeInstance (Miri checks for leaks).
        fmi2FreeInstance(c);
    }
}

#[test]
fn inputs_outside_their_range_are_clipped_and_reported_once_per_run() {
    let c = initialized();
    unsafe {
        // Real input u in [-1, 1], Integer input mode in [0, 2].
        assert_eq!(set_r(c, 0, 5.0), WARNING);
        assert_eq!(get_r(c, 0), 1.0);
        assert_eq!(set_r(c, 0, -5.0), OK, "reported already");
        assert_eq!(get_r(c, 0), -1.0);
        assert_eq!(set_i(c, 2, 9), WARNING);
        assert_eq!(get_i(c, 2), 2);
        assert_eq!(set_i(c, 2, i32::MIN), OK);
        assert_eq!(get_i(c, 2), 0);
        // Inside the range: stored exactly, no report.
        assert_eq!(set_r(c, 0, 0.75), OK);
        assert_eq!(get_r(c, 0), 0.75);
        // The state is consistent: the step uses the clipped value.
        assert_eq!(set_r(c, 0, 3.0), OK);
        assert_eq!(fmi2DoStep(c, 0.0, 0.5, 1), OK);
        assert_eq!(get_r(c, 2), 2.0 * 1.0 * 0.5);
        // Non-finite: refused, nothing set (also not the clipped value before it).
        let got = fmi2SetReal(c, [0, 0].as_ptr(), 2, [0.5, f64::NAN].as_ptr());
        assert_eq!(got, ERROR);
        assert_eq!(get_r(c, 0), 1.0);
        // A new run reports again.
        assert_eq!(fmi2Reset(c), OK);
        assert_eq!(set_r(c, 0, 2.0), WARNING);
        assert_eq!(set_i(c, 2, -1), WARNING);
        // Parameters are refused, not clipped (n in [1, 3], k >= 0).
        assert_eq!(set_i(c, 0, 4), ERROR);
        assert_eq!(set_r(c, 1, -1.0), ERROR);
        assert_eq!(fmi2EnterInitializationMode(c), OK);
        assert_eq!((get_i(c, 0), get_r(c, 1)), (1, 2.0));
        // Long calls (more than the short path's 8) follow the same rule.
        let vrs = [0u32; 9];
        let xs = [9.0; 9];
        assert_eq!(
            fmi2SetReal(c, vrs.as_ptr(), 9, xs.as_ptr()),
            OK,
            "u reported already"
        );
        let is = [2u32; 9];
        let ns = [5; 9];
        assert_eq!(fmi2Reset(c), OK);
        assert_eq!(fmi2SetInteger(c, is.as_ptr(), 9, ns.as_ptr()), WARNING);
        assert_eq!(fmi2EnterInitializationMode(c), OK);
        assert_eq!(get_i(c, 2), 2);
        fmi2FreeInstance(c);
    }
}

/// The state machine of FMI 2.0 Co-Simulation as the glue enforces it, on the toy: each call in
/// each state the glue enters is allowed or refused as the standard's table says, and a refused
/// call changes nothing.
#[test]
fn the_state_machine_allows_what_the_standard_allows() {
    let c = new_instance();
    unsafe {
        // Instantiated: no get, no step, no terminate.
        assert_eq!(fmi2GetReal(c, [2].as_ptr(), 1, [0.0].as_mut_ptr()), ERROR);
        assert_eq!(fmi2DoStep(c, 0.0, 1.0, 1), ERROR);
        assert_eq!(fmi2Terminate(c), ERROR);
        assert_eq!(fmi2ExitInitializationMode(c), ERROR);
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 1, 10.0), OK);
        assert_eq!(fmi2EnterInitializationMode(c), OK);
        // Initialization mode: gets and sets, no step, no second setup.
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), ERROR);
        assert_eq!(fmi2EnterInitializationMode(c), ERROR);
        assert_eq!(fmi2DoStep(c, 0.0, 1.0, 1), ERROR);
        assert_eq!(get_i(c, 0), 1);
        assert_eq!(fmi2ExitInitializationMode(c), OK);
        // Step complete: steps, sets of inputs, no initialization.
        assert_eq!(fmi2EnterInitializationMode(c), ERROR);
        assert_eq!(fmi2DoStep(c, 0.0, 1.0, 1), OK);
        assert_eq!(fmi2DoStep(c, 0.0, 1.0, 1), ERROR, "not the current time");
        assert_eq!(fmi2DoStep(c, 1.0, 10.0, 1), ERROR, "past the stop time");
        assert_eq!(get_i(c, 1), 1, "the refused steps changed nothing");
        assert_eq!(fmi2Terminate(c), OK);
        // Terminated: gets, no sets, no steps; reset goes back to instantiated.
        assert_eq!(get_i(c, 1), 1);
        assert_eq!(set_r(c, 0, 0.5), ERROR);
        assert_eq!(fmi2DoStep(c, 1.0, 1.0, 1), ERROR);
        assert_eq!(fmi2Reset(c), OK);
        assert_eq!(fmi2GetInteger(c, [1].as_ptr(), 1, [0].as_mut_ptr()), ERROR);
        assert_eq!(fmi2EnterInitializationMode(c), OK);
        fmi2FreeInstance(c);
    }
}

/// Not under Miri: the transmuted C-variadic logger.
#[cfg(not(miri))]
mod logged {
    use super::*;
    use std::cell::RefCell;

    #[derive(Debug)]
    pub struct Rec {
        pub status: fmi2Status,
        pub category: String,
        pub message: String,
    }

    thread_local! {
        pub static LOG: RefCell<Vec<Rec>> = const { RefCell::new(Vec::new()) };
    }

    unsafe extern "C" fn capture(
        _env: *mut c_void,
        _name: *const c_char,
        status: fmi2Status,
        category: *const c_char,
        message: *const c_char,
    ) {
        let text = |p| unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned();
        LOG.with(|l| {
            l.borrow_mut().push(Rec {
                status,
                category: text(category),
                message: text(message),
            })
        });
    }

    /// A toy instance whose log lands in [`LOG`] (see tests/common/robust.rs for why the
    /// transmute is sound on the platforms we test on).
    pub fn logged_instance(name: &CStr) -> fmi2Component {
        let cb = fmi2CallbackFunctions {
            logger: fmi2_sys::variadic_logger(capture),
            ..callbacks()
        };
        LOG.with(|l| l.borrow_mut().clear());
        unsafe { fmi2Instantiate(name.as_ptr(), 1, c"{toy}".as_ptr(), null(), &cb, 0, 0) }
    }

    pub fn take() -> Vec<Rec> {
        LOG.with(|l| std::mem::take(&mut *l.borrow_mut()))
    }

    #[test]
    fn refusals_are_logged_as_errors() {
        let c = logged_instance(c"toy");
        unsafe {
            assert_eq!(set_i(c, 0, 4), ERROR);
            let log = take();
            assert_eq!(log.len(), 1, "{log:?}");
            assert_eq!(log[0].status, ERROR);
            assert_eq!(log[0].category, glue::LOG_STATUS_ERROR);
            assert!(log[0].message.contains("fmi2SetInteger"), "{log:?}");
            fmi2FreeInstance(c);
        }
        // A clip: one warning naming the variable, the value and the range, once per run.
        let c = logged_instance(c"toy");
        unsafe {
            assert_eq!(fmi2EnterInitializationMode(c), OK);
            assert_eq!(fmi2ExitInitializationMode(c), OK);
            take();
            for _ in 0..3 {
                set_r(c, 0, -1.5);
            }
            let log = take();
            assert_eq!(log.len(), 1, "{log:?}");
            assert_eq!(
                (log[0].status, log[0].category.as_str()),
                (WARNING, glue::LOG_STATUS_WARNING)
            );
            assert!(
                log[0].message.starts_with(
                    "fmi2SetReal: u = -1.5 is outside its range [-1, 1]; clipped to -1"
                ),
                "{log:?}"
            );
            fmi2FreeInstance(c);
        }
        assert!(logged_instance(c"refuse").is_null());
        let log = take();
        assert!(log[0].message.contains("refuses"), "{log:?}");
    }
}
