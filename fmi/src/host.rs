//! An FMI 3.0 co-simulation FMU loaded into this process and stepped: the
//! archive extracted into a directory of its own, its library opened with
//! `dlopen`, one instance, its messages kept for the errors.

use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use crate::archive::{ExtractError, extract};
use crate::description::{DescriptionError, ModelDescription};

/// The FMI platform tuple of this build.
pub const PLATFORM: &str = "x86_64-linux";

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
    /// Model exchange only.
    #[error("the FMU offers no co-simulation interface (model exchange FMUs are not supported yet)")]
    NoCoSimulation,
    /// No library for this platform.
    #[error("no binary for {PLATFORM} (binaries/{PLATFORM}/{identifier}.so); it has: {has}")]
    NoBinary {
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

/// The FMI 3.0 functions cosim calls (fmi3FunctionTypes.h).
struct Functions {
    instantiate: InstantiateCoSimulation,
    free: FreeInstance,
    enter_initialization: EnterInitializationMode,
    exit_initialization: InstanceCall,
    terminate: InstanceCall,
    set_float64: SetFloat64,
    get_float64: GetFloat64,
    do_step: DoStep,
}

/// A loaded co-simulation FMU with one instance.
pub struct Fmu {
    file: String,
    description: ModelDescription,
    dir: PathBuf,
    library: *mut c_void,
    f: Functions,
    instance: Instance,
    initialized: bool,
    log: Box<Mutex<Vec<String>>>,
}

// SAFETY: an FMU instance is called by one thread at a time (`&mut self`);
// FMI ties an instance to no thread.
unsafe impl Send for Fmu {}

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

fn status_name(s: Status) -> &'static str {
    match s {
        0 => "fmi3OK",
        1 => "fmi3Warning",
        2 => "fmi3Discard",
        3 => "fmi3Error",
        4 => "fmi3Fatal",
        _ => "an unknown status",
    }
}

static NEXT_DIR: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

