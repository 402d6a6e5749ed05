//! cosim's plant as an FMI 3.0 co-simulation FMU (`cosim export-fmu`).
//!
//! This crate is the FMU's shared library: the FMI 3.0 C functions, over an
//! [`Instance`] that reads the scenario from the FMU's `resources/` and steps
//! its plant (supervisor::fmu names the variables). Only co-simulation is
//! offered; the model-exchange, scheduled-execution, FMU-state, clock and
//! derivative functions exist, as FMI requires, and return `fmi3Error`
//! (instantiating for them returns NULL).

pub mod instance;

use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;

pub use instance::{Instance, InstanceError};

const OK: c_int = 0;
const ERROR: c_int = 3;
const FATAL: c_int = 4;

type LogMessage = Option<unsafe extern "C" fn(env: *mut c_void, status: c_int, category: *const c_char, message: *const c_char)>;

/// What an `fmi3Instance` points at.
struct Fmu {
    resources: PathBuf,
    token: String,
    env: *mut c_void,
    log: LogMessage,
    instance: Instance,
}

impl Fmu {
    fn report(&self, status: c_int, message: &str) {
        report(self.log, self.env, status, message);
    }
}

fn report(log: LogMessage, env: *mut c_void, status: c_int, message: &str) {
    if let Some(log) = log {
        let category = if status >= ERROR { c"logStatusError" } else { c"logEvents" };
        let message = CString::new(message.replace('\0', " ")).unwrap_or_default();
        // SAFETY: the master's callback, called with its environment and two C strings that live through the call.
        unsafe { log(env, status, category.as_ptr(), message.as_ptr()) };
    }
}

/// `s` as a Rust string; NULL is empty.
///
/// # Safety
/// `s` is NULL or a NUL-terminated string.
unsafe fn text(s: *const c_char) -> String {
    if s.is_null() { String::new() } else { unsafe { CStr::from_ptr(s) }.to_string_lossy().into_owned() }
}

/// Runs `f` on the instance behind `instance`: its error is logged and
/// returned as `fmi3Error`, a panic as `fmi3Fatal`.
///
/// # Safety
/// `instance` is NULL or a pointer that `fmi3InstantiateCoSimulation` returned and `fmi3FreeInstance` has not freed.
unsafe fn with(instance: *mut c_void, f: impl FnOnce(&mut Fmu) -> Result<(), InstanceError>) -> c_int {
    if instance.is_null() {
        return ERROR;
    }
    // SAFETY: by this function's contract.
    let fmu = unsafe { &mut *(instance as *mut Fmu) };
    match catch_unwind(AssertUnwindSafe(|| f(fmu))) {
        Ok(Ok(())) => OK,
        Ok(Err(e)) => {
            fmu.report(ERROR, &e.to_string());
            ERROR
        }
        Err(_) => {
            fmu.report(FATAL, "cosim's plant panicked (a bug in cosim): the instance cannot be used further");
            FATAL
        }
    }
}

/// `fmi3GetVersion`.
#[unsafe(no_mangle)]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

/// `fmi3SetDebugLogging`: cosim logs errors whatever the categories.
#[unsafe(no_mangle)]
pub extern "C" fn fmi3SetDebugLogging(_instance: *mut c_void, _on: bool, _n: usize, _categories: *const *const c_char) -> c_int {
    OK
}

/// `fmi3InstantiateCoSimulation`: the plant of `resourcePath/scenario.toml`.
///
/// # Safety
/// The strings are NULL or NUL-terminated; `log` is NULL or a callback taking `env`.
#[unsafe(no_mangle)]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    _name: *const c_char,
    token: *const c_char,
    resource_path: *const c_char,
    _visible: bool,
    _logging_on: bool,
    _event_mode_used: bool,
    _early_return_allowed: bool,
    _required: *const u32,
    _n_required: usize,
    env: *mut c_void,
    log: LogMessage,
    _intermediate_update: *mut c_void,
) -> *mut c_void {
    // SAFETY: by this function's contract.
    let (token, resources) = unsafe { (text(token), PathBuf::from(text(resource_path))) };
    if resources.as_os_str().is_empty() {
        report(log, env, ERROR, "no resource path: cosim's plant reads its scenario from the FMU's resources/");
        return std::ptr::null_mut();
    }
    match catch_unwind(|| Instance::new(&resources, &token)) {
        Ok(Ok(instance)) => Box::into_raw(Box::new(Fmu { resources, token, env, log, instance })) as *mut c_void,
        Ok(Err(e)) => {
            report(log, env, ERROR, &e.to_string());
            std::ptr::null_mut()
        }
        Err(_) => {
            report(log, env, FATAL, "cosim's plant panicked while instantiating (a bug in cosim)");
            std::ptr::null_mut()
        }
    }
}

