//! The FMI 2.0 functions cosim calls (fmi2FunctionTypes.h), behind the
//! same [`crate::Fmu`] as FMI 3.0's. FMI 2.0 differs where it matters
//! here: `fmi2Boolean` is an `int`, one `fmi2Instantiate` takes the
//! interface and a struct of callbacks that must outlive the instance, the
//! resource location is a `file://` URI, `fmi2SetupExperiment` precedes
//! initialisation, and the number of continuous states comes from the
//! model description.

use std::ffi::{CStr, c_char, c_int, c_void};

use crate::host::{FmuErrorKind, Interface};

pub(crate) type Instance = *mut c_void;
pub(crate) type Status = c_int;

type Logger = unsafe extern "C" fn(*mut c_void, *const c_char, Status, *const c_char, *const c_char);
type Allocate = unsafe extern "C" fn(usize, usize) -> *mut c_void;
type Free = unsafe extern "C" fn(*mut c_void);
type StepFinished = unsafe extern "C" fn(*mut c_void, Status);

/// `fmi2CallbackFunctions`.
#[repr(C)]
pub(crate) struct Callbacks {
    logger: Option<Logger>,
    allocate: Option<Allocate>,
    free: Option<Free>,
    step_finished: Option<StepFinished>,
    env: *mut c_void,
}

/// `fmi2EventInfo`.
#[repr(C)]
#[derive(Default)]
pub(crate) struct EventInfo {
    pub(crate) new_discrete_states_needed: c_int,
    pub(crate) terminate_simulation: c_int,
    pub(crate) nominals_changed: c_int,
    pub(crate) values_changed: c_int,
    pub(crate) next_event_time_defined: c_int,
    pub(crate) next_event_time: f64,
}

type Instantiate = unsafe extern "C" fn(*const c_char, c_int, *const c_char, *const c_char, *const Callbacks, c_int, c_int) -> Instance;
type InstanceCall = unsafe extern "C" fn(Instance) -> Status;
type FreeInstance = unsafe extern "C" fn(Instance);
type SetupExperiment = unsafe extern "C" fn(Instance, c_int, f64, f64, c_int, f64) -> Status;
type SetReal = unsafe extern "C" fn(Instance, *const u32, usize, *const f64) -> Status;
type GetReal = unsafe extern "C" fn(Instance, *const u32, usize, *mut f64) -> Status;
type DoStep = unsafe extern "C" fn(Instance, f64, f64, c_int) -> Status;
type NewDiscreteStates = unsafe extern "C" fn(Instance, *mut EventInfo) -> Status;
type CompletedIntegratorStep = unsafe extern "C" fn(Instance, c_int, *mut c_int, *mut c_int) -> Status;
type SetTime = unsafe extern "C" fn(Instance, f64) -> Status;
type SetArray = unsafe extern "C" fn(Instance, *const f64, usize) -> Status;
type GetArray = unsafe extern "C" fn(Instance, *mut f64, usize) -> Status;

/// The model-exchange functions.
pub(crate) struct Exchange {
    pub(crate) enter_continuous_time_mode: InstanceCall,
    pub(crate) new_discrete_states: NewDiscreteStates,
    pub(crate) completed_integrator_step: CompletedIntegratorStep,
    pub(crate) set_time: SetTime,
    pub(crate) set_continuous_states: SetArray,
    pub(crate) get_continuous_states: GetArray,
    pub(crate) get_derivatives: GetArray,
    pub(crate) get_event_indicators: GetArray,
    pub(crate) enter_event_mode: InstanceCall,
}

/// The functions of an FMI 2.0 FMU and the callbacks its instance keeps.
pub(crate) struct Api {
    pub(crate) callbacks: Box<Callbacks>,
    instantiate: Instantiate,
    pub(crate) free: FreeInstance,
    pub(crate) setup_experiment: SetupExperiment,
    pub(crate) enter_initialization: InstanceCall,
    pub(crate) exit_initialization: InstanceCall,
    pub(crate) terminate: InstanceCall,
    pub(crate) set_real: SetReal,
    pub(crate) get_real: GetReal,
    /// Co-simulation's step; none for model exchange.
    pub(crate) do_step: Option<DoStep>,
    /// Model exchange's functions; none for co-simulation.
    pub(crate) exchange: Option<Exchange>,
}

unsafe extern "C" fn allocate(n: usize, size: usize) -> *mut c_void {
    // SAFETY: calloc, as FMI 2.0 asks of allocateMemory.
    unsafe { libc::calloc(n, size) }
}

unsafe extern "C" fn free(p: *mut c_void) {
    // SAFETY: a pointer `allocate` returned, freed once by the FMU.
    unsafe { libc::free(p) }
}

