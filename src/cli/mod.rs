//! Subcommands of the `foldmat` command line (anyhow for errors; the library is typed).

mod homogenize_cmd;
mod input;
mod mesh_cmd;
mod pattern_cmd;
mod report;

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
    },
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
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
        Command::Pattern {
            name,
            params,
            output,
            list,
        } => pattern_cmd::run(name.as_deref(), &params, output.as_deref(), list),
    }
}
