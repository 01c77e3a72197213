//! `foldmat view`: the desktop app (cargo feature `app`).

use std::path::PathBuf;

/// Options of `foldmat view`.
#[derive(clap::Args, Debug, Clone)]
pub struct ViewArgs {
    /// Pattern file (TOML) to open; none opens an empty cell.
    #[arg(conflicts_with = "family")]
    pub pattern: Option<PathBuf>,
    /// Open on the default pattern of this library family (see `foldmat pattern --list`), with
    /// a slider per parameter.
    #[arg(long, value_name = "NAME")]
    pub family: Option<String>,
    /// Override the pattern's target edge length \[m\].
    #[arg(long, value_name = "METRES")]
    pub edge_length: Option<f64>,
    /// Fold this many steps at start-up (for scripted runs).
    #[arg(long, value_name = "N")]
    pub fold_steps: Option<usize>,
    /// Save a screenshot (PNG) once the fold and its analysis are shown.
    #[arg(long, value_name = "FILE.png")]
    pub screenshot: Option<PathBuf>,
    /// Exit after the screenshot.
    #[arg(long)]
    pub exit: bool,
    /// Accuracy a finished fold is refined to in the background (the plots then switch to the
    /// refined result): preview 10 %, standard 3 %, fine 1 % of K. A scripted screenshot waits
    /// for the refinement.
    #[arg(long, value_enum, default_value_t = foldmat::pipeline::estimate::Quality::Standard, conflicts_with = "no_refine")]
    pub refine: foldmat::pipeline::estimate::Quality,
    /// Do not refine finished folds (the plots stay the interactive preview).
    #[arg(long)]
    pub no_refine: bool,
    /// Log frame times to stderr once a second.
    #[arg(long)]
    pub frame_log: bool,
    /// Scripted runs: show the sheet scene under this load (bend:ANGLE:DEG, stretch:ANGLE:STRAIN,
    /// twist:DEG, pull-corner:LIFT) once the analysis is shown, before the screenshot.
    #[arg(long, value_name = "LOAD")]
    pub sheet: Option<String>,
    /// Scripted runs with --sheet: the plate only, without solving the native tiles.
    #[arg(long, requires = "sheet")]
    pub sheet_plate_only: bool,
    /// Window size in points, e.g. 1600x1000.
    #[arg(long, value_name = "WxH", default_value = "1600x1000")]
    pub size: String,
}

#[cfg(feature = "app")]
pub fn run(args: &ViewArgs) -> anyhow::Result<()> {
    let size = parse_size(&args.size)?;
    foldmat::app::gui::run(foldmat::app::gui::ViewOptions {
        pattern: args.pattern.clone(),
        edge_length: args.edge_length,
        fold_steps: args.fold_steps,
        screenshot: args.screenshot.clone(),
        exit: args.exit,
        refine: (!args.no_refine).then_some(args.refine),
        frame_log: args.frame_log || args.screenshot.is_some(),
        size,
        family: args.family.clone(),
        sheet: args.sheet.as_deref().map(str::parse).transpose()?,
        sheet_native: !args.sheet_plate_only,
    })
    .map_err(anyhow::Error::msg)
}

#[cfg(not(feature = "app"))]
pub fn run(_args: &ViewArgs) -> anyhow::Result<()> {
    anyhow::bail!(
        "the desktop app was not built in: rebuild with the `app` cargo feature (on by default)"
    )
}

#[cfg(feature = "app")]
fn parse_size(s: &str) -> anyhow::Result<[f32; 2]> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| anyhow::anyhow!("--size must look like 1600x1000, got {s:?}"))?;
    Ok([w.trim().parse()?, h.trim().parse()?])
}