impl Api {
    /// The functions of `interface`, found by `symbol`; the logger gets `env`.
    ///
    /// # Safety
    /// `symbol` returns the address of the named FMI 2.0 function.
    pub(crate) unsafe fn load(
        symbol: impl Fn(&'static CStr) -> Result<*mut c_void, FmuErrorKind>,
        interface: Interface,
        logger: Logger,
        env: *mut c_void,
    ) -> Result<Api, FmuErrorKind> {
        // SAFETY: each symbol is the FMI 2.0 function of that name, of the type fmi2FunctionTypes.h gives it.
        unsafe {
            let (do_step, exchange) = match interface {
                Interface::CoSimulation => (Some(std::mem::transmute::<*mut c_void, DoStep>(symbol(c"fmi2DoStep")?)), None),
                Interface::ModelExchange => (
                    None,
                    Some(Exchange {
                        enter_continuous_time_mode: std::mem::transmute::<*mut c_void, InstanceCall>(symbol(
                            c"fmi2EnterContinuousTimeMode",
                        )?),
                        new_discrete_states: std::mem::transmute::<*mut c_void, NewDiscreteStates>(symbol(c"fmi2NewDiscreteStates")?),
                        completed_integrator_step: std::mem::transmute::<*mut c_void, CompletedIntegratorStep>(symbol(
                            c"fmi2CompletedIntegratorStep",
                        )?),
                        set_time: std::mem::transmute::<*mut c_void, SetTime>(symbol(c"fmi2SetTime")?),
                        set_continuous_states: std::mem::transmute::<*mut c_void, SetArray>(symbol(c"fmi2SetContinuousStates")?),
                        get_continuous_states: std::mem::transmute::<*mut c_void, GetArray>(symbol(c"fmi2GetContinuousStates")?),
                        get_derivatives: std::mem::transmute::<*mut c_void, GetArray>(symbol(c"fmi2GetDerivatives")?),
                        get_event_indicators: std::mem::transmute::<*mut c_void, GetArray>(symbol(c"fmi2GetEventIndicators")?),
                        enter_event_mode: std::mem::transmute::<*mut c_void, InstanceCall>(symbol(c"fmi2EnterEventMode")?),
                    }),
                ),
            };
            Ok(Api {
                callbacks: Box::new(Callbacks {
                    logger: Some(logger),
                    allocate: Some(allocate),
                    free: Some(free),
                    step_finished: None,
                    env,
                }),
                instantiate: std::mem::transmute::<*mut c_void, Instantiate>(symbol(c"fmi2Instantiate")?),
                free: std::mem::transmute::<*mut c_void, FreeInstance>(symbol(c"fmi2FreeInstance")?),
                setup_experiment: std::mem::transmute::<*mut c_void, SetupExperiment>(symbol(c"fmi2SetupExperiment")?),
                enter_initialization: std::mem::transmute::<*mut c_void, InstanceCall>(symbol(c"fmi2EnterInitializationMode")?),
                exit_initialization: std::mem::transmute::<*mut c_void, InstanceCall>(symbol(c"fmi2ExitInitializationMode")?),
                terminate: std::mem::transmute::<*mut c_void, InstanceCall>(symbol(c"fmi2Terminate")?),
                set_real: std::mem::transmute::<*mut c_void, SetReal>(symbol(c"fmi2SetReal")?),
                get_real: std::mem::transmute::<*mut c_void, GetReal>(symbol(c"fmi2GetReal")?),
                do_step,
                exchange,
            })
        }
    }

    /// `fmi2Instantiate` of the interface loaded, with the resources at `resources` (a directory).
    pub(crate) fn instantiate(&self, name: &CStr, guid: &CStr, resources: &std::path::Path) -> Instance {
        let uri = std::ffi::CString::new(file_uri(resources)).unwrap_or_default();
        let kind = if self.exchange.is_some() { 0 } else { 1 };
        // SAFETY: C strings that outlive the call and callbacks that live as long as the instance (`self`).
        unsafe { (self.instantiate)(name.as_ptr(), kind, guid.as_ptr(), uri.as_ptr(), &*self.callbacks, 0, 0) }
    }
}

/// `file://` and the path, its bytes other than unreserved ones and `/` percent-encoded.
fn file_uri(path: &std::path::Path) -> String {
    let mut uri = String::from("file://");
    for b in path.as_os_str().as_encoded_bytes() {
        match b {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'-' | b'.' | b'_' | b'~' | b'/' => uri.push(*b as char),
            _ => uri.push_str(&format!("%{b:02X}")),
        }
    }
    uri
}
