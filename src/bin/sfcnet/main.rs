//! The `sfcnet` command-line tool.

mod alloc;
mod bench;
mod consolidate;
mod data;
mod declared;
mod eval;
mod extract;
mod filters;
mod graph;
mod render;
mod train;
mod vcm;

#[global_allocator]
static ALLOCATOR: alloc::Counting = alloc::Counting;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};
use sfcnet::detect::{Detector, DetectorConfig, ModelSource, Thinning, detect_cloud};
use sfcnet::io::{Format, WriteOptions, write_cloud};

#[derive(Parser)]
#[command(
    name = "sfcnet",
    version,
    about = "Find and consolidate the sharp features (creases and corners) of 3D point clouds.",
    long_about = "Find and consolidate the sharp features (creases and corners) of 3D point clouds.\n\nEvery point gets a sharp/smooth label and a sharpness score; sharp points get a displacement that moves them onto their crease. Reads PLY, PCD, XYZ, OBJ, LAS/LAZ and E57; writes PLY, PCD, XYZ, LAS/LAZ and E57, large coordinates exact.\n\nStart with:  sfcnet detect examples/data/part.ply -o part_features.ply"
)]
struct Cli {
    /// Print nothing but errors; no progress bars.
    #[arg(long, short, global = true)]
    quiet: bool,
    /// Worker threads (default: all cores).
    #[arg(long, global = true)]
    threads: Option<usize>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum Method {
    /// The trained network (SFCNet); the embedded model unless --model names another.
    Learned,
    /// Covariance analysis of k-nearest neighbourhoods (no trained model needed).
    Classic,
    /// CGAL's Voronoi covariance measure feature edges, through the harness in
    /// benches/cgal_vcm (an outside peer for evaluation; needs --vcm-bin).
    Vcm,
}

/// Options of the learned method.
#[derive(clap::Args, Clone)]
pub(crate) struct ModelArgs {
    /// Model file for --method learned (default: the model embedded in this build).
    #[arg(long)]
    model: Option<PathBuf>,
    /// Tensor backend of the learned method (flex; ndarray in builds with that feature).
    #[arg(long, default_value = "flex")]
    backend: String,
    /// Test-time passes of the learned method, each on a turned view and a shifted voxel grid, averaged
    /// (1: the plain network; N passes take up to N times as long, less where they run side by side).
    #[arg(long, default_value_t = sfcnet::detect::learned::DEFAULT_PASSES)]
    passes: usize,
    /// Learned method: subsample a cloud of more than N points as if N of them had been drawn,
    /// so the network sees the voxel occupancy it was trained at (every point is still
    /// answered; default: the model's mean training cloud size; 0: every voxel).
    #[arg(long, value_name = "N")]
    thin: Option<usize>,
    /// Learned method: re-decide each label as the distance test it is defined by, against the
    /// crease lines of the consolidated points (false: the network's probability alone).
    #[arg(long, default_value_t = true, action = clap::ArgAction::Set, value_name = "BOOL")]
    refine: bool,
    /// The CGAL VCM harness for --method vcm (built from benches/cgal_vcm).
    #[arg(long)]
    vcm_bin: Option<PathBuf>,
    /// VCM offset radius R, convolution radius r and edge threshold (normalised units; the
    /// defaults are the best of benches/tune_vcm.sh on the validation split).
    #[arg(long, value_delimiter = ',', default_values_t = [0.1, 0.05, 0.16])]
    vcm_params: Vec<f64>,
}

/// Detection options shared by the commands that detect before they work.
#[derive(clap::Args)]
pub(crate) struct DetectionArgs {
    /// Detection method (when INPUT has no `sharp` property).
    #[arg(long, value_enum, default_value = "learned")]
    method: Method,
    // Help, default and range of `k` and `threshold`: the registry's `sharp_features`.
    #[arg(long, help = declared::help("sharp_features", "k"), default_value = declared::default("sharp_features", "k"),
          value_parser = declared::parser::<usize>("sharp_features", "k"))]
    k: usize,
    #[arg(long, allow_negative_numbers = true, help = declared::help("sharp_features", "threshold"),
          value_parser = declared::parser::<f32>("sharp_features", "threshold"))]
    threshold: Option<f32>,
    #[command(flatten)]
    model: ModelArgs,
}

impl DetectionArgs {
    /// See [`features_of`].
    pub(crate) fn features(&self, cloud: &sfcnet::PointCloud) -> Result<sfcnet::detect::Features, String> {
        features_of(cloud, || self.detector())
    }