/// `fmi3InstantiateModelExchange`: not offered (NULL).
#[unsafe(no_mangle)]
pub extern "C" fn fmi3InstantiateModelExchange() -> *mut c_void {
    std::ptr::null_mut()
}

/// `fmi3InstantiateScheduledExecution`: not offered (NULL).
#[unsafe(no_mangle)]
pub extern "C" fn fmi3InstantiateScheduledExecution() -> *mut c_void {
    std::ptr::null_mut()
}

/// `fmi3FreeInstance`.
///
/// # Safety
/// `instance` is NULL or an instance not yet freed.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3FreeInstance(instance: *mut c_void) {
    if !instance.is_null() {
        // SAFETY: made by Box::into_raw in fmi3InstantiateCoSimulation, freed once.
        drop(unsafe { Box::from_raw(instance as *mut Fmu) });
    }
}

/// `fmi3EnterInitializationMode`: the plant starts at t = 0.
///
/// # Safety
/// As [`fmi3FreeInstance`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    instance: *mut c_void,
    _tolerance_defined: bool,
    _tolerance: f64,
    start: f64,
    _stop_defined: bool,
    _stop: f64,
) -> c_int {
    // SAFETY: by this function's contract.
    unsafe { with(instance, |_| if start == 0.0 { Ok(()) } else { Err(InstanceError::Start(start)) }) }
}

macro_rules! ok {
    ($($name:ident),*) => {$(
        #[doc = concat!("`", stringify!($name), "`: nothing to do.")]
        ///
        /// # Safety
        /// As [`fmi3FreeInstance`].
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(instance: *mut c_void) -> c_int {
            // SAFETY: by this function's contract.
            unsafe { with(instance, |_| Ok(())) }
        }
    )*};
}
ok!(fmi3ExitInitializationMode, fmi3Terminate);

/// `fmi3Reset`: the plant again at its initial state.
///
/// # Safety
/// As [`fmi3FreeInstance`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3Reset(instance: *mut c_void) -> c_int {
    // SAFETY: by this function's contract.
    unsafe {
        with(instance, |fmu| {
            fmu.instance = Instance::new(&fmu.resources, &fmu.token)?;
            Ok(())
        })
    }
}

/// `fmi3GetFloat64`: time, the inputs and the outputs.
///
/// # Safety
/// As [`fmi3FreeInstance`]; `vrs` holds `n` references and `values` room for `n_values` ≥ `n`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetFloat64(instance: *mut c_void, vrs: *const u32, n: usize, values: *mut f64, n_values: usize) -> c_int {
    // SAFETY: by this function's contract.
    unsafe {
        with(instance, |fmu| {
            if n == 0 {
                return Ok(());
            }
            let (vrs, values) = (std::slice::from_raw_parts(vrs, n), std::slice::from_raw_parts_mut(values, n_values.min(n)));
            for (vr, v) in vrs.iter().zip(values.iter_mut()) {
                *v = fmu.instance.get(*vr)?;
            }
            Ok(())
        })
    }
}

/// `fmi3SetFloat64`: the torque inputs.
///
/// # Safety
/// As [`fmi3GetFloat64`], with `values` holding `n_values` ≥ `n` values.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetFloat64(instance: *mut c_void, vrs: *const u32, n: usize, values: *const f64, n_values: usize) -> c_int {
    // SAFETY: by this function's contract.
    unsafe {
        with(instance, |fmu| {
            if n == 0 {
                return Ok(());
            }
            let (vrs, values) = (std::slice::from_raw_parts(vrs, n), std::slice::from_raw_parts(values, n_values.min(n)));
            for (vr, v) in vrs.iter().zip(values) {
                fmu.instance.set(*vr, *v)?;
            }
            Ok(())
        })
    }
}

