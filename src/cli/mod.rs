//! Subcommands of the `foldmat` command line (anyhow for errors; the library is typed).

mod analysis_report;
mod analyze_cmd;
mod converge_cmd;
mod export_cmd;
mod fold_cmd;
mod gallery_cmd;
mod homogenize_cmd;
mod import_cmd;
mod input;
mod mesh_cmd;
pub mod out;
mod pattern_cmd;
mod report;
mod run_cmd;
mod settings_args;
mod sheet_cmd;
mod summary;
mod sweep_cmd;
mod view_cmd;

use std::path::PathBuf;

use clap::{Parser, Subcommand};
use fold_cmd::RerunArgs;
use foldmat::pipeline::RunSettings;
use foldmat::pipeline::convergence::StudySettings;
use foldmat::shell::energy::BendingModel;
use settings_args::{
    AccuracyArgs, FoldArgs, HomogenizeArgs, MeshArgs, default_magnitude, parse_magnitude,
};

/// foldmat: fold periodic origami crease patterns and homogenize them into plate stiffness.
#[derive(Parser, Debug)]
#[command(name = "foldmat", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// Most tiles per side of `mesh --tiled-obj`.
const MAX_TILES: u64 = 100;

/// Negative numbers parse as values in every subcommand (`--steps -1` is then refused by the
/// option's own check, with its range, instead of clap's "unexpected argument '-1'").
#[derive(Subcommand, Debug)]
enum Command {
    /// Mesh a pattern's unit cell and print counts and quality; optionally write OBJ files.
    #[command(allow_negative_numbers = true)]
    Mesh {
        /// Pattern file (TOML).
        pattern: PathBuf,
        /// Write the (flat) cell as OBJ.
        #[arg(long, value_name = "FILE.obj")]
        obj: Option<PathBuf>,
        /// Write a tiled k x k patch as OBJ (with --tiles).
        #[arg(long, value_name = "FILE.obj")]
        tiled_obj: Option<PathBuf>,
        /// Tiles per side of the tiled patch (1 to 100).
        #[arg(long, default_value_t = 3, value_parser = |t: &str| settings_args::count_in(t, 1, MAX_TILES))]
        tiles: usize,
        #[command(flatten)]
        mesh: MeshArgs,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Fold a flat pattern along its crease mode; write the trajectory, last state and a tiled OBJ.
    #[command(allow_negative_numbers = true)]
    Fold {
        /// Pattern file (TOML).
        pattern: PathBuf,
        /// Target folding magnitude: RMS crease angle \[deg\].
        #[arg(long, default_value_t = default_magnitude(), value_name = "DEG", value_parser = parse_magnitude, allow_hyphen_values = true)]
        magnitude: f64,
        #[command(flatten)]
        fold: FoldArgs,
        #[command(flatten)]
        mesh: MeshArgs,
        #[command(flatten)]
        rerun: RerunArgs,
        /// Output folder.
        #[arg(short = 'o', long = "out", default_value = "out")]
        out: PathBuf,
    },
    /// The main job: fold a pattern, homogenize the folded cell, print K.
    #[command(allow_negative_numbers = true)]
    Run {
        /// Pattern file (TOML).
        pattern: PathBuf,
        /// Target folding magnitude: RMS crease angle \[deg\].
        #[arg(long, default_value_t = default_magnitude(), value_name = "DEG", value_parser = parse_magnitude, allow_hyphen_values = true)]
        magnitude: f64,
        #[command(flatten)]
        fold: FoldArgs,
        #[command(flatten)]
        mesh: MeshArgs,
        #[command(flatten)]
        homogenize: HomogenizeArgs,
        #[command(flatten)]
        accuracy: AccuracyArgs,
        #[command(flatten)]
        rerun: RerunArgs,
        /// Print one JSON object instead of text (with the settings used, as `settings`).
        #[arg(long)]
        json: bool,
        /// Also write the trajectory, last state and tiled OBJ into this folder.
        #[arg(short = 'o', long = "out")]
        out: Option<PathBuf>,
        /// Write the analysis plot (.png or .svg).
        #[arg(long, value_name = "FILE")]
        plot: Option<PathBuf>,
        /// Write each element's share of K (CSV: kind, rest position, distance to the nearest
        /// crease and crease vertex, the 21 entries K_ij, i <= j; the shares sum to K): where
        /// K's energy sits, and, compared between two meshes, where its error is made.
        #[arg(long, value_name = "FILE.csv")]
        energy_map: Option<PathBuf>,
    },
    /// Analyse a cell state or a stiffness: polar profiles, symmetry classes, coupling,
    /// centrosymmetry; optionally a Fig. 9-style plot.
    #[command(allow_negative_numbers = true)]
    Analyze {
        /// A cell state (.json) or the output of `homogenize --json` / `run --json`.
        input: PathBuf,
        #[command(flatten)]
        homogenize: HomogenizeArgs,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
        /// Write the plot (.png or .svg).
        #[arg(long, value_name = "FILE")]
        plot: Option<PathBuf>,
    },
    /// Sweep a library family's parameter or the folding magnitude: fold and homogenize each
    /// variant (in parallel), write a CSV and a plot of principal stiffness against the value.
    #[command(allow_negative_numbers = true)]
    Sweep {
        /// A library family (see `foldmat pattern --list`) or a pattern file (magnitude sweeps).
        input: String,
        /// NAME=START:STOP:COUNT to sweep, or NAME=VALUE to fix (families only).
        #[arg(long = "param", value_name = "NAME=RANGE")]
        params: Vec<String>,
        /// Folding magnitude \[deg\]: one value, or START:STOP:COUNT to sweep it.
        #[arg(long, default_value_t = default_magnitude().to_string(), value_name = "DEG_OR_RANGE")]
        magnitude: String,
        #[command(flatten)]
        fold: FoldArgs,
        #[command(flatten)]
        mesh: MeshArgs,
        #[command(flatten)]
        homogenize: HomogenizeArgs,
        #[command(flatten)]
        accuracy: AccuracyArgs,
        /// Output folder.
        #[arg(short = 'o', long = "out", default_value = "out")]
        out: PathBuf,
        /// Log every variant's result on the timeline `sweep_<param>`.
        #[command(flatten)]
        rerun: RerunArgs,
    },
    /// Run every pattern of a folder (default: patterns/) and write an overview image, an index
    /// page, a summary CSV and one Fig. 9-style row per pattern.
    #[command(allow_negative_numbers = true)]
    Gallery {
        /// Folder of pattern files.
        #[arg(long, default_value = "patterns")]
        patterns: PathBuf,
        /// Target folding magnitude: RMS crease angle \[deg\].
        #[arg(long, default_value_t = default_magnitude(), value_name = "DEG", value_parser = parse_magnitude, allow_hyphen_values = true)]
        magnitude: f64,
        #[command(flatten)]
        fold: FoldArgs,
        #[command(flatten)]
        mesh: MeshArgs,
        #[command(flatten)]
        homogenize: HomogenizeArgs,
        #[command(flatten)]
        accuracy: AccuracyArgs,
        /// Output folder.
        #[arg(short = 'o', long = "out", default_value = "out/gallery")]
        out: PathBuf,
    },
    /// Fold and homogenize one pattern on a sequence of meshes (edge length / sqrt 2 per
    /// level): K's error against a Richardson-extrapolated reference beside the time it took.
    /// Prints the table; writes NAME-convergence.csv, .json and a log-log plot of error
    /// against time.
    Converge {
        /// Pattern file (TOML).
        pattern: PathBuf,
        /// Target folding magnitude: RMS crease angle \[deg\].
        #[arg(long, default_value_t = default_magnitude(), value_name = "DEG")]
        magnitude: f64,
        /// Number of meshes (at least 3).
        #[arg(long, default_value_t = StudySettings::default().levels)]
        levels: usize,
        /// Edge length of the coarsest mesh \[m\] (default: the pattern's, or --edge-length).
        /// Every level is a member of the pattern's mesh family: on a graded mesh the grading
        /// slope scales with the edge length (the pattern's slope belongs to its edge length),
        /// so the whole size field refines by sqrt 2 per level.
        #[arg(long, value_name = "METRES")]
        coarsest_edge: Option<f64>,
        /// Run the study twice, with the mid-edge and with the paper's bending operator (each
        /// for the fold and for K), on one plot.
        #[arg(long)]
        compare_bending: bool,
        #[command(flatten)]
        fold: FoldArgs,
        #[command(flatten)]
        mesh: MeshArgs,
        #[command(flatten)]
        homogenize: HomogenizeArgs,
        /// Output folder.
        #[arg(short = 'o', long = "out", default_value = "out")]
        out: PathBuf,
    },
    /// Homogenize a flat pattern or a cell state into its plate stiffness K = [\[A, B\], \[B^T, D\]].
    #[command(allow_negative_numbers = true)]
    Homogenize {
        /// Pattern file (.toml, homogenized flat) or cell state (.json).
        input: PathBuf,
        #[command(flatten)]
        mesh: MeshArgs,
        #[command(flatten)]
        homogenize: HomogenizeArgs,
        #[command(flatten)]
        accuracy: AccuracyArgs,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
    /// The homogenized material as a finite plate against native-scale tiles of the folded
    /// cell under one load (paper Sec. 6.4): solves both (or one), prints the curvature each
    /// takes, the cell-centroid distance, energy and time per Newton step; `-o DIR` writes
    /// OBJ/PLY of each, an overlay PNG and the JSON.
    #[command(allow_negative_numbers = true)]
    Sheet {
        /// Pattern file (.toml, folded to --magnitude first) or folded cell state (.json).
        input: PathBuf,
        /// Cells along a and b, NxM.
        #[arg(long, default_value = "3x3")]
        tiles: String,
        /// The load: stretch:ANGLE:STRAIN, bend:ANGLE:DEG (the ends along ANGLE rotated by
        /// +-DEG/2 about the axis at ANGLE + 90 deg), twist:DEG, twist:ANGLE:DEG or
        /// pull-corner:LIFT (over the sheet size); angles in degrees.
        #[arg(long, value_name = "SPEC", allow_hyphen_values = true)]
        load: String,
        /// Solve the native tiles (with --homogenized: both; neither: both).
        #[arg(long)]
        native: bool,
        /// Solve the homogenized plate.
        #[arg(long)]
        homogenized: bool,
        /// Load increments after the unloaded solve.
        #[arg(long, default_value_t = RunSettings::default().sheet.load_steps, value_parser = |t: &str| settings_args::count_in(t, 1, 1000))]
        load_steps: usize,
        /// Triangles of the homogenized plate (about). Default: an edge length of one plate
        /// bending length sqrt(12 D/A) of the material, at least 112 triangles per tile.
        #[arg(long, value_parser = |t: &str| settings_args::count_in(t, 8, 2_000_000), conflicts_with = "plate_edge_length")]
        plate_triangles: Option<usize>,
        /// Edge length of the homogenized plate's grid \[m\] (instead of --plate-triangles).
        #[arg(long, value_name = "M", value_parser = settings_args::parse_edge_length)]
        plate_edge_length: Option<f64>,
        /// Target folding magnitude of a pattern: RMS crease angle \[deg\].
        #[arg(long, default_value_t = default_magnitude(), value_name = "DEG", value_parser = parse_magnitude, allow_hyphen_values = true)]
        magnitude: f64,
        #[command(flatten)]
        fold: FoldArgs,
        #[command(flatten)]
        mesh: MeshArgs,
        #[command(flatten)]
        homogenize: HomogenizeArgs,
        /// Output folder for native/homogenized .obj and .ply, overlay.png and sheet.json.
        #[arg(short = 'o', long = "out")]
        out: Option<PathBuf>,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Generate a built-in pattern family (`--list` shows families, parameters, symmetry).
    #[command(allow_negative_numbers = true)]
    Pattern {
        /// Family name, e.g. miura-ori.
        name: Option<String>,
        /// Parameter override NAME=VALUE (repeatable).
        #[arg(long = "param", value_name = "NAME=VALUE")]
        params: Vec<String>,
        /// Pattern file to write (TOML); without it the pattern is printed.
        #[arg(short, long, value_name = "FILE.toml")]
        output: Option<PathBuf>,
        /// List the families with their parameters and symmetry.
        #[arg(long)]
        list: bool,
        /// eggbox-grid only: also write the pressed egg-box (the flat mesh lifted onto the
        /// egg-box surface, depth 0.3 x side) as a cell state to homogenize.
        #[arg(long, value_name = "FILE.json")]
        pressed_state: Option<PathBuf>,
        /// Detect and print the symmetry of a pattern file (rotations and (glide) mirrors
        /// modulo the lattice that map creases onto creases with M/V kept).
        #[arg(long, value_name = "FILE.toml")]
        symmetry: Option<PathBuf>,
    },
    /// Open the desktop app: edit creases, watch the fold, live polar plots.
    View(view_cmd::ViewArgs),
    /// Import a crease file of another tool (SVG, FOLD): find its unit cell and write a pattern.
    Import {
        /// The file (.svg or .fold).
        input: PathBuf,
        /// Pattern file to write (TOML, atomically); without it the pattern is printed.
        #[arg(short, long, value_name = "PATTERN.toml")]
        output: Option<PathBuf>,
        /// The lattice in file units instead of detecting it.
        #[arg(long, value_name = "AX,AY,BX,BY", allow_hyphen_values = true)]
        lattice: Option<String>,
        /// File units: auto, m, cm, mm, in, pt, px (96 per inch) or px:SCALE (SCALE mm per unit).
        #[arg(long, default_value = "auto")]
        units: String,
        /// Matching tolerance, relative to the drawing's size [default: 1e-4, raised to
        /// twice the cells' match residual, up to 2e-3, for a drawing less precise than that].
        #[arg(long)]
        tolerance: Option<f64>,
        /// Ignore a cell that foldmat wrote into the file and detect it from the lines.
        #[arg(long)]
        detect: bool,
    },
    /// Export a pattern as a tiled SVG or FOLD crease pattern, or a folded cell state or a
    /// trajectory as FOLD frames or STL.
    Export {
        /// Pattern file (.toml), folded cell state (.json) or trajectory (.jsonl).
        input: PathBuf,
        /// Write a tiled SVG crease pattern (millimetres).
        #[arg(long, value_name = "FILE.svg")]
        svg: Option<PathBuf>,
        /// Write a FOLD file: the cell (1x1) or a tiled sheet; for a state or a trajectory, the
        /// flat frame and one folded frame per step.
        #[arg(long, value_name = "FILE.fold")]
        fold: Option<PathBuf>,
        /// Write the folded sheet of a state (a trajectory's last step) as binary STL.
        #[arg(long, value_name = "FILE.stl")]
        stl: Option<PathBuf>,
        /// Write the folded sheet of a state (a trajectory's last step) as glTF 2.0 (one
        /// self-contained .gltf, metres, y up).
        #[arg(long, value_name = "FILE.gltf")]
        gltf: Option<PathBuf>,
        /// Cells along a and b, NxM.
        #[arg(long, default_value = "1x1")]
        tiles: String,
        /// SVG line style: origami-simulator or cut.
        #[arg(long, default_value = "origami-simulator")]
        style: String,
    },
}

/// The settings a command's options describe: `RunSettings::default()` with the options
/// written in (every default lives there).
fn settings(
    mesh: Option<&MeshArgs>,
    fold: Option<(&FoldArgs, f64)>,
    homogenize: Option<&HomogenizeArgs>,
) -> RunSettings {
    let mut s = RunSettings::default();
    if let Some(m) = mesh {
        m.fill(&mut s);
    }
    if let Some((f, magnitude)) = fold {
        f.fill(magnitude, &mut s);
    }
    if let Some(h) = homogenize {
        h.fill(&mut s);
    }
    s
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Fold {
            pattern,
            magnitude,
            fold,
            mesh,
            rerun,
            out,
        } => {
            let s = settings(Some(&mesh), Some((&fold, magnitude)), None);
            fold_cmd::run(&pattern, &s, fold.quiet, &rerun, &out)
        }
        Command::Run {
            pattern,
            magnitude,
            fold,
            mesh,
            homogenize,
            accuracy,
            rerun,
            json,
            out,
            plot,
            energy_map,
        } => {
            let mut s = settings(Some(&mesh), Some((&fold, magnitude)), Some(&homogenize));
            accuracy.fill(&mut s)?;
            let outputs = run_cmd::RunOutputs {
                json,
                out: out.as_deref(),
                plot: plot.as_deref(),
                energy_map: energy_map.as_deref(),
                quiet: fold.quiet,
            };
            run_cmd::run(&pattern, &s, &outputs, &rerun)
        }
        Command::Sweep {
            input,
            params,
            magnitude,
            fold,
            mesh,
            homogenize,
            accuracy,
            out,
            rerun,
        } => {
            // The magnitude is each variant's (sweep_cmd parses the range).
            let mut s = settings(
                Some(&mesh),
                Some((&fold, default_magnitude())),
                Some(&homogenize),
            );
            accuracy.fill(&mut s)?;
            sweep_cmd::run(&input, &params, &magnitude, &s, fold.quiet, &out, &rerun)
        }
        Command::Gallery {
            patterns,
            magnitude,
            fold,
            mesh,
            homogenize,
            accuracy,
            out,
        } => {
            let mut s = settings(Some(&mesh), Some((&fold, magnitude)), Some(&homogenize));
            accuracy.fill(&mut s)?;
            gallery_cmd::run(&patterns, &out, &s, fold.quiet)
        }
        Command::Converge {
            pattern,
            magnitude,
            levels,
            coarsest_edge,
            compare_bending,
            fold,
            mesh,
            homogenize,
            out,
        } => {
            let mut s = settings(Some(&mesh), Some((&fold, magnitude)), Some(&homogenize));
            // A study is of K's discretization error: no per-level error estimate.
            s.accuracy.estimate = false;
            let study = StudySettings {
                levels,
                coarsest_edge_length: coarsest_edge,
                ..StudySettings::default()
            };
            let with = |b: BendingModel| {
                let mut s = s.clone();
                s.fold.bending = b;
                s.homogenize.bending = b;
                s
            };
            let runs = if compare_bending {
                vec![
                    converge_cmd::Labelled {
                        label: "mid-edge".into(),
                        settings: with(BendingModel::Midedge),
                    },
                    converge_cmd::Labelled {
                        label: "paper".into(),
                        settings: with(BendingModel::Paper),
                    },
                ]
            } else {
                let label = format!("fold {:?}, K {:?}", s.fold.bending, s.homogenize.bending)
                    .to_lowercase();
                vec![converge_cmd::Labelled { label, settings: s }]
            };
            converge_cmd::run(&pattern, &runs, &study, fold.quiet, &out)
        }
        Command::Analyze {
            input,
            homogenize,
            json,
            plot,
        } => analyze_cmd::run(
            &input,
            &settings(None, None, Some(&homogenize)),
            json,
            plot.as_deref(),
        ),
        Command::Mesh {
            pattern,
            obj,
            tiled_obj,
            tiles,
            mesh,
            json,
        } => mesh_cmd::run(
            &pattern,
            obj.as_deref(),
            tiled_obj.as_deref(),
            tiles,
            &settings(Some(&mesh), None, None),
            json,
        ),
        Command::Homogenize {
            input,
            mesh,
            homogenize,
            accuracy,
            json,
        } => {
            let mut s = settings(Some(&mesh), None, Some(&homogenize));
            accuracy.fill(&mut s)?;
            anyhow::ensure!(
                s.accuracy.tolerance.is_none(),
                "--quality / --tolerance refine a fold: use them with `run`"
            );
            homogenize_cmd::run(&input, &s, json)
        }
        Command::Sheet {
            input,
            tiles,
            load,
            native,
            homogenized,
            load_steps,
            plate_triangles,
            plate_edge_length,
            magnitude,
            fold,
            mesh,
            homogenize,
            out,
            json,
        } => {
            let mut s = settings(Some(&mesh), Some((&fold, magnitude)), Some(&homogenize));
            s.sheet.load_steps = load_steps;
            if plate_triangles.is_some() {
                s.sheet.plate_triangles = plate_triangles;
            }
            if plate_edge_length.is_some() {
                s.sheet.plate_edge_length = plate_edge_length;
            }
            sheet_cmd::run(
                &sheet_cmd::SheetArgs {
                    input: &input,
                    tiles: &tiles,
                    load: &load,
                    native,
                    homogenized,
                    out: out.as_deref(),
                    json,
                    quiet: fold.quiet,
                },
                &s,
            )
        }
        Command::Pattern {
            name,
            params,
            output,
            list,
            pressed_state,
            symmetry: Some(file),
        } => {
            anyhow::ensure!(
                name.is_none()
                    && params.is_empty()
                    && output.is_none()
                    && !list
                    && pressed_state.is_none(),
                "--symmetry takes a pattern file and nothing else"
            );
            pattern_cmd::symmetry(&file)
        }
        Command::Pattern {
            name,
            params,
            output,
            list,
            pressed_state,
            symmetry: None,
        } => pattern_cmd::run(
            name.as_deref(),
            &params,
            output.as_deref(),
            list,
            pressed_state.as_deref(),
        ),
        Command::View(args) => view_cmd::run(&args),
        Command::Import {
            input,
            output,
            lattice,
            units,
            tolerance,
            detect,
        } => import_cmd::run(&import_cmd::ImportArgs {
            input: &input,
            output: output.as_deref(),
            lattice: lattice.as_deref(),
            units: &units,
            tolerance,
            detect,
        }),
        Command::Export {
            input,
            svg,
            fold,
            stl,
            gltf,
            tiles,
            style,
        } => export_cmd::run(&export_cmd::ExportArgs {
            input: &input,
            svg: svg.as_deref(),
            fold: fold.as_deref(),
            stl: stl.as_deref(),
            gltf: gltf.as_deref(),
            tiles: &tiles,
            style: &style,
        }),
    }
}