impl Fmu {
    /// Loads the FMU `path`: extracts it into `$TMPDIR/cosim-fmu-<pid>-<n>-<file stem>`
    /// (removed when the FMU is dropped or refused), opens its library and
    /// instantiates it.
    pub fn load(path: &Path) -> Result<Fmu, FmuError> {
        let file = path.display().to_string();
        let err = |kind: FmuErrorKind| FmuError { file: file.clone(), kind };
        let bytes = std::fs::read(path).map_err(|e| err(FmuErrorKind::Read(e)))?;
        let n = NEXT_DIR.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let stem = path.file_stem().map_or("fmu".into(), |s| s.to_string_lossy().into_owned());
        let dir = std::env::temp_dir().join(format!("cosim-fmu-{}-{n}-{stem}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let loaded = Self::open(&file, &bytes, &dir);
        if loaded.is_err() {
            let _ = std::fs::remove_dir_all(&dir);
        }
        loaded.map_err(err)
    }

    fn open(file: &str, bytes: &[u8], dir: &Path) -> Result<Fmu, FmuErrorKind> {
        extract(bytes, dir)?;
        let xml = std::fs::read_to_string(dir.join("modelDescription.xml")).map_err(|_| FmuErrorKind::NoDescription)?;
        let description = ModelDescription::parse(&xml)?;
        let identifier = description.co_simulation.clone().ok_or(FmuErrorKind::NoCoSimulation)?;
        let so = dir.join("binaries").join(PLATFORM).join(format!("{identifier}.so"));
        if !so.is_file() {
            let mut has: Vec<String> = std::fs::read_dir(dir.join("binaries"))
                .map(|d| d.flatten().map(|e| e.file_name().to_string_lossy().into_owned()).collect())
                .unwrap_or_default();
            has.sort();
            let has = if has.is_empty() { "no binaries at all".to_string() } else { has.join(", ") };
            return Err(FmuErrorKind::NoBinary { identifier, has });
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
        let functions = (|| {
            // SAFETY: each symbol is the FMI 3.0 function of that name, of the type fmi3FunctionTypes.h gives it.
            unsafe {
                Ok(Functions {
                    instantiate: std::mem::transmute::<*mut c_void, InstantiateCoSimulation>(symbol(c"fmi3InstantiateCoSimulation")?),
                    free: std::mem::transmute::<*mut c_void, FreeInstance>(symbol(c"fmi3FreeInstance")?),
                    enter_initialization: std::mem::transmute::<*mut c_void, EnterInitializationMode>(symbol(
                        c"fmi3EnterInitializationMode",
                    )?),
                    exit_initialization: std::mem::transmute::<*mut c_void, InstanceCall>(symbol(c"fmi3ExitInitializationMode")?),
                    terminate: std::mem::transmute::<*mut c_void, InstanceCall>(symbol(c"fmi3Terminate")?),
                    set_float64: std::mem::transmute::<*mut c_void, SetFloat64>(symbol(c"fmi3SetFloat64")?),
                    get_float64: std::mem::transmute::<*mut c_void, GetFloat64>(symbol(c"fmi3GetFloat64")?),
                    do_step: std::mem::transmute::<*mut c_void, DoStep>(symbol(c"fmi3DoStep")?),
                })
            }
        })();
        let f = match functions {
            Ok(f) => f,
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
            f,
            instance: std::ptr::null_mut(),
            initialized: false,
            log: Box::new(Mutex::new(Vec::new())),
        };
        let resources = format!("{}/", dir.join("resources").display());
        let (name, token, resources) = (
            CString::new("cosim").unwrap_or_default(),
            CString::new(fmu.description.instantiation_token.clone()).unwrap_or_default(),
            CString::new(resources).unwrap_or_default(),
        );
        let env = &*fmu.log as *const Mutex<Vec<String>> as *mut c_void;
        // SAFETY: the FMU's instantiate with C strings that outlive the call and our log callback with its environment, which lives as long as the instance.
        fmu.instance = unsafe {
            (fmu.f.instantiate)(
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
            )
        };
        if fmu.instance.is_null() {
            return Err(FmuErrorKind::Call { function: "fmi3InstantiateCoSimulation", status: "NULL", messages: fmu.messages() });
        }
        Ok(fmu)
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
        Err(self.error(FmuErrorKind::Call { function, status: status_name(status), messages: self.messages() }))
    }

    /// Enters and leaves initialisation at `start` (s); set parameters before.
    pub fn initialize(&mut self, start: f64) -> Result<(), FmuError> {
        // SAFETY: the live instance.
        let s = unsafe { (self.f.enter_initialization)(self.instance, false, 0.0, start, false, 0.0) };
        self.check("fmi3EnterInitializationMode", s)?;
        // SAFETY: the live instance.
        let s = unsafe { (self.f.exit_initialization)(self.instance) };
        self.check("fmi3ExitInitializationMode", s)?;
        self.initialized = true;
        Ok(())
    }

    /// Sets `Float64` variables.
    pub fn set(&mut self, references: &[u32], values: &[f64]) -> Result<(), FmuError> {
        assert_eq!(references.len(), values.len());
        // SAFETY: the live instance and two arrays of the lengths given.
        let s = unsafe { (self.f.set_float64)(self.instance, references.as_ptr(), references.len(), values.as_ptr(), values.len()) };
        self.check("fmi3SetFloat64", s)
    }

    /// Reads `Float64` variables into `values`.
    pub fn get(&mut self, references: &[u32], values: &mut [f64]) -> Result<(), FmuError> {
        assert_eq!(references.len(), values.len());
        // SAFETY: the live instance and two arrays of the lengths given.
        let s = unsafe { (self.f.get_float64)(self.instance, references.as_ptr(), references.len(), values.as_mut_ptr(), values.len()) };
        self.check("fmi3GetFloat64", s)
    }

    /// One communication step from `t` by `h` (s).
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), FmuError> {
        let (mut event, mut terminate, mut early, mut last) = (false, false, false, 0.0);
        // SAFETY: the live instance and four valid out-pointers.
        let s = unsafe { (self.f.do_step)(self.instance, t, h, true, &mut event, &mut terminate, &mut early, &mut last) };
        self.check("fmi3DoStep", s)?;
        if terminate {
            return Err(self.error(FmuErrorKind::Call {
                function: "fmi3DoStep",
                status: "terminateSimulation",
                messages: self.messages(),
            }));
        }
        Ok(())
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        // SAFETY: the live instance, terminated once if initialised and freed once; then its library closed.
        unsafe {
            if self.initialized {
                (self.f.terminate)(self.instance);
            }
            (self.f.free)(self.instance);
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
