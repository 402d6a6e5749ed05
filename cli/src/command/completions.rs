//! `cosim completions SHELL` and `cosim man`: generated from the command
//! line's own definition (clap_complete, clap_mangen).

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use crate::input::failed;

/// `cosim completions` arguments.
#[derive(clap::Args)]
pub struct Args {
    /// The shell.
    #[arg(value_enum)]
    shell: clap_complete::Shell,
}

/// `cosim man` arguments.
#[derive(clap::Args)]
pub struct ManArgs {
    /// Write cosim.1 and one cosim-VERB.1 per verb into DIR instead of
    /// printing cosim.1.
    #[arg(long, value_name = "DIR")]
    dir: Option<PathBuf>,
}

/// Prints the completion script of `shell` for `cmd`.
pub fn run(a: Args, mut cmd: clap::Command) -> ExitCode {
    clap_complete::generate(a.shell, &mut cmd, "cosim", &mut std::io::stdout());
    ExitCode::SUCCESS
}

/// The man pages of `cmd`: (file name, roff text), the top page first.
pub fn pages(cmd: clap::Command) -> std::io::Result<Vec<(String, Vec<u8>)>> {
    let mut cmd = cmd;
    cmd.build();
    let mut out = Vec::new();
    let mut top = Vec::new();
    clap_mangen::Man::new(cmd.clone()).render(&mut top)?;
    out.push(("cosim.1".to_string(), top));
    for sub in cmd.get_subcommands().filter(|s| !s.is_hide_set()) {
        // clap names are &'static str here (no "string" feature); one page
        // per verb in a process that exits right after.
        let name: &'static str = format!("cosim-{}", sub.get_name()).leak();
        let mut page = Vec::new();
        clap_mangen::Man::new(sub.clone().name(name)).render(&mut page)?;
        out.push((format!("{name}.1"), page));
    }
    Ok(out)
}

/// Runs `cosim man`.
pub fn man(a: ManArgs, cmd: clap::Command) -> ExitCode {
    let pages = match pages(cmd) {
        Ok(p) => p,
        Err(e) => return failed(e),
    };
    match a.dir {
        None => {
            let _ = std::io::stdout().write_all(&pages[0].1);
        }
        Some(dir) => {
            if let Err(e) = std::fs::create_dir_all(&dir) {
                return failed(format!("{}: {e}", dir.display()));
            }
            for (name, text) in &pages {
                if let Err(e) = std::fs::write(dir.join(name), text) {
                    return failed(format!("{}: {e}", dir.join(name).display()));
                }
            }
            println!("{} man page(s) in {}", pages.len(), dir.display());
        }
    }
    ExitCode::SUCCESS
}
