//! `cosim init`: write a complete, commented scenario to start from.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use crate::input::{bad, failed};

/// `cosim init` arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Robot: a built-in model or a URDF robot of robots/ (see --help).
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(ROBOTS.map(|r| r.name)))]
    robot: String,
    /// Control law (`kind` of `[controller]`), with its spec's default gains.
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(leaked(kinds("controller"))))]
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

/// The minimal scenario of a robot, law and observer; the rest is defaults.
/// A law with a prescribed-performance bound on e(0) starts off the
/// reference (`initial.q_offset = 0.1` on every joint).
fn minimal(r: &Robot, controller: &str, observer: &str) -> String {
    let robot = r.robot.replace("{robots}", &robots_dir().display().to_string());
    let robot = if robot.starts_with('[') { robot } else { format!("[robot]\n{robot}") };
    let command = if controller == "external" { "\ncommand = [\"target/release/custom-pd\"]" } else { "" };
    let observer_command = if observer == "external" { "\ncommand = [\"target/release/custom-fd\"]" } else { "" };
    let motion = match r.motion.split_once("[reference]") {
        Some((_, reference)) if controller == "fnn_ppcm" => format!("[initial]\nq_offset = 0.1\n\n[reference]{reference}"),
        _ => r.motion.to_string(),
    };
    format!(
        "[run]\nname = \"{}-{controller}\"\nduration = 10.0\n\n[timing]\nperiod = \"1ms\"\n\n{robot}\n\n{motion}\n\n[observer]\nkind = \"{observer}\"{observer_command}\n\n[controller]\nkind = \"{controller}\"{command}\n",
        r.name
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

/// The commented scenario `cosim init` writes.
pub fn scenario_text(robot: &str, controller: &str, observer: &str) -> Result<String, String> {
    let r = ROBOTS.iter().find(|r| r.name == robot).ok_or_else(|| format!("--robot {robot}: unknown"))?;
    let mut notes = Vec::new();
    let loaded = load_fitted(minimal(r, controller, observer), controller, &mut notes)?;
    let mut header = vec![
        format!("A {robot} robot under {controller} with the {observer} observer: written by `cosim init`."),
        "Every key is set (to its default unless chosen above) or commented out with".into(),
        "its default; docs/scenario.md gives each key's type, unit and meaning.".into(),
        "Check it with `cosim check FILE`, run it with `cosim run FILE`.".into(),
    ];
    header.extend(notes);
    Ok(analysis::scenario_init::template(&supervisor::scenario::json_schema(), &loaded.scenario, &header))
}

/// Runs `cosim init`.
pub fn run(a: Args) -> ExitCode {
    let observer = a.observer.as_deref().unwrap_or("pass_through");
    let text = match scenario_text(&a.robot, &a.controller, observer) {
        Ok(t) => t,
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
                eprintln!("wrote {}; next: cosim check {0}", p.display());
                ExitCode::SUCCESS
            }
            Err(e) => bad(format!("{}: {e}", p.display())),
        },
    }
}
