//! `sfcnet filters` and `sfcnet filter`: the operation registry from the command line.

use std::path::PathBuf;

use clap::Args;
use sfcnet::frontends::ops::{find, registry, resolve, run};
use sfcnet::io::{WriteOptions, read_cloud, write_cloud};

#[derive(Args)]
pub struct FilterArgs {
    /// Operation: machine name (`sharp_features`), MeshLab name or python name.
    name: String,
    /// Input cloud.
    input: PathBuf,
    /// Output cloud.
    #[arg(short, long)]
    output: PathBuf,
    /// A parameter as key=value (repeatable); `sfcnet filters` lists them.
    #[arg(long = "param", value_name = "KEY=VALUE")]
    params: Vec<String>,
    /// Also write the MeshLab script of this call (every parameter listed).
    #[arg(long)]
    save_mlx: Option<PathBuf>,
}

#[derive(Args)]
pub struct MlxArgs {
    /// MeshLab filter script (.mlx) whose filters are sfcnet operations (by MeshLab-style name).
    script: PathBuf,
    /// Input cloud.
    input: PathBuf,
    /// Output cloud.
    #[arg(short, long)]
    output: PathBuf,
    /// Also write the script as run (every parameter resolved and listed).
    #[arg(long)]
    save_mlx: Option<PathBuf>,
}

/// `sfcnet mlx`: runs a MeshLab filter script; nothing is written when any step fails.
pub fn run_mlx(a: MlxArgs, quiet: bool) -> Result<(), String> {
    let text = std::fs::read_to_string(&a.script).map_err(|e| format!("{}: {e}", a.script.display()))?;
    let steps = sfcnet::frontends::mlx::parse(&text, &a.script.display().to_string()).map_err(|e| e.to_string())?;
    let cloud = read_cloud(&a.input, None).map_err(|e| e.to_string())?;
    let out = sfcnet::frontends::mlx::run(&steps, &cloud).map_err(|e| format!("{}: {e}", a.input.display()))?;
    write_cloud(&a.output, &out, None, WriteOptions::default()).map_err(|e| e.to_string())?;
    if let Some(p) = &a.save_mlx {
        std::fs::write(p, sfcnet::frontends::mlx::write(&steps)).map_err(|e| format!("{}: {e}", p.display()))?;
    }
    if !quiet {
        let names: Vec<&str> = steps.iter().map(|s| s.op.name).collect();
        println!(
            "{}: {} → {} points written to {}",
            a.input.display(),
            names.join(" → "),
            out.len(),
            a.output.display()
        );
    }
    Ok(())
}

/// Prints every operation with its names and parameters.
pub fn list() -> Result<(), String> {
    for op in registry() {
        println!("{}  —  \"{}\"  ({})", op.name, op.human, op.python);
        println!("    {}", op.description);
        for p in &op.params {
            let range = match &p.kind {
                sfcnet::frontends::ops::ParamType::Int { min, max } => format!(" in [{min}, {max}]"),
                sfcnet::frontends::ops::ParamType::Float { min, max } => format!(" in [{min}, {max}]"),
                sfcnet::frontends::ops::ParamType::Enum(c) => format!(" one of {}", c.join("|")),
                sfcnet::frontends::ops::ParamType::AbsPerc { max_percent } => {
                    format!(" (absolute, or up to {max_percent}% of the bounding-box diagonal)")
                }
                sfcnet::frontends::ops::ParamType::Position => " (x,y,z)".into(),
                sfcnet::frontends::ops::ParamType::Bool | sfcnet::frontends::ops::ParamType::Path { .. } => {
                    String::new()
                }
            };
            println!(
                "    --param {}=…  {} ({}{range}, default {}): {}",
                p.name,
                p.human,
                p.kind.meshlab(),
                p.default,
                p.help
            );
            let also: Vec<String> = crate::declared::DECLARED
                .iter()
                .filter(|(_, _, o, q)| *o == op.name && *q == p.name)
                .map(|(sub, id, _, _)| format!("sfcnet {sub} --{}", id.replace('_', "-")))
                .collect();
            if !also.is_empty() {
                println!("        also: {}", also.join(", "));
            }
        }
        println!();
    }
    Ok(())
}

pub fn run_filter(a: FilterArgs, quiet: bool) -> Result<(), String> {
    let op = find(&a.name).map_err(|e| e.to_string())?;
    let given: Vec<(String, String)> = a
        .params
        .iter()
        .map(|kv| {
            kv.split_once('=')
                .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
                .ok_or_else(|| format!("--param `{kv}` is not KEY=VALUE"))
        })
        .collect::<Result<_, _>>()?;
    let values = resolve(&op, &given).map_err(|e| e.to_string())?;
    let cloud = read_cloud(&a.input, None).map_err(|e| e.to_string())?;
    let out = run(&op, &values, &cloud).map_err(|e| format!("{}: {e}", a.input.display()))?;
    write_cloud(&a.output, &out, None, WriteOptions::default()).map_err(|e| e.to_string())?;
    if let Some(p) = &a.save_mlx {
        let step = sfcnet::frontends::mlx::Step { op: op.clone(), values };
        std::fs::write(p, sfcnet::frontends::mlx::write(&[step])).map_err(|e| format!("{}: {e}", p.display()))?;
    }
    if !quiet {
        println!("{}: {} → {} points written to {}", a.input.display(), op.name, out.len(), a.output.display());
    }
    Ok(())
}

/// `sfcnet pipeline run`: validates everything first, then runs one job per input file; a
/// failing input is reported and the others go on.
pub fn run_pipeline(
    path: &std::path::Path,
    sets: &[String],
    dry_run: bool,
    streaming: sfcnet::frontends::ops::Streaming,
    quiet: bool,
) -> Result<(), String> {
    use sfcnet::frontends::pipeline::{describe, jobs, parse, run_job_streaming};
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let p = parse(&text, &path.display().to_string(), sets).map_err(|e| e.to_string())?;
    let jobs = jobs(&p).map_err(|e| e.to_string())?;
    if dry_run {
        for j in &jobs {
            print!("{}", describe(j));
        }
        println!("{} stage(s), {} input(s): valid (nothing run)", p.stages.len(), jobs.len());
        return Ok(());
    }
    let pb = sfcnet::progress::bar(jobs.len() as u64, "pipeline", quiet);
    let mut failed = Vec::new();
    let mut written = 0;
    for j in &jobs {
        match run_job_streaming(j, streaming) {
            Ok(files) => written += files.len(),
            Err(e) => {
                pb.suspend(|| eprintln!("{}: {e}", j.input.display()));
                failed.push(j.input.clone());
            }
        }
        pb.inc(1);
    }
    pb.finish_and_clear();
    if !quiet {
        println!(
            "{} input(s): {} done, {} failed; {written} file(s) written",
            jobs.len(),
            jobs.len() - failed.len(),
            failed.len()
        );
    }
    if failed.is_empty() { Ok(()) } else { Err(format!("{} of {} inputs failed", failed.len(), jobs.len())) }
}
