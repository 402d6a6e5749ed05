//! `cosim schema`: the JSON Schema of a scenario file (for editors: taplo,
//! Even Better TOML), or with `--markdown` the scenario reference
//! docs/scenario.md generated from it.

use std::process::ExitCode;

/// `cosim schema` arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Print the scenario reference (Markdown) instead of the JSON Schema.
    #[arg(long)]
    markdown: bool,
}

/// Runs `cosim schema`.
pub fn run(a: Args) -> ExitCode {
    let schema = supervisor::scenario::json_schema();
    if a.markdown {
        print!("{}", analysis::scenario_doc::markdown(&schema));
    } else {
        println!("{}", serde_json::to_string_pretty(&schema).expect("a JSON value prints"));
    }
    ExitCode::SUCCESS
}