    /// The detector these options name; a negative threshold means the method's own, as in
    /// the registry.
    pub(crate) fn detector(&self) -> Result<Box<dyn Detector>, String> {
        self.method.detector(self.k, self.threshold.filter(|t| *t >= 0.0), &self.model)
    }

    /// The learned detector these options name (for a streamed detection).
    fn learned(&self) -> Result<sfcnet::detect::learned::LearnedDetector, String> {
        let cfg = self.model.config(sfcnet::detect::Method::Learned, self.k, self.threshold.filter(|t| *t >= 0.0));
        cfg.build_learned().map_err(|e| e.to_string())
    }
}

/// The detection behind `extract`, `consolidate` and `render`: read from a cloud that already
/// carries `sharp` (and `dx dy dz`, as `sfcnet detect` or `sfcnet data label` write them), else
/// computed.
fn features_of(
    cloud: &sfcnet::PointCloud,
    detector: impl FnOnce() -> Result<Box<dyn Detector>, String>,
) -> Result<sfcnet::detect::Features, String> {
    if let Some(f) = sfcnet::detect::features_from_attributes(cloud) {
        return f.map_err(|e| e.to_string());
    }
    detect_cloud(cloud.positions(), detector()?.as_ref()).map_err(|e| e.to_string())
}

impl ModelArgs {
    /// The library configuration these options and `method`, `k`, `threshold` name.
    pub(crate) fn config(&self, method: sfcnet::detect::Method, k: usize, threshold: Option<f32>) -> DetectorConfig {
        DetectorConfig {
            method,
            model: self.model.clone().map_or(ModelSource::Embedded, ModelSource::File),
            backend: self.backend.clone(),
            passes: self.passes,
            thinning: match self.thin {
                None => Thinning::Model,
                Some(0) => Thinning::Off,
                Some(n) => Thinning::To(n),
            },
            refine: self.refine,
            k,
            threshold,
            ..DetectorConfig::default()
        }
    }
}

impl Method {
    /// The detector this method names: `k` and `threshold` as documented on [`DetectionArgs`].
    pub(crate) fn detector(
        self,
        k: usize,
        threshold: Option<f32>,
        model: &ModelArgs,
    ) -> Result<Box<dyn Detector>, String> {
        match self {
            Method::Classic | Method::Learned => {
                let m = if matches!(self, Method::Classic) {
                    sfcnet::detect::Method::Classic
                } else {
                    sfcnet::detect::Method::Learned
                };
                model.config(m, k, threshold).build().map_err(|e| e.to_string())
            }
            Method::Vcm => {
                let bin = model.vcm_bin.clone().ok_or("--method vcm needs --vcm-bin (build benches/cgal_vcm)")?;
                let p = &model.vcm_params;
                if p.len() != 3 {
                    return Err(format!("--vcm-params takes three numbers R,r,threshold; got {}", p.len()));
                }
                Ok(Box::new(vcm::VcmDetector { bin, offset: p[0], convolution: p[1], threshold: p[2] }))
            }
        }
    }
}

/// Whether `sfcnet detect` streams a LAS/LAZ file.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum StreamArg {
    /// Above [`sfcnet::output::stream::STREAM_AUTO_POINTS`] points, where it can.
    Auto,
    /// Always (an error where it cannot).
    On,
    /// Never.
    Off,
}

