//! `cosim init`: write a complete, commented scenario to start from.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use crate::input::{bad, failed};

/// `cosim init` arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Robot: a built-in model or a URDF robot of robots/ (see --help).
    #[arg(long, required_unless_present = "urdf", conflicts_with = "urdf", value_parser = clap::builder::PossibleValuesParser::new(ROBOTS.map(|r| r.name)))]
    robot: Option<String>,
    /// Robot: any URDF file (its single moving chain from the root; a
    /// branching tree needs `robot.urdf.tip_link`, named in the error),
    /// tracking a sine of 0.2 rad (or m) about the middle of each joint's
    /// limits (0 where it has none).
    #[arg(long, value_name = "FILE")]
    urdf: Option<PathBuf>,
    /// Control law (`kind` of `[controller]`), with its spec's default gains
    /// (an FMU law, `kind = "fmu"`, needs its file: write that table by hand).
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(leaked(kinds("controller").into_iter().filter(|k| k != "fmu").collect())))]
    controller: String,
    /// Velocity observer (`kind` of `[observer]`) [default: pass_through].
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(leaked(kinds("observer"))))]
    observer: Option<String>,
    /// Write the scenario to FILE instead of stdout.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Overwrite an existing --out file.
    #[arg(long)]
    force: bool,
}

/// A robot `init` knows: its `[robot]` table and a reference (and initial
/// state) it tracks well away from singularities.
pub struct Robot {
    /// `--robot` name.
    pub name: &'static str,
    /// `[robot]` keys; `{robots}` stands for the robots/ directory.
    robot: &'static str,
    /// The `[initial]` and `[reference]` tables.
    motion: &'static str,
}

/// Every robot `cosim init` writes: the built-in models and the URDF robots of robots/.
pub const ROBOTS: [Robot; 10] = [
    Robot {
        name: "planar2",
        robot: "model = \"planar2\"",
        motion: "[reference]\nkind = \"sine\"\namplitude = 1.0\nomega = 1.0\nphase = [0.0, 1.5707963267948966]",
    },
    Robot { name: "elbow3", robot: "model = \"elbow3\"", motion: "[reference]\nkind = \"cartesian_helix\"" },
    Robot {
        name: "puma560",
        robot: "model = \"puma560\"",
        motion: "[initial]\nq = [0.0, 0.0, 0.0]\n\n[reference]\nkind = \"sine\"\noffset = -1.0\namplitude = 1.0\nomega = 0.6283185307179586\nphase = 1.5707963267948966",
    },
    Robot {
        name: "srs4",
        robot: "model = \"srs4\"",
        motion: "[reference]\nkind = \"sine\"\noffset = [0.0, 0.5, 0.0, -1.2]\namplitude = [0.5, 0.3, 0.5, 0.4]\nomega = 0.5",
    },
    Robot {
        name: "exo3",
        robot: "model = \"exo3\"",
        motion: "[reference]\nkind = \"exponential\"\noffset = [1.25, 1.25, 1.0]\nrates = [1.0, 4.0]\ncoef = [[-1.4, 1.0, -1.4], [0.35, -0.25, 0.35]]",
    },
    Robot {
        name: "chain",
        robot: "model = \"chain\"\n\n[robot.chain]\nlink = [{ a = 0.5, mass = 2.0, com = [-0.25, 0.0, 0.0], inertia = [0.05, 0.05, 0.1, 0.0, 0.0, 0.0] }]",
        motion: "[initial]\nq = [0.3]\n\n[reference]\nkind = \"sine\"\namplitude = 0.2\nomega = 3.0",
    },
    Robot {
        name: "ur5",
        robot: "urdf = \"{robots}/ur5/ur5_robot.urdf\"",
        motion: "[reference]\nkind = \"sine\"\noffset = [0.0, -1.2, 1.5, -1.8, -1.57, 0.0]\namplitude = 0.2\nomega = [1.0, 1.2, 1.4, 1.6, 1.8, 2.0]",
    },
    Robot {
        name: "panda",
        robot: "[robot.urdf]\npath = \"{robots}/panda/panda.urdf\"\ntip_link = \"panda_hand\"\nlocked = { panda_finger_joint1 = 0.02, panda_finger_joint2 = 0.02 }",
        motion: "[reference]\nkind = \"sine\"\noffset = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]\namplitude = 0.3\nomega = [1.0, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6]",
    },
    Robot {
        name: "elbow3-urdf",
        robot: "urdf = \"{robots}/elbow3/elbow3.urdf\"",
        motion: "[reference]\nkind = \"sine\"\noffset = [0.0, 0.6, -1.2]\namplitude = 0.3\nomega = [1.0, 1.2, 1.4]",
    },
    Robot {
        name: "puma560-urdf",
        robot: "urdf = \"{robots}/puma560/puma560.urdf\"",
        motion: "[reference]\nkind = \"sine\"\noffset = -1.0\namplitude = 1.0\nomega = 0.6283185307179586\nphase = 1.5707963267948966",
    },
];

