//! `cosim reproduce`: a paper's experiments and claims.

use std::path::PathBuf;
use std::process::ExitCode;

use analysis::reproduce::{self, PaperResult};
use clap::ValueEnum;

use crate::input::failed;

/// `cosim reproduce` arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Which paper (docs/papers/NNN.md), or all five.
    #[arg(value_enum)]
    paper: Paper,
    /// Output directory: everything is written under it, REPRODUCTION.md
    /// included.
    #[arg(long, default_value = "runs/reproduce")]
    out: PathBuf,
    /// Also write the report to FILE, e.g. the repository's
    /// REPRODUCTION.md (`cosim reproduce all --update REPRODUCTION.md`);
    /// the figures are named relative to FILE's directory.
    #[arg(long, value_name = "FILE")]
    update: Option<PathBuf>,
    /// Use the process graph instead of the in-process engine.
    #[arg(long)]
    distributed: bool,
    /// Shortened experiments (for CI): claims are evaluated, numbers differ.
    #[arg(long)]
    quick: bool,
    /// Print the results as JSON.
    #[arg(long)]
    json: bool,
}

/// A paper of docs/papers/.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Paper {
    /// FNN-PPCM on an elbow arm.
    #[value(name = "000")]
    P000,
    /// PT-NTSMC on a 4-DOF arm.
    #[value(name = "001")]
    P001,
    /// AFTSMC with a wavelet network.
    #[value(name = "002")]
    P002,
    /// CAFNTSM fault-tolerant control on a PUMA560.
    #[value(name = "003")]
    P003,
    /// Model-free adaptive control of an exoskeleton.
    #[value(name = "004")]
    P004,
    /// All five.
    All,
}

impl Paper {
    fn ids(self) -> Vec<&'static str> {
        match self {
            Paper::P000 => vec!["000"],
            Paper::P001 => vec!["001"],
            Paper::P002 => vec!["002"],
            Paper::P003 => vec!["003"],
            Paper::P004 => vec!["004"],
            Paper::All => reproduce::ids(),
        }
    }

    fn name(self) -> &'static str {
        match self {
            Paper::All => "all",
            p => p.ids()[0],
        }
    }
}

/// Runs `cosim reproduce`.
pub fn run(a: Args) -> ExitCode {
    let t0 = std::time::Instant::now();
    let mut results: Vec<PaperResult> = Vec::new();
    let ids = a.paper.ids();
    let progress = crate::progress::Progress::new("reproduce", ids.len() as u64, "papers");
    for id in ids {
        match reproduce::run_paper(id, &a.out, a.quick, a.distributed) {
            Ok(r) => results.push(r),
            Err(e) => {
                progress.finish();
                return failed(format!("docs/papers/{id}.md: {e:#}"));
            }
        }
        progress.inc(1);
    }
    progress.finish();
    let mut cmd = format!("cosim reproduce {}", a.paper.name());
    if a.quick {
        cmd += " --quick";
    }
    if a.distributed {
        cmd += " --distributed";
    }
    let md = reproduce::markdown(&results, &cmd, &a.out);
    let own = a.out.join("REPRODUCTION.md");
    if let Err(e) = supervisor::run::write_atomic(&own, md.as_bytes()) {
        return failed(format!("{}: {e}", own.display()));
    }
    if let Some(file) = &a.update {
        let md = reproduce::markdown(&results, &cmd, &reproduce::relative_to(&a.out, file));
        if let Err(e) = supervisor::run::write_atomic(file, md.as_bytes()) {
            return failed(format!("--update {}: {e}", file.display()));
        }
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&results).unwrap_or_default());
    } else {
        for r in &results {
            let pass = r.claims.iter().filter(|c| c.pass).count();
            println!("paper {}: {pass}/{} claims hold — {}", r.id, r.claims.len(), r.title);
            for c in &r.claims {
                println!("  {} {} ({})", if c.pass { "PASS" } else { "FAIL" }, c.text, c.measured);
            }
        }
        println!("{:.1} s; report: {}", t0.elapsed().as_secs_f64(), a.out.join("REPRODUCTION.md").display());
    }
    ExitCode::SUCCESS
}
