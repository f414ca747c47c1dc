//! `report write|audit --config C --preset P --results R --out R/REPORT.md`: the pipeline's
//! report and the audit of its provenance chain. Thin: the work is in `pipeline-report`.
use clap::{Parser, Subcommand};
use pipeline_report::layout::Layout;
use pipeline_report::Written;
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "report",
    version,
    about = "REPORT.md from one preset's stage outputs (sweep, closure, curves), and the audit of their provenance chain"
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(clap::Args)]
struct Where {
    /// The pipeline config the stages ran (its [[binder]] list).
    #[arg(long)]
    config: PathBuf,
    #[arg(long)]
    preset: String,
    /// The results folder holding fine/PRESET, fit/PRESET and compaction/PRESET.
    #[arg(long)]
    results: PathBuf,
    /// The report file.
    #[arg(long)]
    out: PathBuf,
}

#[derive(Subcommand)]
enum Cmd {
    /// Write the report (nothing is rewritten when its recorded input hash is current).
    Write(Where),
    /// Check every link of the chain report -> curves -> closure -> sweep -> points; exit
    /// 1 on any break.
    Audit(Where),
}

fn layout(w: &Where) -> anyhow::Result<Layout> {
    Layout::new(&w.config, &w.preset, &w.results, &w.out)
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    stage::run_cli(Some(1), env!("BUILD_COMMIT"), || match cli.cmd {
        Cmd::Write(w) => {
            match pipeline_report::write(&layout(&w)?)? {
                Written::Wrote => println!("report: wrote {}", w.out.display()),
                Written::Unchanged(h) => println!(
                    "report: inputs unchanged (sha256 {}), nothing rewritten: {}",
                    &h[..12],
                    w.out.display()
                ),
            }
            Ok(())
        }
        Cmd::Audit(w) => {
            let l = layout(&w)?;
            let a = pipeline_report::audit(&l)?;
            for k in &a.links {
                println!("{}: {}", if k.holds { "ok" } else { "BROKEN" }, k.what);
            }
            if !a.failures.is_empty() {
                anyhow::bail!(
                    "audit failed: {} broken link(s)\n  {}",
                    a.failures.len(),
                    a.failures.join("\n  ")
                );
            }
            println!(
                "audit passed: {} -> compaction -> {} -> {}",
                w.out.display(),
                l.closure.display(),
                l.sweep_csv.display()
            );
            Ok(())
        }
    })
}