/// The `kind` values of the tagged table `table` (from the schema).
pub fn kinds(table: &str) -> Vec<String> {
    let root = supervisor::scenario::json_schema();
    let def = match table {
        "controller" => "ControllerSpec",
        _ => "ObserverSpec",
    };
    root["definitions"][def]["oneOf"]
        .as_array()
        .map(|a| a.iter().filter_map(|k| k["properties"]["kind"]["const"].as_str().map(String::from)).collect())
        .unwrap_or_default()
}

/// `v` as `'static` strings, as clap's possible values want them (parsed once).
fn leaked(v: Vec<String>) -> Vec<&'static str> {
    v.into_iter().map(|s| &*Box::leak(s.into_boxed_str())).collect()
}

/// The robots/ directory: ./robots when it holds the URDFs, else the repository's.
fn robots_dir() -> PathBuf {
    let here = Path::new("robots");
    let dir = if here.join("ur5").is_dir() { here.to_path_buf() } else { Path::new(env!("CARGO_MANIFEST_DIR")).join("../robots") };
    dir.canonicalize().unwrap_or(dir)
}

/// The `[robot]` keys and motion of any URDF file: its path, made
/// absolute, and a sine of amplitude 0.2 (rad or m, at most a quarter of
/// the joint's range) about the middle of each joint's position limits (0
/// where it has none) at 1 rad/s.
fn urdf_robot(file: &Path) -> Result<(String, String), String> {
    let path = plant::config::absolute_in(&std::env::current_dir().unwrap_or_default(), file);
    let spec = plant::urdf::UrdfSpec { path: path.clone(), ..Default::default() };
    let chain = spec.chain().map_err(|e| format!("--urdf {}: {e}", file.display()))?;
    let (offset, amplitude): (Vec<f64>, Vec<f64>) =
        chain.limits().iter().map(|l| l.position.map_or((0.0, 0.2), |(lo, hi)| ((lo + hi) / 2.0, (0.25 * (hi - lo)).min(0.2)))).unzip();
    let robot = format!("urdf = {:?}", path.display().to_string());
    let motion = format!("[reference]\nkind = \"sine\"\noffset = {offset:?}\namplitude = {amplitude:?}\nomega = 1.0");
    Ok((robot, motion))
}

/// The minimal scenario of a robot (`[robot]` keys, `[initial]` and
/// `[reference]` tables), law and observer; the rest is defaults. A law
/// with a prescribed-performance bound on e(0) starts off the reference
/// (`initial.q_offset = 0.1` on every joint).
fn minimal(name: &str, robot: &str, motion: &str, controller: &str, observer: &str) -> String {
    let robot = robot.replace("{robots}", &robots_dir().display().to_string());
    let robot = if robot.starts_with('[') { robot } else { format!("[robot]\n{robot}") };
    let command = if controller == "external" { "\ncommand = [\"target/release/custom-pd\"]" } else { "" };
    let observer_command = if observer == "external" { "\ncommand = [\"target/release/custom-fd\"]" } else { "" };
    let motion = match motion.split_once("[reference]") {
        Some((_, reference)) if controller == "fnn_ppcm" => format!("[initial]\nq_offset = 0.1\n\n[reference]{reference}"),
        _ => motion.to_string(),
    };
    let run_name = format!("{name}-{controller}");
    format!(
        "[run]\nname = {run_name:?}\nduration = 10.0\n\n[timing]\nperiod = \"1ms\"\n\n{robot}\n\n{motion}\n\n[observer]\nkind = \"{observer}\"{observer_command}\n\n[controller]\nkind = \"{controller}\"{command}\n"
    )
}

/// Loads `text` (whose last table is `[controller]` of law `kind`); a
/// per-joint default gain given for the spec's robot, whose joint count
/// differs, is set to its largest value on every joint (noted in `notes`).
fn load_fitted(mut text: String, kind: &str, notes: &mut Vec<String>) -> Result<supervisor::scenario::Loaded, String> {
    let defaults = match toml::from_str::<controller::ControllerSpec>(&format!("kind = {kind:?}")) {
        Ok(d) => toml::Value::try_from(&d).map_err(|e| e.to_string())?,
        Err(_) => toml::Value::Table(toml::Table::new()),
    };
    loop {
        let e = match supervisor::scenario::load("<cosim init>", &text, &[]) {
            Ok(l) => return Ok(l),
            Err(e) => e,
        };
        let key = e.error.path.strip_prefix("controller.").filter(|_| e.error.message.contains("values but the robot has"));
        let values: Vec<f64> = key
            .and_then(|k| defaults.get(k))
            .and_then(toml::Value::as_array)
            .map(|a| a.iter().filter_map(toml::Value::as_float).collect())
            .unwrap_or_default();
        let (Some(key), Some(max)) = (key, values.iter().copied().reduce(f64::max)) else { return Err(e.to_string()) };
        if text.contains(&format!("\n{key} = ")) {
            return Err(e.to_string());
        }
        notes.push(format!(
            "controller.{key}: the spec's default {values:?} is for a {}-joint robot; {max:?} on every joint here.",
            values.len()
        ));
        text.push_str(&format!("{key} = {max:?}\n"));
    }
}