/// `fmi3DoStep`: the plant from `t` to `t + h` under the inputs set.
///
/// # Safety
/// As [`fmi3FreeInstance`]; the four out-pointers are valid.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3DoStep(
    instance: *mut c_void,
    t: f64,
    h: f64,
    _no_set_state_prior: bool,
    event_handling_needed: *mut bool,
    terminate: *mut bool,
    early_return: *mut bool,
    last_successful_time: *mut f64,
) -> c_int {
    // SAFETY: by this function's contract.
    unsafe {
        with(instance, |fmu| {
            let stepped = fmu.instance.do_step(t, h);
            *event_handling_needed = false;
            *early_return = false;
            *terminate = matches!(stepped, Err(InstanceError::Diverged(_)));
            *last_successful_time = fmu.instance.get(0)?;
            stepped
        })
    }
}

macro_rules! unsupported {
    ($($name:ident),*) => {$(
        #[doc = concat!("`", stringify!($name), "`: not offered by cosim's plant (`fmi3Error`).")]
        ///
        /// Declared with the instance alone: the C calling conventions let a
        /// function ignore the arguments after those it reads.
        ///
        /// # Safety
        /// As [`fmi3FreeInstance`].
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(instance: *mut c_void) -> c_int {
            if !instance.is_null() {
                // SAFETY: by this function's contract.
                let fmu = unsafe { &*(instance as *const Fmu) };
                fmu.report(ERROR, concat!(stringify!($name), " is not offered by cosim's plant FMU (co-simulation, Float64 variables only)"));
            }
            ERROR
        }
    )*};
}
unsupported!(
    fmi3EnterEventMode,
    fmi3GetFloat32,
    fmi3GetInt8,
    fmi3GetUInt8,
    fmi3GetInt16,
    fmi3GetUInt16,
    fmi3GetInt32,
    fmi3GetUInt32,
    fmi3GetInt64,
    fmi3GetUInt64,
    fmi3GetBoolean,
    fmi3GetString,
    fmi3GetBinary,
    fmi3GetClock,
    fmi3SetFloat32,
    fmi3SetInt8,
    fmi3SetUInt8,
    fmi3SetInt16,
    fmi3SetUInt16,
    fmi3SetInt32,
    fmi3SetUInt32,
    fmi3SetInt64,
    fmi3SetUInt64,
    fmi3SetBoolean,
    fmi3SetString,
    fmi3SetBinary,
    fmi3SetClock,
    fmi3GetNumberOfVariableDependencies,
    fmi3GetVariableDependencies,
    fmi3GetFMUState,
    fmi3SetFMUState,
    fmi3FreeFMUState,
    fmi3SerializedFMUStateSize,
    fmi3SerializeFMUState,
    fmi3DeserializeFMUState,
    fmi3GetDirectionalDerivative,
    fmi3GetAdjointDerivative,
    fmi3EnterConfigurationMode,
    fmi3ExitConfigurationMode,
    fmi3GetIntervalDecimal,
    fmi3GetIntervalFraction,
    fmi3GetShiftDecimal,
    fmi3GetShiftFraction,
    fmi3SetIntervalDecimal,
    fmi3SetIntervalFraction,
    fmi3SetShiftDecimal,
    fmi3SetShiftFraction,
    fmi3EvaluateDiscreteStates,
    fmi3UpdateDiscreteStates,
    fmi3EnterContinuousTimeMode,
    fmi3CompletedIntegratorStep,
    fmi3SetTime,
    fmi3SetContinuousStates,
    fmi3GetContinuousStateDerivatives,
    fmi3GetEventIndicators,
    fmi3GetContinuousStates,
    fmi3GetNominalsOfContinuousStates,
    fmi3GetNumberOfEventIndicators,
    fmi3GetNumberOfContinuousStates,
    fmi3EnterStepMode,
    fmi3GetOutputDerivatives,
    fmi3ActivateModelPartition
);
