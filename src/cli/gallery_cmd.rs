//! `foldmat gallery`: run every shipped pattern (fold, homogenize, analyse), write its Fig. 9
//! row, one overview image stacking the rows, an index page and a summary CSV.

use super::out::outln;
use std::path::{Path, PathBuf};

use anyhow::Context;
use foldmat::pattern::{Pattern, write_atomic};
use foldmat::pipeline::{RunSettings, run_pattern};
use indicatif::ProgressBar;
use rayon::prelude::*;

use super::analysis_report::{Report, plot};
use super::summary::{SummaryRow, summary_csv};

pub fn run(dir: &Path, out: &Path, settings: &RunSettings, quiet: bool) -> anyhow::Result<()> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    anyhow::ensure!(!files.is_empty(), "{}: no pattern files", dir.display());
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let bar = if quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(files.len() as u64)
    };
    let results: Vec<(String, SummaryRow, Option<PathBuf>)> = files
        .par_iter()
        .map(|f| {
            let stem = f
                .file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or("pattern")
                .to_string();
            let outcome = (|| -> Result<(SummaryRow, PathBuf), String> {
                let p = Pattern::load(f).map_err(|e| e.to_string())?;
                if p.creases.is_empty() {
                    return Err("no creases to fold".into());
                }
                let r = run_pattern(&p, settings, &mut |_| true).map_err(|e| e.to_string())?;
                let row = SummaryRow::of(&stem, f64::NAN, &r);
                let png = out.join(format!("{stem}.png"));
                let report = Report {
                    analysis: r.analysis.clone(),
                    centrosymmetry: Some(r.centrosymmetry),
                };
                let title = format!(
                    "{stem}: folded to {:.0} deg, A {}, D {}",
                    row.fold_magnitude_deg, row.a_class, row.d_class
                );
                plot(
                    &png,
                    &report,
                    Some(&r.meshed.pattern),
                    &title,
                    Some((&r.meshed.mesh, &r.homogenized.relaxed)),
                )
                .map_err(|e| e.to_string())?;
                Ok((row, png))
            })();
            bar.inc(1);
            match outcome {
                Ok((row, png)) => (stem, row, Some(png)),
                Err(e) => (stem.clone(), SummaryRow::failed(&stem, f64::NAN, e), None),
            }
        })
        .collect();
    bar.finish_and_clear();
    let rows: Vec<SummaryRow> = results.iter().map(|r| r.1.clone()).collect();
    let csv = out.join("summary.csv");
    write_atomic(&csv, summary_csv("value", &rows).as_bytes())?;
    let images: Vec<&PathBuf> = results.iter().filter_map(|r| r.2.as_ref()).collect();
    let overview = out.join("overview.png");
    if !images.is_empty() {
        stack_images(&images, &overview)?;
    }
    let mut html = String::from(
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>foldmat gallery</title>\
         <style>body{font-family:sans-serif}td,th{padding:2px 8px;text-align:right}img{width:100%}</style></head><body>\
         <h1>foldmat gallery</h1><table><tr><th>pattern</th><th>vertices</th><th>magnitude [deg]</th><th>max strain</th>\
         <th>fold [s]</th><th>A</th><th>D</th><th>nu_mem</th><th>|B| ratio</th><th>centrosymmetric</th><th>error</th></tr>",
    );
    for (stem, r, _) in &results {
        html += &format!(
            "<tr><td><a href=\"#{stem}\">{stem}</a></td><td>{}</td><td>{:.1}</td><td>{:.2e}</td><td>{:.1}</td><td>{}</td><td>{}</td><td>{:.2} .. {:.2}</td><td>{:.2e}</td><td>{}</td><td>{}</td></tr>",
            r.vertices,
            r.fold_magnitude_deg,
            r.max_membrane_strain,
            r.fold_time_s,
            r.a_class,
            r.d_class,
            r.nu_mem_min,
            r.nu_mem_max,
            r.coupling_ratio,
            r.centrosymmetric,
            html_escape(&r.error)
        );
    }
    html += "</table>";
    for (stem, _, png) in &results {
        if let Some(p) = png {
            html += &format!(
                "<h2 id=\"{stem}\">{stem}</h2><img src=\"{}\">",
                p.file_name().unwrap().to_string_lossy()
            );
        }
    }
    html += "</body></html>\n";
    let index = out.join("index.html");
    write_atomic(&index, html.as_bytes())?;
    for (stem, r, _) in &results {
        if r.error.is_empty() {
            outln!(
                "{stem:>28} | {:5} vertices | {:5.1} deg | max strain {:.2e} | {:6.1} s | A {:<12} D {:<12} | nu_mem {:+.2} .. {:+.2}",
                r.vertices,
                r.fold_magnitude_deg,
                r.max_membrane_strain,
                r.fold_time_s,
                r.a_class,
                r.d_class,
                r.nu_mem_min,
                r.nu_mem_max
            );
        } else {
            outln!("{stem:>28} | failed: {}", r.error);
        }
    }
    outln!(
        "wrote {}, {}, {}",
        index.display(),
        overview.display(),
        csv.display()
    );
    Ok(())
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Stacks PNG rows vertically into one image (scaled to a common width), written atomically.
fn stack_images(paths: &[&PathBuf], out: &Path) -> anyhow::Result<()> {
    let width = 1800u32;
    let rows: Vec<image::RgbaImage> = paths
        .iter()
        .map(|p| {
            let img = image::open(p)
                .with_context(|| format!("reading {}", p.display()))?
                .to_rgba8();
            let h = (img.height() as f64 * width as f64 / img.width() as f64).round() as u32;
            Ok(image::imageops::resize(
                &img,
                width,
                h.max(1),
                image::imageops::FilterType::Triangle,
            ))
        })
        .collect::<anyhow::Result<_>>()?;
    let height: u32 = rows.iter().map(|r| r.height()).sum();
    let mut canvas = image::RgbaImage::from_pixel(width, height, image::Rgba([255, 255, 255, 255]));
    let mut y = 0;
    for r in &rows {
        image::imageops::overlay(&mut canvas, r, 0, y as i64);
        y += r.height();
    }
    let tmp = out.with_extension("png.tmp");
    canvas
        .save_with_format(&tmp, image::ImageFormat::Png)
        .with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, out).with_context(|| format!("writing {}", out.display()))?;
    Ok(())
}