/// Which robot `cosim init` writes.
pub enum RobotChoice<'a> {
    /// A robot of [`ROBOTS`], by name.
    Named(&'a str),
    /// A URDF file.
    Urdf(&'a Path),
}

/// The commented scenario `cosim init` writes.
pub fn scenario_text(robot: RobotChoice, controller: &str, observer: &str) -> Result<String, String> {
    let (robot, keys, motion) = match robot {
        RobotChoice::Named(name) => {
            let r = ROBOTS.iter().find(|r| r.name == name).ok_or_else(|| format!("--robot {name}: unknown"))?;
            (name.to_string(), r.robot.to_string(), r.motion.to_string())
        }
        RobotChoice::Urdf(file) => {
            let (keys, motion) = urdf_robot(file)?;
            let stem = file.file_stem().map_or("urdf".into(), |s| s.to_string_lossy().into_owned());
            (stem, keys, motion)
        }
    };
    let mut notes = Vec::new();
    let loaded = load_fitted(minimal(&robot, &keys, &motion, controller, observer), controller, &mut notes)?;
    let mut header = vec![
        format!("A {robot} robot under {controller} with the {observer} observer: written by `cosim init`."),
        "Every key is set (to its default unless chosen above) or commented out with".into(),
        "its default; docs/scenario.md gives each key's type, unit and meaning.".into(),
        "Check it with `cosim check FILE`, run it with `cosim run FILE`.".into(),
    ];
    header.extend(notes);
    Ok(analysis::scenario_init::template(&supervisor::scenario::json_schema(), &loaded.scenario, &absent(&loaded), &header))
}

fn toml_of<T: serde::Serialize + ?Sized>(v: &T) -> Option<toml::Value> {
    toml::Value::try_from(v).ok()
}

/// The effective values of the keys without a schema default that the
/// scenario leaves out, so that their commented lines are valid when
/// uncommented: the substep is the period, the metrics window ends with
/// the run, q(0) is the reference's (`q_offset`, its alternative, is left
/// out, or `q` when `q_offset` is set), a URDF chain's base, tip and
/// gravity are the ones in use, and a DH link's `locked` and a DH table
/// the model does not need are left out.
fn absent(loaded: &supervisor::scenario::Loaded) -> analysis::scenario_init::Absent {
    let s = &loaded.scenario;
    let mut a = analysis::scenario_init::Absent::new();
    a.insert("timing.substep".into(), toml_of(&s.timing.period));
    a.insert("metrics.window_end".into(), Some(toml::Value::Float(s.run.duration.0)));
    // Locking a link of a DH table removes its joint: an option, not a default;
    // so is a DH table replacing a closed form's (puma560, srs4).
    a.insert("robot.chain.link.locked".into(), None);
    a.insert("robot.chain".into(), None);
    if s.initial.q_offset.is_some() {
        a.insert("initial.q".into(), None);
    } else {
        a.insert("initial.q_offset".into(), None);
        let q0 = supervisor::validate::initial_state(s, loaded.dof).map(|(q, _)| q).unwrap_or_default();
        a.insert("initial.q".into(), toml_of(&q0));
    }
    if let Some(u) = &loaded.urdf {
        a.insert("robot.urdf.base_link".into(), Some(u.base_link.clone().into()));
        a.insert("robot.urdf.tip_link".into(), Some(u.tip_link.clone().into()));
        a.insert("robot.urdf.gravity".into(), toml_of(&plant::urdf::DEFAULT_GRAVITY));
    }
    a
}

/// Runs `cosim init`.
pub fn run(a: Args) -> ExitCode {
    let observer = a.observer.as_deref().unwrap_or("pass_through");
    let robot = match (&a.robot, &a.urdf) {
        (_, Some(file)) => RobotChoice::Urdf(file),
        (Some(name), None) => RobotChoice::Named(name),
        (None, None) => unreachable!("clap requires --robot or --urdf"),
    };
    let text = match scenario_text(robot, &a.controller, observer) {
        Ok(t) => t,
        // A user's URDF is input; a built-in robot that does not load is cosim's fault.
        Err(e) if a.urdf.is_some() => return bad(format!("cannot write the scenario: {e}")),
        Err(e) => return failed(format!("cannot write the scenario: {e}")),
    };
    match &a.out {
        None => {
            // A full disk or a closed pipe is an error, not a scenario lost in silence.
            let mut out = std::io::stdout().lock();
            match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => failed(format!("cannot write the scenario to standard output: {e}")),
            }
        }
        Some(p) if p.exists() && !a.force => bad(format!("{} exists (use --force to overwrite)", p.display())),
        Some(p) => match std::fs::write(p, text) {
            Ok(()) => {
                eprintln!("wrote {}; next: {} check {0}", p.display(), crate::input::invocation());
                ExitCode::SUCCESS
            }
            Err(e) => bad(format!("{}: {e}", p.display())),
        },
    }
}
