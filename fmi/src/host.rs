//! An FMI 2.0 or 3.0 FMU loaded into this process: the archive extracted into a
//! directory of its own, its library opened with `dlopen`, one instance of
//! its co-simulation interface (stepped by [`Fmu::do_step`]) or of its
//! model-exchange interface (its states and derivatives given to the
//! caller's integrator), its messages kept for the errors.

use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use crate::archive::{ExtractError, extract};
use crate::description::{DescriptionError, ModelDescription};

/// The FMI 3.0 platform tuple of this build.
pub const PLATFORM: &str = "x86_64-linux";

/// FMI 2.0's name for it.
pub const PLATFORM2: &str = "linux64";

/// Why an FMU could not be loaded or called; names the file.
#[derive(Debug, thiserror::Error)]
#[error("{file}: {kind}")]
pub struct FmuError {
    /// The FMU file.
    pub file: String,
    /// What is wrong.
    pub kind: FmuErrorKind,
}

/// What is wrong with an FMU.
#[derive(Debug, thiserror::Error)]
pub enum FmuErrorKind {
    /// The file cannot be read.
    #[error("{0}")]
    Read(std::io::Error),
    /// The archive.
    #[error(transparent)]
    Archive(#[from] ExtractError),
    /// No model description in it.
    #[error("no modelDescription.xml in the archive")]
    NoDescription,
    /// The model description.
    #[error(transparent)]
    Description(#[from] DescriptionError),
    /// No co-simulation interface where one is needed.
    #[error("the FMU offers no co-simulation interface")]
    NoCoSimulation,
    /// No model-exchange interface where one is asked for.
    #[error("the FMU offers no model-exchange interface")]
    NoModelExchange,
    /// A model-exchange call on a co-simulation instance, or the reverse.
    #[error("{0} is not a function of the interface this FMU was instantiated with")]
    WrongInterface(&'static str),
    /// Events the model-exchange master cannot get past (discrete states
    /// that do not settle, events without end).
    #[error("{0}")]
    Event(String),
    /// No library for this platform.
    #[error("no binary for {platform} (binaries/{platform}/{identifier}.so); it has: {has}")]
    NoBinary {
        /// The platform's name in the FMU's FMI version.
        platform: &'static str,
        /// The model identifier.
        identifier: String,
        /// The platforms it has.
        has: String,
    },
    /// `dlopen` or `dlsym` failed.
    #[error("{0}")]
    Library(String),
    /// A variable the caller needs.
    #[error("no Float64 variable {0}")]
    NoVariable(String),
    /// An FMI call returned an error.
    #[error("{function} returned {status}{messages}")]
    Call {
        /// The function.
        function: &'static str,
        /// `fmi3Error`, `fmi3Fatal`, ….
        status: &'static str,
        /// What the FMU logged, if anything.
        messages: String,
    },
}

type Instance = *mut c_void;
type Status = c_int;
type LogMessage = unsafe extern "C" fn(env: *mut c_void, status: Status, category: *const c_char, message: *const c_char);

type InstantiateModelExchange =
    unsafe extern "C" fn(*const c_char, *const c_char, *const c_char, bool, bool, *mut c_void, Option<LogMessage>) -> Instance;
type InstantiateCoSimulation = unsafe extern "C" fn(
    *const c_char,
    *const c_char,
    *const c_char,
    bool,
    bool,
    bool,
    bool,
    *const u32,
    usize,
    *mut c_void,
    Option<LogMessage>,
    *mut c_void,
) -> Instance;
type FreeInstance = unsafe extern "C" fn(Instance);
type EnterInitializationMode = unsafe extern "C" fn(Instance, bool, f64, f64, bool, f64) -> Status;
type InstanceCall = unsafe extern "C" fn(Instance) -> Status;
type SetFloat64 = unsafe extern "C" fn(Instance, *const u32, usize, *const f64, usize) -> Status;
type GetFloat64 = unsafe extern "C" fn(Instance, *const u32, usize, *mut f64, usize) -> Status;
type DoStep = unsafe extern "C" fn(Instance, f64, f64, bool, *mut bool, *mut bool, *mut bool, *mut f64) -> Status;
type UpdateDiscreteStates = unsafe extern "C" fn(Instance, *mut bool, *mut bool, *mut bool, *mut bool, *mut bool, *mut f64) -> Status;
type CompletedIntegratorStep = unsafe extern "C" fn(Instance, bool, *mut bool, *mut bool) -> Status;
type SetTime = unsafe extern "C" fn(Instance, f64) -> Status;
type SetArray = unsafe extern "C" fn(Instance, *const f64, usize) -> Status;
type GetArray = unsafe extern "C" fn(Instance, *mut f64, usize) -> Status;
type GetCount = unsafe extern "C" fn(Instance, *mut usize) -> Status;

/// Which of its interfaces an FMU is instantiated with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interface {
    /// The FMU steps itself ([`Fmu::do_step`]).
    CoSimulation,
    /// The caller integrates the FMU's continuous states.
    ModelExchange,
}

/// The FMI 3.0 functions cosim calls of either interface (fmi3FunctionTypes.h).
struct Functions {
    free: FreeInstance,
    enter_initialization: EnterInitializationMode,
    exit_initialization: InstanceCall,
    terminate: InstanceCall,
    set_float64: SetFloat64,
    get_float64: GetFloat64,
}

/// The functions of the interface instantiated.
enum Calls {
    CoSimulation { instantiate: InstantiateCoSimulation, do_step: DoStep },
    ModelExchange(Box<ExchangeCalls>),
}

/// The functions of an FMU's version and interface.
enum Api {
    /// FMI 3.0's functions of both interfaces, and those of the one instantiated.
    Three { f: Functions, calls: Calls },
    /// An FMI 2.0 FMU's, of either interface.
    Two(Box<crate::fmi2::Api>),
}

/// The model-exchange functions cosim calls.
struct ExchangeCalls {
    instantiate: InstantiateModelExchange,
    update_discrete_states: UpdateDiscreteStates,
    enter_continuous_time_mode: InstanceCall,
    completed_integrator_step: CompletedIntegratorStep,
    set_time: SetTime,
    set_continuous_states: SetArray,
    get_continuous_states: GetArray,
    get_derivatives: GetArray,
    number_of_continuous_states: GetCount,
    number_of_event_indicators: GetCount,
    get_event_indicators: GetArray,
    enter_event_mode: InstanceCall,
}

/// A loaded FMU with one instance.
pub struct Fmu {
    file: String,
    description: ModelDescription,
    dir: PathBuf,
    library: *mut c_void,
    api: Api,
    instance: Instance,
    initialized: bool,
    /// The time event a model-exchange instance asked for last, if any (s).
    next_time_event: Option<f64>,
    log: Box<Mutex<Vec<String>>>,
}

// SAFETY: an FMU instance is called by one thread at a time (`&mut self`);
// FMI ties an instance to no thread.
unsafe impl Send for Fmu {}

/// FMI 2.0's logger is variadic: the message is kept as given, unformatted
/// (the Reference FMUs' framework formats it before the call).
unsafe extern "C" fn keep_message2(
    env: *mut c_void,
    _instance: *const c_char,
    status: Status,
    category: *const c_char,
    message: *const c_char,
) {
    // SAFETY: as keep_message's.
    unsafe { keep_message(env, status, category, message) }
}

unsafe extern "C" fn keep_message(env: *mut c_void, status: Status, _category: *const c_char, message: *const c_char) {
    if env.is_null() || message.is_null() || status < 1 {
        return;
    }
    // SAFETY: `env` is the `Mutex` this module passed to instantiate; the message a C string of the FMU's.
    let (log, text) = unsafe { (&*(env as *const Mutex<Vec<String>>), CStr::from_ptr(message).to_string_lossy().into_owned()) };
    if let Ok(mut l) = log.lock() {
        l.push(text);
    }
}

/// The status `s` as the FMI version of `function` names it.
fn status_name(function: &str, s: Status) -> &'static str {
    let names = if function.starts_with("fmi2") {
        ["fmi2OK", "fmi2Warning", "fmi2Discard", "fmi2Error", "fmi2Fatal", "fmi2Pending"]
    } else {
        ["fmi3OK", "fmi3Warning", "fmi3Discard", "fmi3Error", "fmi3Fatal", "an unknown status"]
    };
    usize::try_from(s).ok().and_then(|i| names.get(i)).copied().unwrap_or("an unknown status")
}

static NEXT_DIR: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

impl Fmu {
    /// Loads the FMU `path` and instantiates its co-simulation interface.
    pub fn load(path: &Path) -> Result<Fmu, FmuError> {
        Self::load_with(path, Some(Interface::CoSimulation))
    }