impl From<StreamArg> for sfcnet::frontends::ops::Streaming {
    fn from(s: StreamArg) -> Self {
        match s {
            StreamArg::Auto => sfcnet::frontends::ops::Streaming::Auto,
            StreamArg::On => sfcnet::frontends::ops::Streaming::On,
            StreamArg::Off => sfcnet::frontends::ops::Streaming::Off,
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
enum FormatArg {
    Ply,
    Pcd,
    Xyz,
    Obj,
    Las,
    E57,
}

impl From<FormatArg> for Format {
    fn from(f: FormatArg) -> Format {
        match f {
            FormatArg::Ply => Format::Ply,
            FormatArg::Pcd => Format::Pcd,
            FormatArg::Xyz => Format::Xyz,
            FormatArg::Obj => Format::Obj,
            FormatArg::Las => Format::Las,
            FormatArg::E57 => Format::E57,
        }
    }
}

#[derive(Subcommand)]
enum PipelineCommand {
    /// Validate and run a pipeline (once per file its reader's glob matches).
    Run {
        /// The pipeline (YAML).
        pipeline: PathBuf,
        /// Override a stage option: TAG.OPTION=VALUE (repeatable).
        #[arg(long = "set", value_name = "TAG.OPTION=VALUE")]
        sets: Vec<String>,
        /// Validate and print the plan; run nothing.
        #[arg(long)]
        dry_run: bool,
        /// A LAS/LAZ reader, the learned sharp features and a LAS/LAZ writer: read the file in
        /// chunks, in memory bounded whatever its size, with the same output (auto: above 10
        /// million points), as `sfcnet detect --stream` does.
        #[arg(long, value_enum, default_value = "auto")]
        stream: StreamArg,
    },
    /// Print the JSON Schema of the pipeline format (docs/pipeline.schema.json).
    Schema,
}

#[derive(Subcommand)]
enum Command {
    /// Label every point sharp or smooth and write the annotated cloud.
    ///
    /// The output has the input's points in input order and coordinates, with vertex properties
    /// sharp (0/1), sharpness (0..1), dx dy dz (displacement onto the crease, input units) and
    /// red green blue (sharp red, others grey), so it opens coloured in MeshLab or CloudCompare.
    Detect {
        /// Input cloud (.ply .pcd .xyz .txt .obj .las .laz .e57).
        input: PathBuf,
        /// Output cloud (.ply recommended; .pcd keeps an organised input's grid; .las/.laz keep
        /// a LAS input's grid and fields, the results as extra bytes; .e57 one scan, the results
        /// as fields of an `sfcnet` extension).
        #[arg(short, long)]
        output: PathBuf,
        #[command(flatten)]
        detection: DetectionArgs,
        /// Also write the consolidated cloud (every point, sharp ones moved onto their crease).
        #[arg(long)]
        consolidated: Option<PathBuf>,
        /// Input format, when the extension does not tell it.
        #[arg(long, value_enum)]
        input_format: Option<FormatArg>,
        /// Output format, when the extension does not tell it.
        #[arg(long, value_enum)]
        output_format: Option<FormatArg>,
        /// Write text (PLY/PCD ascii) instead of binary.
        #[arg(long)]
        ascii: bool,
        /// LAS/LAZ output: give sharp points this classification code (others keep theirs).
        #[arg(long, value_name = "CODE")]
        classify_sharp: Option<u8>,
        /// E57 input: read only this scan (0-based; default: every scan, each with its pose).
        #[arg(long, value_name = "N")]
        scan: Option<usize>,
        /// LAS/LAZ in and out with the learned method: read the file in chunks, in memory
        /// bounded whatever its size, with the same output (auto: above 10 million points,
        /// without --consolidated).
        #[arg(long, value_enum, default_value = "auto")]
        stream: StreamArg,
        /// Points per chunk of a streamed detection.
        #[arg(long, value_name = "N", default_value_t = sfcnet::output::stream::DEFAULT_CHUNK_POINTS)]
        chunk_points: usize,
    },
    /// Print a cloud's size, bounds, attributes and format.
    Info {
        /// Input cloud.
        input: PathBuf,
        /// Input format, when the extension does not tell it.
        #[arg(long, value_enum)]
        input_format: Option<FormatArg>,
        /// E57 input: read only this scan (0-based).
        #[arg(long, value_name = "N")]
        scan: Option<usize>,
    },
    /// Ground-truth data: label points against a model's sharp curves.
    Data {
        #[command(subcommand)]
        command: data::DataCommand,
    },
    /// Write a reconstruction-ready cloud: sharp points consolidated, subsampled, with
    /// consistently oriented normals (and optionally a MeshLab Screened Poisson script).
    Consolidate(consolidate::ConsolidateArgs),
    /// List the registered operations with their MeshLab and python names and parameters.
    Filters,
    /// Run one registered operation by name with typed `--param key=value` parameters.
    Filter(filters::FilterArgs),
    /// Run a MeshLab filter script (.mlx) of registered operations.
    Mlx(filters::MlxArgs),
    /// YAML pipelines (docs/pipelines.md).
    Pipeline {
        #[command(subcommand)]
        command: PipelineCommand,
    },
    /// Draw a cloud, its sharp points and optionally its primitives into a PNG.
    Render(render::RenderArgs),
    /// Fit line segments and circles/arcs to the sharp points (RANSAC).
    Extract(extract::ExtractArgs),
    /// The crease graph: sharp points grouped into curves (segments, arcs, circles, ellipses,
    /// B-splines) that meet at shared corners (docs/crease-graph.md).
    Graph(graph::GraphArgs),
    /// Evaluate detectors on an ABC-format folder (a Table-2-style table).
    Eval(eval::EvalArgs),
    /// Train a learned model (SFCNet) with the point-to-feature oracle.
    Train(train::TrainArgs),
    /// Print a model file's metadata (configuration, threshold, training record) as JSON; the
    /// embedded model's without PATH.
    Model {
        /// Model file (default: the embedded model).
        path: Option<PathBuf>,
        /// Write a copy of the model with this sharp-probability threshold (chosen, say, on your
        /// own validation data) to --out; the previous threshold is kept in the training record.
        #[arg(long, requires = "out")]
        threshold: Option<f32>,
        /// Where --threshold writes the re-thresholded model.
        #[arg(long, requires = "threshold")]
        out: Option<PathBuf>,
    },
    /// Time file I/O, kNN, the classic detector and the oracle; prints a table of medians.
    Bench {
        /// Largest cloud size to time (the table uses 10k, 100k and 1M up to this).
        #[arg(long, default_value_t = 1_000_000)]
        max_points: usize,
        /// Repetitions per measurement (the median is reported).
        #[arg(long, default_value_t = 5)]
        repeat: usize,
        /// Also time CGAL's VCM through this harness (built from benches/cgal_vcm).
        #[arg(long)]
        vcm_bin: Option<PathBuf>,
        /// Also time this model file at the default call beside the embedded model, at every
        /// size, with the ratio of the two (a candidate model's cost in the same run).
        #[arg(long)]
        compare: Option<PathBuf>,
    },
}

/// Reads a cloud; E57 files report their scans, and `scan` picks one of them.
fn read_input(
    path: &std::path::Path,
    format: Option<Format>,
    scan: Option<usize>,
) -> Result<(sfcnet::PointCloud, Option<sfcnet::io::E57Report>), String> {
    sfcnet::io::read_cloud_scan(path, format, scan).map_err(|e| e.to_string())
}

fn run(cli: Cli) -> Result<(), String> {
    if let Some(t) = cli.threads {
        rayon::ThreadPoolBuilder::new().num_threads(t).build_global().map_err(|e| format!("--threads: {e}"))?;
    }
    match cli.command {
        Command::Detect {
            input,
            output,
            detection,
            consolidated,
            input_format,
            output_format,
            ascii,
            classify_sharp,
            scan,
            stream,
            chunk_points,
        } => {
            let (in_fmt, out_fmt) = (input_format.map(Format::from), output_format.map(Format::from));
            let streamable = in_fmt.or_else(|| Format::from_path(&input)) == Some(Format::Las)
                && out_fmt.or_else(|| Format::from_path(&output)) == Some(Format::Las)
                && consolidated.is_none()
                && scan.is_none()
                && matches!(detection.method, Method::Learned);
            let streamed = match stream {
                StreamArg::Off => false,
                StreamArg::On if !streamable => {
                    return Err(
                        "--stream on needs LAS/LAZ input and output, --method learned, no --consolidated and no --scan"
                            .into(),
                    );
                }
                StreamArg::On => true,
                // Without thinning a streamed detection would hold every sharp point.
                StreamArg::Auto => {
                    streamable
                        && detection.model.thin != Some(0)
                        && sfcnet::output::stream::streams_by_default(&input, in_fmt, &output, out_fmt)
                            .map_err(|e| e.to_string())?
                }
            };
            if streamed {
                let las = sfcnet::io::LasWriteOptions { classify_sharp, ..Default::default() }.for_path(&output);
                let det = detection.learned()?;
                let r =
                    sfcnet::output::stream::detect_las_streamed(&input, &output, &det, &las, chunk_points, cli.quiet)
                        .map_err(|e| e.to_string())?;
                if !cli.quiet {
                    println!(
                        "{}: {} of {} points sharp ({:.1}%), written to {} (streamed)",
                        input.display(),
                        r.sharp,
                        r.points,
                        100.0 * r.sharp as f64 / r.points as f64,
                        output.display()
                    );
                }
                return Ok(());
            }
            let cloud = read_input(&input, input_format.map(Into::into), scan)?.0;
            let detector = detection.detector()?;
            let spin = sfcnet::progress::spinner("detecting", cli.quiet);
            let features =
                detect_cloud(cloud.positions(), detector.as_ref()).map_err(|e| format!("{}: {e}", input.display()))?;
            spin.finish_and_clear();
            let las = sfcnet::io::LasWriteOptions { classify_sharp, ..Default::default() };
            let opts = WriteOptions { ascii, big_endian: false, las };
            let out_fmt = output_format.map(Into::into);
            let annotated = sfcnet::output::annotate(&cloud, &features).map_err(|e| e.to_string())?;
            write_cloud(&output, &annotated, out_fmt, opts).map_err(|e| e.to_string())?;
            if let Some(path) = consolidated {
                let moved = sfcnet::output::annotate_consolidated(&cloud, &features).map_err(|e| e.to_string())?;
                write_cloud(&path, &moved, out_fmt, opts).map_err(|e| e.to_string())?;
            }
            if !cli.quiet {
                let n = features.detection.len();
                let s = features.detection.sharp_count();
                println!(
                    "{}: {s} of {n} points sharp ({:.1}%), written to {}",
                    input.display(),
                    100.0 * s as f64 / n as f64,
                    output.display()
                );
            }
            Ok(())
        }
        Command::Info { input, input_format, scan } => {
            let fmt = input_format.map(Format::from).or_else(|| Format::from_path(&input));
            // A LAS/LAZ file is read in chunks, so that any size fits in memory: its count and
            // bounds from the whole file, the rest from its first point (every chunk has the
            // whole file's origin, grid and attributes).
            let (cloud, scans, count, bounds) = if fmt == Some(Format::Las) && scan.is_none() {
                let mut chunks = sfcnet::io::LasChunks::open(&input, cli.quiet).map_err(|e| e.to_string())?;
                let first = chunks.next_chunk(1).map_err(|e| e.to_string())?.unwrap_or_default();
                (first, None, chunks.len(), chunks.bounds())
            } else {
                let (cloud, scans) = read_input(&input, fmt, scan)?;
                let (n, b) = (cloud.len() as u64, cloud.bounds());
                (cloud, scans, n, b)
            };
            let (lo, hi) = bounds.ok_or_else(|| format!("{}: the file holds no point", input.display()))?;
            let o = cloud.origin();
            let show = |p: [f32; 3]| -> String {
                let t: Vec<String> = (0..3).map(|a| sfcnet::geometry::cloud::format_coordinate(o[a], p[a])).collect();
                t.join(" ")
            };
            println!("file:       {}", input.display());
            println!("format:     {}", fmt.map_or("?", Format::name));
            println!("points:     {count}");
            println!("bounds:     min [{}]  max [{}]", show(lo), show(hi));
            if cloud.has_origin() {
                println!("origin:     [{} {} {}] (positions are held relative to it in f32)", o[0], o[1], o[2]);
            }
            if let Some(q) = cloud.quantization() {
                println!("las grid:   scale {:?} offset {:?}", q.scale, q.offset);
            }
            for s in scans.iter().flat_map(|r| &r.scans) {
                println!(
                    "scan {}:     {} ({} of {} records valid, {} invalid skipped)",
                    s.index,
                    s.name.as_deref().unwrap_or("unnamed"),
                    s.points,
                    s.records,
                    s.invalid
                );
            }
            println!("normals:    {}", if cloud.normals().is_some() { "yes" } else { "no" });
            if let Some(g) = cloud.grid() {
                println!("organised:  {} x {} ({} invalid points skipped)", g.width, g.height, g.skipped());
            }
            let attrs: Vec<String> =
                cloud.attributes().iter().map(|a| format!("{} ({:?})", a.name(), a.scalar())).collect();
            println!("attributes: {}", if attrs.is_empty() { "none".into() } else { attrs.join(", ") });
            Ok(())
        }
        Command::Data { command } => data::run(command, cli.quiet),
        Command::Eval(args) => eval::run(args, cli.quiet),
        Command::Extract(args) => extract::run(args, cli.quiet),
        Command::Graph(args) => graph::run(args, cli.quiet),
        Command::Consolidate(args) => consolidate::run(args, cli.quiet),
        Command::Render(args) => render::run(args, cli.quiet),
        Command::Train(args) => train::run(args, cli.quiet),
        Command::Model { path, threshold, out } => {
            let dev = burn::tensor::Device::flex();
            let det = match path {
                Some(p) => sfcnet::detect::learned::LearnedDetector::from_file(&p, dev),
                None => sfcnet::detect::learned::LearnedDetector::embedded_on(dev),
            }
            .map_err(|e| e.to_string())?;
            if let (Some(t), Some(out)) = (threshold, out) {
                let meta = sfcnet::detect::learned::file::rethresholded(det.meta(), t).map_err(|e| e.to_string())?;
                sfcnet::detect::learned::file::save(&out, det.net(), &meta).map_err(|e| e.to_string())?;
                println!("{}", serde_json::to_string_pretty(&meta).map_err(|e| e.to_string())?);
            } else {
                println!("{}", serde_json::to_string_pretty(det.meta()).map_err(|e| e.to_string())?);
            }
            Ok(())
        }
        Command::Filters => filters::list(),
        Command::Filter(args) => filters::run_filter(args, cli.quiet),
        Command::Mlx(args) => filters::run_mlx(args, cli.quiet),
        Command::Pipeline { command: PipelineCommand::Run { pipeline, sets, dry_run, stream } } => {
            filters::run_pipeline(&pipeline, &sets, dry_run, stream.into(), cli.quiet)
        }
        Command::Pipeline { command: PipelineCommand::Schema } => {
            println!(
                "{}",
                serde_json::to_string_pretty(&sfcnet::frontends::pipeline::json_schema()).map_err(|e| e.to_string())?
            );
            Ok(())
        }
        Command::Bench { max_points, repeat, vcm_bin, compare } => {
            bench::run(max_points, repeat.max(1), vcm_bin, compare, cli.quiet)
        }
    }
}

fn main() -> ExitCode {
    // Rust ignores SIGPIPE, so a closed pipe (`sfcnet model | head`) makes `println!` panic;
    // the default action ends the process quietly, as every Unix filter does.
    #[cfg(unix)]
    // SAFETY: called once, before any other thread exists; SIG_DFL is a valid disposition.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use clap::CommandFactory;

    use super::*;

    /// Every option listed in `declared::DECLARED` shows the registry's help and default,
    /// checked on the clap command as users see it (not on the attribute text).
    #[test]
    fn subcommand_options_carry_the_registry_declarations() {
        let cli = Cli::command();
        for &(sub, id, op, param) in declared::DECLARED {
            let spec = declared::spec(op, param);
            let cmd = cli.find_subcommand(sub).unwrap_or_else(|| panic!("no subcommand {sub}"));
            let arg = cmd.get_arguments().find(|a| a.get_id() == id).unwrap_or_else(|| panic!("{sub} has no --{id}"));
            assert_eq!(arg.get_help().map(|h| h.to_string()).as_deref(), Some(spec.help), "{sub} --{id}");
            let defaults: Vec<String> = arg.get_default_values().iter().map(|d| d.to_string_lossy().into()).collect();
            if !defaults.is_empty() {
                assert_eq!(defaults, vec![spec.default.to_string()], "{sub} --{id} default");
            }
        }
    }

    /// The registry's ranges reject what `sfcnet filter` rejects, with its message.
    #[test]
    fn subcommand_options_are_range_checked_by_the_registry() {
        let parse = |args: &[&str]| Cli::try_parse_from(args).map(|_| ()).map_err(|e| e.to_string());
        let e = parse(&["sfcnet", "render", "a.ply", "-o", "b.png", "--width", "0"]).unwrap_err();
        assert!(e.contains("outside [1, 16384]"), "{e}");
        let e = parse(&["sfcnet", "detect", "a.ply", "-o", "b.ply", "--k", "2"]).unwrap_err();
        assert!(e.contains("outside [3, 1024]"), "{e}");
        let e = parse(&["sfcnet", "render", "a.ply", "-o", "b.png", "--view", "upside"]).unwrap_err();
        assert!(e.contains("not one of iso, top, front, side"), "{e}");
        let e = parse(&["sfcnet", "extract", "a.ply", "-o", "b.json", "--resample", "150%"]).unwrap_err();
        assert!(e.contains("outside (0, 100%]"), "{e}");
        assert!(parse(&["sfcnet", "extract", "a.ply", "-o", "b.json", "--resample", "0.5%"]).is_ok());
        assert!(parse(&["sfcnet", "detect", "a.ply", "-o", "b.ply", "--threshold", "-1"]).is_ok());
        let e = parse(&["sfcnet", "consolidate", "a.ply", "-o", "b.ply", "--depth", "40"]).unwrap_err();
        assert!(e.contains("outside [1, 16]"), "{e}");
    }
}
