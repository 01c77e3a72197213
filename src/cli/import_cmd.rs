//! `foldmat import`: a crease file of another tool (SVG, FOLD) to a pattern cell.

use std::path::Path;

use anyhow::Context;
use foldmat::exchange::{self, ImportOptions, LineKind, Units};

/// Options of `foldmat import`, as given on the command line.
pub struct ImportArgs<'a> {
    pub input: &'a Path,
    pub output: Option<&'a Path>,
    pub lattice: Option<&'a str>,
    pub units: &'a str,
    pub tolerance: Option<f64>,
    pub detect: bool,
}

pub fn run(args: &ImportArgs) -> anyhow::Result<()> {
    let mut opts = ImportOptions {
        units: Units::parse(args.units)?,
        tolerance: args
            .tolerance
            .unwrap_or(foldmat::exchange::cell::DEFAULT_TOLERANCE),
        adapt_tolerance: args.tolerance.is_none(),
        ..Default::default()
    };
    if let Some(l) = args.lattice {
        opts.lattice = Some(exchange::parse_lattice(l)?);
    }
    let mut d = exchange::read_drawing(args.input)?;
    if args.detect {
        d.exact = None;
        d.lattice = None;
    }
    let imported = exchange::import_drawing(&d, &opts)?;
    let r = &imported.report;
    let p = &imported.pattern;
    eprintln!(
        "{}: {} mountain/valley lines read{}",
        args.input.display(),
        r.creases_read,
        if r.dropped.is_empty() {
            String::new()
        } else {
            format!(
                "; not creases: {}",
                r.dropped
                    .iter()
                    .map(|(k, n)| format!(
                        "{n} {}",
                        match k {
                            LineKind::Boundary => "boundary (the outline)",
                            LineKind::Flat => "flat (dropped)",
                            LineKind::Undriven => "undriven/unassigned (dropped)",
                            LineKind::Join => "join (dropped)",
                            _ => "other",
                        }
                    ))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        }
    );
    eprintln!(
        "units: {:e} m per file unit ({})",
        r.metres_per_unit, r.units_source
    );
    eprintln!(
        "lattice ({}): a = ({:.6e}, {:.6e}) m, b = ({:.6e}, {:.6e}) m",
        r.lattice_source, r.lattice.a.x, r.lattice.a.y, r.lattice.b.x, r.lattice.b.y
    );
    if let Some(asked) = r.tolerance_raised_from {
        eprintln!(
            "tolerance: {:.2e} of the drawing's size (raised from {asked:.0e}: its cells match only to more than half of that; give --tolerance to fix it)",
            r.tolerance
        );
    }
    eprintln!(
        "match residual: {:.3e} m ({:.3e} of the cell size) over {} points{}",
        r.residual,
        r.relative_residual,
        r.points_compared,
        if r.points_missed > 0 {
            format!(
                "; {} translated points met no crease (the drawing's edges leave creases out)",
                r.points_missed
            )
        } else {
            String::new()
        }
    );
    eprintln!("cell: {} creases", p.creases.len());
    for (a, deg, n) in &r.fold_angles {
        eprintln!(
            "  fold angle from the file: {a:?} {deg:+.1} deg on {n} piece(s) (metadata; foldmat folds along its crease mode)"
        );
    }
    match args.output {
        Some(out) => {
            p.save(out)
                .with_context(|| format!("writing {}", out.display()))?;
            eprintln!("wrote {}", out.display());
        }
        None => print!("{}", p.to_toml_string()),
    }
    Ok(())
}
