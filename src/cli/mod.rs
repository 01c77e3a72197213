//! Subcommands of the `foldmat` command line (anyhow for errors; the library is typed).

mod fold_cmd;
mod homogenize_cmd;
mod input;
mod mesh_cmd;
mod report;
mod run_cmd;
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
        /// Override the pattern's target edge length [m].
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
    },
    /// Homogenize a flat pattern or a cell state into its plate stiffness K = [[A, B], [B^T, D]].
    Homogenize {
        /// Pattern file (.toml, homogenized flat) or cell state (.json).
        input: PathBuf,
        /// Override the pattern's target edge length [m] (patterns only).
        #[arg(long, value_name = "METRES")]
        edge_length: Option<f64>,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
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
        } => run_cmd::run(&pattern, &fold, json, out.as_ref()),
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
            json,
        } => homogenize_cmd::run(&input, edge_length, json),
        Command::View(args) => view_cmd::run(&args),
    }
}
