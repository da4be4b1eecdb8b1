//! `sfcnet filters` and `sfcnet filter`: the operation registry from the command line.

use std::path::PathBuf;

use clap::Args;
use sfcnet::io::{WriteOptions, read_cloud, write_cloud};
use sfcnet::ops::{find, registry, resolve, run};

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
}

/// Prints every operation with its names and parameters.
pub fn list() -> Result<(), String> {
    for op in registry() {
        println!("{}  —  \"{}\"  ({})", op.name, op.human, op.python);
        println!("    {}", op.description);
        for p in &op.params {
            let range = match &p.kind {
                sfcnet::ops::ParamType::Int { min, max } => format!(" in [{min}, {max}]"),
                sfcnet::ops::ParamType::Float { min, max } => format!(" in [{min}, {max}]"),
                sfcnet::ops::ParamType::Enum(c) => format!(" one of {}", c.join("|")),
                sfcnet::ops::ParamType::Bool => String::new(),
            };
            println!(
                "    --param {}=…  {} ({}{range}, default {}): {}",
                p.name,
                p.human,
                p.kind.meshlab(),
                p.default,
                p.help
            );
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
    if !quiet {
        println!("{}: {} → {} points written to {}", a.input.display(), op.name, out.len(), a.output.display());
    }
    Ok(())
}
