//! Subcommands of the `foldmat` command line (anyhow for errors; the library is typed).

mod analysis_report;
mod analyze_cmd;
mod fold_cmd;
mod gallery_cmd;
mod homogenize_cmd;
mod input;
mod mesh_cmd;
mod pattern_cmd;
mod report;
mod run_cmd;
mod sweep_cmd;
mod view_cmd;

use std::path::PathBuf;

use clap::{Parser, Subcommand};

/// foldmat: fold periodic origami crease patterns and homogenize them into plate stiffness.
#[derive(Parser, Debug)]
#[command(name = "foldmat", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Mesh a pattern's unit cell and print counts and quality; optionally write OBJ files.
    Mesh {
        /// Pattern file (TOML).
        pattern: PathBuf,
        /// Write the (flat) cell as OBJ.
        #[arg(long, value_name = "FILE.obj")]
        obj: Option<PathBuf>,
        /// Write a tiled k x k patch as OBJ (with --tiles).
        #[arg(long, value_name = "FILE.obj")]
        tiled_obj: Option<PathBuf>,
        /// Tiles per side of the tiled patch.
        #[arg(long, default_value_t = 3)]
        tiles: usize,
        /// Override the pattern's target edge length \[m\].
        #[arg(long, value_name = "METRES")]
        edge_length: Option<f64>,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Fold a flat pattern along its crease mode; write the trajectory, last state and a tiled OBJ.
    Fold {
        /// Pattern file (TOML).
        pattern: PathBuf,
        #[command(flatten)]
        fold: fold_cmd::FoldArgs,
        /// Output folder.
        #[arg(short = 'o', long = "out", default_value = "out")]
        out: PathBuf,
    },
    /// The main job: fold a pattern, homogenize the folded cell, print K.
    Run {
        /// Pattern file (TOML).
        pattern: PathBuf,
        #[command(flatten)]
        fold: fold_cmd::FoldArgs,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
        /// Also write the trajectory, last state and tiled OBJ into this folder.
        #[arg(short = 'o', long = "out")]
        out: Option<PathBuf>,
        /// Write the analysis plot (.png or .svg).
        #[arg(long, value_name = "FILE")]
        plot: Option<PathBuf>,
    },
    /// Analyse a cell state or a stiffness: polar profiles, symmetry classes, coupling,
    /// centrosymmetry; optionally a Fig. 9-style plot.
    Analyze {
        /// A cell state (.json) or the output of `homogenize --json` / `run --json`.
        input: PathBuf,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
        /// Write the plot (.png or .svg).
        #[arg(long, value_name = "FILE")]
        plot: Option<PathBuf>,
    },
    /// Sweep a library family's parameter or the folding magnitude: fold and homogenize each
    /// variant (in parallel), write a CSV and a plot of principal stiffness against the value.
    Sweep {
        /// A library family (see `foldmat pattern --list`) or a pattern file (magnitude sweeps).
        input: String,
        /// NAME=START:STOP:COUNT to sweep, or NAME=VALUE to fix (families only).
        #[arg(long = "param", value_name = "NAME=RANGE")]
        params: Vec<String>,
        /// Folding magnitude \[deg\]: one value, or START:STOP:COUNT to sweep it.
        #[arg(long, default_value = "60", value_name = "DEG_OR_RANGE")]
        magnitude: String,
        /// Crease mode to follow, by rank (0 = best agreement).
        #[arg(long, default_value_t = 0)]
        mode: usize,
        /// Driving method.
        #[arg(long, value_enum, default_value_t = foldmat::fold::FoldMethod::CreaseMode)]
        method: foldmat::fold::FoldMethod,
        /// Hide the progress bar.
        #[arg(long)]
        quiet: bool,
        /// Output folder.
        #[arg(short = 'o', long = "out", default_value = "out")]
        out: PathBuf,
        /// Log every variant's result on the timeline `sweep_<param>`.
        #[command(flatten)]
        rerun: fold_cmd::RerunArgs,
    },
    /// Run every pattern of a folder (default: patterns/) and write an overview image, an index
    /// page, a summary CSV and one Fig. 9-style row per pattern.
    Gallery {
        /// Folder of pattern files.
        #[arg(long, default_value = "patterns")]
        patterns: PathBuf,
        #[command(flatten)]
        fold: fold_cmd::FoldArgs,
        /// Output folder.
        #[arg(short = 'o', long = "out", default_value = "out/gallery")]
        out: PathBuf,
    },
    /// Homogenize a flat pattern or a cell state into its plate stiffness K = [\[A, B\], \[B^T, D\]].
    Homogenize {
        /// Pattern file (.toml, homogenized flat) or cell state (.json).
        input: PathBuf,
        /// Override the pattern's target edge length \[m\] (patterns only).
        #[arg(long, value_name = "METRES")]
        edge_length: Option<f64>,
        /// Plastic reset: `auto` (creases only unless that leaves K indefinite, then full),
        /// `creases-only`, or `full` (the state becomes stress free).
        #[arg(long, value_enum, default_value_t = foldmat::homogenize::PlasticReset::Auto)]
        reset: foldmat::homogenize::PlasticReset,
        /// Same as `--reset full`.
        #[arg(long, conflicts_with = "reset")]
        full_reset: bool,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Generate a built-in pattern family (`--list` shows families, parameters, symmetry).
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
    },
    /// Open the desktop app: edit creases, watch the fold, live polar plots.
    View(view_cmd::ViewArgs),
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Fold { pattern, fold, out } => fold_cmd::run(&pattern, &fold, &out),
        Command::Run {
            pattern,
            fold,
            json,
            out,
            plot,
        } => run_cmd::run(&pattern, &fold, json, out.as_ref(), plot.as_deref()),
        Command::Sweep {
            input,
            params,
            magnitude,
            mode,
            method,
            quiet,
            out,
            rerun,
        } => sweep_cmd::run(
            &input,
            &params,
            &magnitude,
            sweep_cmd::SweepOptions {
                mode,
                method,
                quiet,
            },
            &out,
            &rerun,
        ),
        Command::Gallery {
            patterns,
            fold,
            out,
        } => gallery_cmd::run(&patterns, &out, &fold),
        Command::Analyze { input, json, plot } => analyze_cmd::run(&input, json, plot.as_deref()),
        Command::Mesh {
            pattern,
            obj,
            tiled_obj,
            tiles,
            edge_length,
            json,
        } => mesh_cmd::run(
            &pattern,
            obj.as_deref(),
            tiled_obj.as_deref(),
            tiles,
            edge_length,
            json,
        ),
        Command::Homogenize {
            input,
            edge_length,
            reset,
            full_reset,
            json,
        } => {
            let reset = if full_reset {
                foldmat::homogenize::PlasticReset::Full
            } else {
                reset
            };
            homogenize_cmd::run(&input, edge_length, reset, json)
        }
        Command::Pattern {
            name,
            params,
            output,
            list,
            pressed_state,
        } => pattern_cmd::run(
            name.as_deref(),
            &params,
            output.as_deref(),
            list,
            pressed_state.as_deref(),
        ),
        Command::View(args) => view_cmd::run(&args),
    }
}