    /// Loads the FMU `path`: extracts it into `$TMPDIR/cosim-fmu-<pid>-<n>-<file stem>`
    /// (removed when the FMU is dropped or refused), opens its library and
    /// instantiates `interface`; `None`: co-simulation if the FMU offers it,
    /// else model exchange.
    pub fn load_with(path: &Path, interface: Option<Interface>) -> Result<Fmu, FmuError> {
        let file = path.display().to_string();
        let err = |kind: FmuErrorKind| FmuError { file: file.clone(), kind };
        let bytes = std::fs::read(path).map_err(|e| err(FmuErrorKind::Read(e)))?;
        let n = NEXT_DIR.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let stem = path.file_stem().map_or("fmu".into(), |s| s.to_string_lossy().into_owned());
        let dir = std::env::temp_dir().join(format!("cosim-fmu-{}-{n}-{stem}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let loaded = Self::open(&file, &bytes, &dir, interface);
        if loaded.is_err() {
            let _ = std::fs::remove_dir_all(&dir);
        }
        loaded.map_err(err)
    }

    fn open(file: &str, bytes: &[u8], dir: &Path, interface: Option<Interface>) -> Result<Fmu, FmuErrorKind> {
        extract(bytes, dir)?;
        let xml = std::fs::read_to_string(dir.join("modelDescription.xml")).map_err(|_| FmuErrorKind::NoDescription)?;
        let description = ModelDescription::parse(&xml)?;
        let interface = interface.unwrap_or(match description.co_simulation {
            None if description.model_exchange.is_some() => Interface::ModelExchange,
            _ => Interface::CoSimulation,
        });
        let identifier = match interface {
            Interface::CoSimulation => description.co_simulation.clone().ok_or(FmuErrorKind::NoCoSimulation)?,
            Interface::ModelExchange => description.model_exchange.clone().ok_or(FmuErrorKind::NoModelExchange)?,
        };
        let platform = if description.is_fmi2() { PLATFORM2 } else { PLATFORM };
        let so = dir.join("binaries").join(platform).join(format!("{identifier}.so"));
        if !so.is_file() {
            let mut has: Vec<String> = std::fs::read_dir(dir.join("binaries"))
                .map(|d| d.flatten().map(|e| e.file_name().to_string_lossy().into_owned()).collect())
                .unwrap_or_default();
            has.sort();
            let has = if has.is_empty() { "no binaries at all".to_string() } else { has.join(", ") };
            return Err(FmuErrorKind::NoBinary { platform, identifier, has });
        }
        let c_path = CString::new(so.as_os_str().as_encoded_bytes()).map_err(|_| FmuErrorKind::Library("a NUL in the path".into()))?;
        // SAFETY: dlopen of a path; the library's initialisers run, as loading any FMU does.
        let library = unsafe { libc::dlopen(c_path.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL) };
        if library.is_null() {
            return Err(FmuErrorKind::Library(format!("cannot load {}: {}", so.display(), dl_error())));
        }
        let symbol = |name: &'static CStr| {
            // SAFETY: dlsym on the handle dlopen returned.
            let p = unsafe { libc::dlsym(library, name.as_ptr()) };
            if p.is_null() { Err(FmuErrorKind::Library(format!("{identifier}.so lacks {}", name.to_string_lossy()))) } else { Ok(p) }
        };
        let log = Box::new(Mutex::new(Vec::new()));
        let env = &*log as *const Mutex<Vec<String>> as *mut c_void;
        let functions = (|| {
            if description.is_fmi2() {
                // SAFETY: `symbol` finds the named functions in the FMU's library.
                let api = unsafe { crate::fmi2::Api::load(symbol, interface, keep_message2, env)? };
                return Ok(Api::Two(Box::new(api)));
            }
            // SAFETY: each symbol is the FMI 3.0 function of that name, of the type fmi3FunctionTypes.h gives it.
            unsafe {
                let f = Functions {
                    free: std::mem::transmute::<*mut c_void, FreeInstance>(symbol(c"fmi3FreeInstance")?),
                    enter_initialization: std::mem::transmute::<*mut c_void, EnterInitializationMode>(symbol(
                        c"fmi3EnterInitializationMode",
                    )?),
                    exit_initialization: std::mem::transmute::<*mut c_void, InstanceCall>(symbol(c"fmi3ExitInitializationMode")?),
                    terminate: std::mem::transmute::<*mut c_void, InstanceCall>(symbol(c"fmi3Terminate")?),
                    set_float64: std::mem::transmute::<*mut c_void, SetFloat64>(symbol(c"fmi3SetFloat64")?),
                    get_float64: std::mem::transmute::<*mut c_void, GetFloat64>(symbol(c"fmi3GetFloat64")?),
                };
                let calls = match interface {
                    Interface::CoSimulation => Calls::CoSimulation {
                        instantiate: std::mem::transmute::<*mut c_void, InstantiateCoSimulation>(symbol(c"fmi3InstantiateCoSimulation")?),
                        do_step: std::mem::transmute::<*mut c_void, DoStep>(symbol(c"fmi3DoStep")?),
                    },
                    Interface::ModelExchange => Calls::ModelExchange(Box::new(ExchangeCalls {
                        instantiate: std::mem::transmute::<*mut c_void, InstantiateModelExchange>(symbol(c"fmi3InstantiateModelExchange")?),
                        update_discrete_states: std::mem::transmute::<*mut c_void, UpdateDiscreteStates>(symbol(
                            c"fmi3UpdateDiscreteStates",
                        )?),
                        enter_continuous_time_mode: std::mem::transmute::<*mut c_void, InstanceCall>(symbol(
                            c"fmi3EnterContinuousTimeMode",
                        )?),
                        completed_integrator_step: std::mem::transmute::<*mut c_void, CompletedIntegratorStep>(symbol(
                            c"fmi3CompletedIntegratorStep",
                        )?),
                        set_time: std::mem::transmute::<*mut c_void, SetTime>(symbol(c"fmi3SetTime")?),
                        set_continuous_states: std::mem::transmute::<*mut c_void, SetArray>(symbol(c"fmi3SetContinuousStates")?),
                        get_continuous_states: std::mem::transmute::<*mut c_void, GetArray>(symbol(c"fmi3GetContinuousStates")?),
                        get_derivatives: std::mem::transmute::<*mut c_void, GetArray>(symbol(c"fmi3GetContinuousStateDerivatives")?),
                        number_of_continuous_states: std::mem::transmute::<*mut c_void, GetCount>(symbol(
                            c"fmi3GetNumberOfContinuousStates",
                        )?),
                        number_of_event_indicators: std::mem::transmute::<*mut c_void, GetCount>(symbol(
                            c"fmi3GetNumberOfEventIndicators",
                        )?),
                        get_event_indicators: std::mem::transmute::<*mut c_void, GetArray>(symbol(c"fmi3GetEventIndicators")?),
                        enter_event_mode: std::mem::transmute::<*mut c_void, InstanceCall>(symbol(c"fmi3EnterEventMode")?),
                    })),
                };
                Ok(Api::Three { f, calls })
            }
        })();
        let api = match functions {
            Ok(api) => api,
            Err(e) => {
                // SAFETY: the handle dlopen returned, closed once.
                unsafe { libc::dlclose(library) };
                return Err(e);
            }
        };
        let mut fmu = Fmu {
            file: file.to_string(),
            description,
            dir: dir.to_path_buf(),
            library,
            api,
            instance: std::ptr::null_mut(),
            initialized: false,
            next_time_event: None,
            log,
        };
        let resources = format!("{}/", dir.join("resources").display());
        let (name, token, resources) = (
            CString::new("cosim").unwrap_or_default(),
            CString::new(fmu.description.instantiation_token.clone()).unwrap_or_default(),
            CString::new(resources).unwrap_or_default(),
        );
        // SAFETY: the FMU's instantiate with C strings that outlive the call and our log callback with its environment, which lives as long as the instance.
        let (instance, function) = unsafe {
            match &fmu.api {
                Api::Three { calls: Calls::CoSimulation { instantiate, .. }, .. } => (
                    instantiate(
                        name.as_ptr(),
                        token.as_ptr(),
                        resources.as_ptr(),
                        false,
                        false,
                        false,
                        false,
                        std::ptr::null(),
                        0,
                        env,
                        Some(keep_message),
                        std::ptr::null_mut(),
                    ),
                    "fmi3InstantiateCoSimulation",
                ),
                Api::Three { calls: Calls::ModelExchange(me), .. } => (
                    (me.instantiate)(name.as_ptr(), token.as_ptr(), resources.as_ptr(), false, false, env, Some(keep_message)),
                    "fmi3InstantiateModelExchange",
                ),
                Api::Two(api) => (api.instantiate(&name, &token, &fmu.dir.join("resources")), "fmi2Instantiate"),
            }
        };
        fmu.instance = instance;
        if fmu.instance.is_null() {
            return Err(FmuErrorKind::Call { function, status: "NULL", messages: fmu.messages() });
        }
        Ok(fmu)
    }

    /// The interface it was instantiated with.
    pub fn interface(&self) -> Interface {
        match &self.api {
            Api::Three { calls: Calls::CoSimulation { .. }, .. } => Interface::CoSimulation,
            Api::Three { calls: Calls::ModelExchange(_), .. } => Interface::ModelExchange,
            Api::Two(api) if api.exchange.is_some() => Interface::ModelExchange,
            Api::Two(_) => Interface::CoSimulation,
        }
    }

    /// The FMU file, as given to [`Fmu::load`].
    pub fn file(&self) -> &str {
        &self.file
    }

    /// Its model description.
    pub fn description(&self) -> &ModelDescription {
        &self.description
    }

    /// The value reference of the `Float64` variable `name`.
    pub fn reference(&self, name: &str) -> Result<u32, FmuError> {
        self.description.variable(name).map(|v| v.reference).ok_or_else(|| self.error(FmuErrorKind::NoVariable(name.to_string())))
    }

    fn messages(&self) -> String {
        let l = self.log.lock().map(|mut l| std::mem::take(&mut *l)).unwrap_or_default();
        if l.is_empty() { String::new() } else { format!(": {}", l.join("; ")) }
    }

    fn error(&self, kind: FmuErrorKind) -> FmuError {
        FmuError { file: self.file.clone(), kind }
    }

    fn check(&self, function: &'static str, status: Status) -> Result<(), FmuError> {
        if (0..=1).contains(&status) {
            return Ok(());
        }
        Err(self.error(FmuErrorKind::Call { function, status: status_name(function, status), messages: self.messages() }))
    }

    /// Enters and leaves initialisation at `start` (s); set parameters
    /// before. A model-exchange instance then settles its discrete states
    /// and enters continuous-time mode ([`Fmu::next_time_event`] tells the
    /// time event it asks for).
    pub fn initialize(&mut self, start: f64) -> Result<(), FmuError> {
        let instance = self.instance;
        match &self.api {
            Api::Two(api) => {
                let (setup, enter, exit) = (api.setup_experiment, api.enter_initialization, api.exit_initialization);
                // SAFETY: the live instance.
                let s = unsafe { setup(instance, 0, 0.0, start, 0, 0.0) };
                self.check("fmi2SetupExperiment", s)?;
                // SAFETY: the live instance.
                let s = unsafe { enter(instance) };
                self.check("fmi2EnterInitializationMode", s)?;
                // SAFETY: the live instance.
                let s = unsafe { exit(instance) };
                self.check("fmi2ExitInitializationMode", s)?;
            }
            Api::Three { f, .. } => {
                let (enter, exit) = (f.enter_initialization, f.exit_initialization);
                // SAFETY: the live instance.
                let s = unsafe { enter(instance, false, 0.0, start, false, 0.0) };
                self.check("fmi3EnterInitializationMode", s)?;
                // SAFETY: the live instance.
                let s = unsafe { exit(instance) };
                self.check("fmi3ExitInitializationMode", s)?;
            }
        }
        self.initialized = true;
        if self.interface() == Interface::ModelExchange {
            return self.settle();
        }
        Ok(())
    }

    /// In event mode: updates the discrete states until they settle, keeps
    /// the time event asked for, then enters continuous-time mode.
    fn settle(&mut self) -> Result<(), FmuError> {
        let instance = self.instance;
        for _ in 0..100 {
            let (update, s, again, terminate, timed, next) = match &self.api {
                Api::Two(api) => {
                    let me = api.exchange.as_ref().expect("model exchange");
                    let mut info = crate::fmi2::EventInfo::default();
                    // SAFETY: the live instance in event mode and a valid out-pointer.
                    let s = unsafe { (me.new_discrete_states)(instance, &mut info) };
                    let more = info.new_discrete_states_needed != 0;
                    (
                        "fmi2NewDiscreteStates",
                        s,
                        more,
                        info.terminate_simulation != 0,
                        info.next_event_time_defined != 0,
                        info.next_event_time,
                    )
                }
                Api::Three { calls: Calls::ModelExchange(me), .. } => {
                    let (mut again, mut terminate, mut nominals, mut values, mut timed, mut next) =
                        (false, false, false, false, false, 0.0);
                    // SAFETY: the live instance in event mode and six valid out-pointers.
                    let s = unsafe {
                        (me.update_discrete_states)(instance, &mut again, &mut terminate, &mut nominals, &mut values, &mut timed, &mut next)
                    };
                    ("fmi3UpdateDiscreteStates", s, again, terminate, timed, next)
                }
                Api::Three { calls: Calls::CoSimulation { .. }, .. } => {
                    return Err(self.error(FmuErrorKind::WrongInterface("fmi3UpdateDiscreteStates")));
                }
            };
            self.check(update, s)?;
            if terminate {
                return Err(self.error(FmuErrorKind::Call { function: update, status: "terminateSimulation", messages: self.messages() }));
            }
            self.next_time_event = timed.then_some(next);
            if !again {
                let (enter, name) = match self.exchange("EnterContinuousTimeMode")? {
                    Exchange::Three(me) => (me.enter_continuous_time_mode, "fmi3EnterContinuousTimeMode"),
                    Exchange::Two(me) => (me.enter_continuous_time_mode, "fmi2EnterContinuousTimeMode"),
                };
                // SAFETY: the live instance in event mode.
                let s = unsafe { enter(instance) };
                return self.check(name, s);
            }
        }
        Err(self.error(FmuErrorKind::Event("its discrete states did not settle in 100 updates of an event".into())))
    }

    fn exchange(&self, function: &'static str) -> Result<Exchange<'_>, FmuError> {
        match &self.api {
            Api::Three { calls: Calls::ModelExchange(me), .. } => Ok(Exchange::Three(me)),
            Api::Two(api) if api.exchange.is_some() => Ok(Exchange::Two(api.exchange.as_ref().expect("checked"))),
            _ => Err(self.error(FmuErrorKind::WrongInterface(function))),
        }
    }

    /// How many continuous states and event indicators it has (model
    /// exchange; FMI 2.0's from its model description).
    pub fn sizes(&mut self) -> Result<(usize, usize), FmuError> {
        let (states, indicators) = match self.exchange("fmi3GetNumberOfContinuousStates")? {
            Exchange::Two(_) => return Ok(self.description.sizes2.unwrap_or_default()),
            Exchange::Three(me) => (me.number_of_continuous_states, me.number_of_event_indicators),
        };
        let (mut nx, mut nz) = (0, 0);
        // SAFETY: the live instance and a valid out-pointer.
        let s = unsafe { states(self.instance, &mut nx) };
        self.check("fmi3GetNumberOfContinuousStates", s)?;
        // SAFETY: as above.
        let s = unsafe { indicators(self.instance, &mut nz) };
        self.check("fmi3GetNumberOfEventIndicators", s)?;
        Ok((nx, nz))
    }

    /// The time event the FMU asks for, if any (s; model exchange): as of
    /// initialisation or the last [`Fmu::event`].
    pub fn next_time_event(&self) -> Option<f64> {
        self.next_time_event
    }

    /// Reads the event indicators at the time, states and inputs set into `z` (model exchange).
    pub fn event_indicators(&mut self, z: &mut [f64]) -> Result<(), FmuError> {
        let (f, name) = match self.exchange("fmi3GetEventIndicators")? {
            Exchange::Three(me) => (me.get_event_indicators, "fmi3GetEventIndicators"),
            Exchange::Two(me) => (me.get_event_indicators, "fmi2GetEventIndicators"),
        };
        // SAFETY: the live instance and an array of the length given.
        let s = unsafe { f(self.instance, z.as_mut_ptr(), z.len()) };
        self.check(name, s)
    }

    /// An event at the time and states set (model exchange): enters event
    /// mode, updates the discrete states until they settle and returns to
    /// continuous-time mode. The states may have changed: read them again.
    pub fn event(&mut self) -> Result<(), FmuError> {
        let (f, name) = match self.exchange("fmi3EnterEventMode")? {
            Exchange::Three(me) => (me.enter_event_mode, "fmi3EnterEventMode"),
            Exchange::Two(me) => (me.enter_event_mode, "fmi2EnterEventMode"),
        };
        // SAFETY: the live instance in continuous-time mode.
        let s = unsafe { f(self.instance) };
        self.check(name, s)?;
        self.settle()
    }

    /// Sets the independent variable (model exchange).
    pub fn set_time(&mut self, t: f64) -> Result<(), FmuError> {
        let (f, name) = match self.exchange("fmi3SetTime")? {
            Exchange::Three(me) => (me.set_time, "fmi3SetTime"),
            Exchange::Two(me) => (me.set_time, "fmi2SetTime"),
        };
        // SAFETY: the live instance.
        let s = unsafe { f(self.instance, t) };
        self.check(name, s)
    }

    /// Sets the continuous states (model exchange).
    pub fn set_states(&mut self, x: &[f64]) -> Result<(), FmuError> {
        let (f, name) = match self.exchange("fmi3SetContinuousStates")? {
            Exchange::Three(me) => (me.set_continuous_states, "fmi3SetContinuousStates"),
            Exchange::Two(me) => (me.set_continuous_states, "fmi2SetContinuousStates"),
        };
        // SAFETY: the live instance and an array of the length given.
        let s = unsafe { f(self.instance, x.as_ptr(), x.len()) };
        self.check(name, s)
    }

    /// Reads the continuous states into `x` (model exchange).
    pub fn states(&mut self, x: &mut [f64]) -> Result<(), FmuError> {
        let (f, name) = match self.exchange("fmi3GetContinuousStates")? {
            Exchange::Three(me) => (me.get_continuous_states, "fmi3GetContinuousStates"),
            Exchange::Two(me) => (me.get_continuous_states, "fmi2GetContinuousStates"),
        };
        // SAFETY: the live instance and an array of the length given.
        let s = unsafe { f(self.instance, x.as_mut_ptr(), x.len()) };
        self.check(name, s)
    }

    /// Reads the states' derivatives at the time, states and inputs set into `dx` (model exchange).
    pub fn derivatives(&mut self, dx: &mut [f64]) -> Result<(), FmuError> {
        let (f, name) = match self.exchange("fmi3GetContinuousStateDerivatives")? {
            Exchange::Three(me) => (me.get_derivatives, "fmi3GetContinuousStateDerivatives"),
            Exchange::Two(me) => (me.get_derivatives, "fmi2GetDerivatives"),
        };
        // SAFETY: the live instance and an array of the length given.
        let s = unsafe { f(self.instance, dx.as_mut_ptr(), dx.len()) };
        self.check(name, s)
    }

    /// Tells the FMU an integrator step is accepted at the time and states
    /// set (model exchange); true: it asks for an event there (a step event).
    pub fn completed_integrator_step(&mut self) -> Result<bool, FmuError> {
        let (name, s, event, terminate) = match self.exchange("fmi3CompletedIntegratorStep")? {
            Exchange::Three(me) => {
                let (mut event, mut terminate) = (false, false);
                // SAFETY: the live instance and two valid out-pointers.
                let s = unsafe { (me.completed_integrator_step)(self.instance, true, &mut event, &mut terminate) };
                ("fmi3CompletedIntegratorStep", s, event, terminate)
            }
            Exchange::Two(me) => {
                let (mut event, mut terminate) = (0, 0);
                // SAFETY: as above, with FMI 2.0's int booleans.
                let s = unsafe { (me.completed_integrator_step)(self.instance, 1, &mut event, &mut terminate) };
                ("fmi2CompletedIntegratorStep", s, event != 0, terminate != 0)
            }
        };
        self.check(name, s)?;
        if terminate {
            return Err(self.error(FmuErrorKind::Call { function: name, status: "terminateSimulation", messages: self.messages() }));
        }
        Ok(event)
    }

    /// Sets `Float64` (FMI 2.0: `Real`) variables.
    pub fn set(&mut self, references: &[u32], values: &[f64]) -> Result<(), FmuError> {
        assert_eq!(references.len(), values.len());
        let (n, refs, vals) = (references.len(), references.as_ptr(), values.as_ptr());
        let (name, s) = match &self.api {
            // SAFETY: the live instance and two arrays of the lengths given.
            Api::Two(api) => ("fmi2SetReal", unsafe { (api.set_real)(self.instance, refs, n, vals) }),
            // SAFETY: as above.
            Api::Three { f, .. } => ("fmi3SetFloat64", unsafe { (f.set_float64)(self.instance, refs, n, vals, n) }),
        };
        self.check(name, s)
    }

    /// Reads `Float64` (FMI 2.0: `Real`) variables into `values`.
    pub fn get(&mut self, references: &[u32], values: &mut [f64]) -> Result<(), FmuError> {
        assert_eq!(references.len(), values.len());
        let (n, refs, vals) = (references.len(), references.as_ptr(), values.as_mut_ptr());
        let (name, s) = match &self.api {
            // SAFETY: the live instance and two arrays of the lengths given.
            Api::Two(api) => ("fmi2GetReal", unsafe { (api.get_real)(self.instance, refs, n, vals) }),
            // SAFETY: as above.
            Api::Three { f, .. } => ("fmi3GetFloat64", unsafe { (f.get_float64)(self.instance, refs, n, vals, n) }),
        };
        self.check(name, s)
    }

    /// One communication step from `t` by `h` (s) (co-simulation).
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), FmuError> {
        let (mut event, mut terminate, mut early, mut last) = (false, false, false, 0.0);
        let (name, s) = match &self.api {
            // SAFETY: the live instance and four valid out-pointers.
            Api::Three { calls: Calls::CoSimulation { do_step, .. }, .. } => {
                ("fmi3DoStep", unsafe { do_step(self.instance, t, h, true, &mut event, &mut terminate, &mut early, &mut last) })
            }
            // SAFETY: the live instance.
            Api::Two(api) if api.do_step.is_some() => ("fmi2DoStep", unsafe { (api.do_step.expect("checked"))(self.instance, t, h, 1) }),
            _ => return Err(self.error(FmuErrorKind::WrongInterface("fmi3DoStep"))),
        };
        self.check(name, s)?;
        if terminate {
            return Err(self.error(FmuErrorKind::Call { function: name, status: "terminateSimulation", messages: self.messages() }));
        }
        Ok(())
    }
}

/// The model-exchange functions of either FMI version.
enum Exchange<'a> {
    Three(&'a ExchangeCalls),
    Two(&'a crate::fmi2::Exchange),
}

impl Drop for Fmu {
    fn drop(&mut self) {
        let (terminate, free) = match &self.api {
            Api::Two(api) => (api.terminate, api.free),
            Api::Three { f, .. } => (f.terminate, f.free),
        };
        // SAFETY: the live instance, terminated once if initialised and freed once; then its library closed.
        unsafe {
            if self.initialized {
                terminate(self.instance);
            }
            if !self.instance.is_null() {
                free(self.instance);
            }
            libc::dlclose(self.library);
        }
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

fn dl_error() -> String {
    // SAFETY: dlerror returns NULL or a C string valid until the next dl call on this thread.
    let e = unsafe { libc::dlerror() };
    if e.is_null() { "unknown dlopen error".into() } else { unsafe { CStr::from_ptr(e) }.to_string_lossy().into_owned() }
}
