//! `cosim export-fmu`: a scenario's plant as an FMI 3.0 co-simulation FMU.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use supervisor::fmu::{MODEL_IDENTIFIER, PLATFORM, SCENARIO_FILE, URDF_FILE};

use crate::input::{bad, failed, read_opt};
use fmi::archive::Zip;

/// The FMU library's file name, beside the `cosim` executable.
const LIBRARY: &str = "libcosim_fmu.so";

/// `cosim export-fmu` arguments.
///
/// The FMU's binary is the library `libcosim_fmu.so` beside `cosim`, built
/// once by `cargo build --release -p cosim-fmu`; `COSIM_FMU_LIBRARY` names
/// another file.
#[derive(clap::Args)]
pub struct Args {
    /// Scenario file (TOML) [default: the embedded default scenario]. Its
    /// plant goes into the FMU: the robot (named, DH or URDF), the
    /// uncertainty's true model, friction, disturbance, the drive if any,
    /// the integrator and substep. Inputs `tau1` … `tauN` (N·m, held over a
    /// step), outputs `q1` … `qN`, `qd1` … `qdN`, started at the scenario's
    /// initial state; the default step is the control period, and any step
    /// of at least 1 ns is taken.
    scenario: Option<PathBuf>,
    /// Override a scenario key, as for `run`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Output file [default: <run.name>.fmu]; written to a temporary file
    /// beside it and renamed once complete.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Replace an existing output file.
    #[arg(long)]
    force: bool,
}

/// Runs `cosim export-fmu`.
pub fn run(a: Args) -> ExitCode {
    let loaded = match read_opt(a.scenario.as_ref(), &a.sets) {
        Ok(l) => l,
        Err(e) => return bad(e),
    };
    if let Some(f) = &loaded.scenario.plant.fmu {
        return bad(format!("plant.fmu: the plant is the FMU {} already: give that one to the other master", f.path.display()));
    }
    if let Some(f) = loaded.scenario.drive.as_ref().and_then(|d| d.fmu.as_ref()) {
        return bad(format!(
            "drive.fmu: the drive is the FMU {}, which an exported plant cannot carry yet: export with the built-in [drive], or none",
            f.path.display()
        ));
    }
    let out = a.out.clone().unwrap_or_else(|| PathBuf::from(format!("{}.fmu", loaded.scenario.run.name)));
    if std::fs::metadata(&out).is_ok_and(|m| m.is_dir()) {
        return bad(format!("--out {}: a directory; name the output file", out.display()));
    }
    if !a.force && std::fs::symlink_metadata(&out).is_ok() {
        return bad(format!("--out {}: the file exists; give --force to replace it", out.display()));
    }
    let library = match std::env::var_os("COSIM_FMU_LIBRARY") {
        Some(p) => PathBuf::from(p),
        None => match std::env::current_exe() {
            Ok(me) => me.with_file_name(LIBRARY),
            Err(e) => return failed(format!("cannot find this executable: {e}")),
        },
    };
    let binary = match std::fs::read(&library) {
        Ok(b) => b,
        Err(e) => {
            return failed(format!(
                "{}: {e}: the FMU's library is built beside cosim by `cargo build --release -p cosim-fmu` (or the test build)",
                library.display()
            ));
        }
    };
    let mut scenario = loaded.scenario.clone();
    let urdf = match &mut scenario.robot.urdf {
        Some(u) => match std::fs::read(&u.path) {
            Ok(text) => {
                u.path = PathBuf::from(URDF_FILE);
                Some(text)
            }
            Err(e) => return bad(format!("robot.urdf: {}: {e}", u.path.display())),
        },
        None => None,
    };
    let toml = supervisor::run::resolved_toml(&scenario);
    // The FMU reads the scenario from its resources: read it back from a
    // copy of them, so an FMU that would not instantiate is not written.
    let checked = match check_resources(&toml, urdf.as_deref()) {
        Ok(c) => c,
        Err(e) => return failed(format!("the exported scenario does not load back (a bug in cosim): {e}")),
    };
    let (loaded, q0, qd0) = checked;
    let description = supervisor::fmu::model_description(&loaded, &toml, &q0, &qd0);
    let mut zip = Zip::default();
    let mut files: Vec<(String, &[u8], bool)> = vec![
        ("modelDescription.xml".into(), description.as_bytes(), false),
        (format!("binaries/{PLATFORM}/{MODEL_IDENTIFIER}.so"), &binary, true),
        (format!("resources/{SCENARIO_FILE}"), toml.as_bytes(), false),
    ];
    if let Some(u) = &urdf {
        files.push((format!("resources/{URDF_FILE}"), u, false));
    }
    for (name, data, executable) in files {
        if let Err(e) = zip.add(&name, data, executable) {
            return failed(e);
        }
    }
    let bytes = match zip.finish() {
        Ok(b) => b,
        Err(e) => return failed(e),
    };
    if let Err(e) = supervisor::run::write_atomic(&out, &bytes) {
        return failed(format!("{}: {e}", out.display()));
    }
    let dof = loaded.dof;
    println!(
        "{}: FMI 3.0 co-simulation FMU of {}'s plant ({dof} joints: inputs tau1…tau{dof}, outputs q1…q{dof}, qd1…qd{dof}; step {} s, {} bytes)",
        out.display(),
        loaded.scenario.run.name,
        loaded.scenario.timing.period.0,
        bytes.len()
    );
    ExitCode::SUCCESS
}

type Checked = (supervisor::scenario::Loaded, Vec<f64>, Vec<f64>);

/// Loads `toml` as the FMU will, from a directory that holds it and the
/// URDF, and builds its plant; returns it with its initial state.
fn check_resources(toml: &str, urdf: Option<&[u8]>) -> Result<Checked, String> {
    let dir = std::env::temp_dir().join(format!("cosim-export-fmu-{}", std::process::id()));
    let result = (|| {
        std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
        let path: &Path = &dir.join(SCENARIO_FILE);
        std::fs::write(path, toml).map_err(|e| e.to_string())?;
        if let Some(u) = urdf {
            std::fs::write(dir.join(URDF_FILE), u).map_err(|e| e.to_string())?;
        }
        let loaded = supervisor::scenario::load(&path.display().to_string(), toml, &[]).map_err(|e| e.to_string())?;
        let (q0, qd0) = supervisor::validate::initial_state(&loaded.scenario, loaded.dof).map_err(|e| e.to_string())?;
        Ok((loaded, q0, qd0))
    })();
    let _ = std::fs::remove_dir_all(&dir);
    result
}
