//! Reporting of sweeps and the gallery: one summary row per pipeline run, CSV, and
//! `START:STOP:COUNT` range parsing.

use foldmat::pipeline::PatternResult;
use serde::Serialize;

/// One line of a sweep or gallery table.
#[derive(Clone, Debug, Default, Serialize)]
pub struct SummaryRow {
    /// Pattern name.
    pub pattern: String,
    /// Swept value (NaN when not a sweep).
    pub value: f64,
    /// Mesh vertices.
    pub vertices: usize,
    /// Folding magnitude reached \[deg\].
    pub fold_magnitude_deg: f64,
    /// Largest membrane strain of the folded state \[-\].
    pub max_membrane_strain: f64,
    /// Fold time \[s\].
    pub fold_time_s: f64,
    /// Largest / smallest directional membrane stiffness \[N/m\] and their directions \[deg\].
    pub k_mem_max: f64,
    pub k_mem_max_deg: f64,
    pub k_mem_min: f64,
    pub k_mem_min_deg: f64,
    /// Largest / smallest directional bending stiffness \[N m\] and their directions \[deg\].
    pub k_bend_max: f64,
    pub k_bend_max_deg: f64,
    pub k_bend_min: f64,
    pub k_bend_min_deg: f64,
    /// Membrane Poisson ratio extremes \[-\].
    pub nu_mem_min: f64,
    pub nu_mem_max: f64,
    /// Bending Poisson ratio extremes \[-\].
    pub nu_bend_min: f64,
    pub nu_bend_max: f64,
    /// |B| / sqrt(|A| |D|) \[-\].
    pub coupling_ratio: f64,
    /// Estimated relative error of K (max over blocks; NaN without an estimate).
    pub err_k_estimate: f64,
    /// Plastic reset applied before homogenizing (`creases-only` or `full`).
    pub reset: String,
    /// Symmetry classes of A and D.
    pub a_class: String,
    pub d_class: String,
    /// Centrosymmetry d_avg / L and verdict.
    pub centro_d_avg_over_l: f64,
    pub centrosymmetric: bool,
    /// Why this variant failed, if it did (the numbers are then NaN, written as empty CSV cells).
    pub error: String,
}

impl SummaryRow {
    /// The summary of a finished pipeline.
    pub fn of(pattern: &str, value: f64, r: &PatternResult) -> Self {
        let s = &r.analysis.summary;
        let class = |c: foldmat::analysis::symmetry::SymmetryClass| {
            serde_json::to_value(c)
                .ok()
                .and_then(|v| v.as_str().map(String::from))
                .unwrap_or_default()
        };
        let last = r.fold.last_step();
        Self {
            pattern: pattern.into(),
            value,
            vertices: r.meshed.quality.vertices,
            fold_magnitude_deg: last.fold_magnitude_deg,
            max_membrane_strain: last.strain.max,
            fold_time_s: r.fold.time_s,
            k_mem_max: s.membrane_stiffness_max.value,
            k_mem_max_deg: s.membrane_stiffness_max.alpha_deg,
            k_mem_min: s.membrane_stiffness_min.value,
            k_mem_min_deg: s.membrane_stiffness_min.alpha_deg,
            k_bend_max: s.bending_stiffness_max.value,
            k_bend_max_deg: s.bending_stiffness_max.alpha_deg,
            k_bend_min: s.bending_stiffness_min.value,
            k_bend_min_deg: s.bending_stiffness_min.alpha_deg,
            nu_mem_min: s.membrane_poisson_min.value,
            nu_mem_max: s.membrane_poisson_max.value,
            nu_bend_min: s.bending_poisson_min.value,
            nu_bend_max: s.bending_poisson_max.value,
            coupling_ratio: s.coupling_ratio,
            err_k_estimate: r.estimate.map_or(f64::NAN, |e| e.relative.k),
            reset: r.homogenized.reset.name().into(),
            a_class: class(r.analysis.membrane_symmetry.class),
            d_class: class(r.analysis.bending_symmetry.class),
            centro_d_avg_over_l: r.centrosymmetry.d_avg_over_l,
            centrosymmetric: r.centrosymmetry.centrosymmetric,
            error: String::new(),
        }
    }

    /// A row for a variant that failed.
    pub fn failed(pattern: &str, value: f64, error: String) -> Self {
        let nan = f64::NAN;
        Self {
            pattern: pattern.into(),
            value,
            fold_magnitude_deg: nan,
            max_membrane_strain: nan,
            fold_time_s: nan,
            k_mem_max: nan,
            k_mem_max_deg: nan,
            k_mem_min: nan,
            k_mem_min_deg: nan,
            k_bend_max: nan,
            k_bend_max_deg: nan,
            k_bend_min: nan,
            k_bend_min_deg: nan,
            nu_mem_min: nan,
            nu_mem_max: nan,
            nu_bend_min: nan,
            nu_bend_max: nan,
            coupling_ratio: nan,
            err_k_estimate: nan,
            centro_d_avg_over_l: nan,
            error,
            ..Default::default()
        }
    }
}

/// CSV text of summary rows (header line first; failed rows carry their error).
/// A CSV number: empty for the NaN of a failed variant (or of no swept value), so that no
/// non-finite number is written.
fn cell(x: f64) -> String {
    if x.is_finite() {
        x.to_string()
    } else {
        String::new()
    }
}

pub fn summary_csv(value_name: &str, rows: &[SummaryRow]) -> String {
    let mut out = format!(
        "pattern,{value_name},vertices,fold_magnitude_deg,max_membrane_strain,fold_time_s,k_mem_max_N_per_m,k_mem_max_deg,k_mem_min_N_per_m,k_mem_min_deg,k_bend_max_Nm,k_bend_max_deg,k_bend_min_Nm,k_bend_min_deg,nu_mem_min,nu_mem_max,nu_bend_min,nu_bend_max,coupling_ratio,err_K_estimate,reset,A_class,D_class,centro_d_avg_over_L,centrosymmetric,error\n"
    );
    for r in rows {
        out += &format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},\"{}\"\n",
            r.pattern,
            cell(r.value),
            r.vertices,
            cell(r.fold_magnitude_deg),
            cell(r.max_membrane_strain),
            cell(r.fold_time_s),
            cell(r.k_mem_max),
            cell(r.k_mem_max_deg),
            cell(r.k_mem_min),
            cell(r.k_mem_min_deg),
            cell(r.k_bend_max),
            cell(r.k_bend_max_deg),
            cell(r.k_bend_min),
            cell(r.k_bend_min_deg),
            cell(r.nu_mem_min),
            cell(r.nu_mem_max),
            cell(r.nu_bend_min),
            cell(r.nu_bend_max),
            cell(r.coupling_ratio),
            cell(r.err_k_estimate),
            r.reset,
            r.a_class,
            r.d_class,
            cell(r.centro_d_avg_over_l),
            r.centrosymmetric,
            r.error.replace('"', "'")
        );
    }
    out
}

/// Most values one `START:STOP:COUNT` range may ask for (each is a fold and a homogenization).
pub const MAX_RANGE_COUNT: usize = 1000;

/// Parses a range `START:STOP:COUNT` (2 to [`MAX_RANGE_COUNT`] values, both ends included)
/// or a single value.
pub fn parse_range(text: &str) -> Result<Vec<f64>, String> {
    let parts: Vec<&str> = text.split(':').collect();
    let num = |s: &str| {
        s.trim()
            .parse::<f64>()
            .map_err(|_| format!("{s:?} in {text:?} is not a number"))
            .and_then(|v| {
                if v.is_finite() {
                    Ok(v)
                } else {
                    Err(format!("{text:?}: not finite"))
                }
            })
    };
    match parts.as_slice() {
        [v] => Ok(vec![num(v)?]),
        [a, b, n] => {
            let (a, b) = (num(a)?, num(b)?);
            let n: usize = n
                .trim()
                .parse()
                .map_err(|_| format!("{n:?} in {text:?} is not a count"))?;
            if n < 2 {
                return Err(format!("{text:?}: a range needs at least 2 values"));
            }
            if n > MAX_RANGE_COUNT {
                return Err(format!(
                    "{text:?}: a range has at most {MAX_RANGE_COUNT} values (each is a fold and a homogenization), got {n}"
                ));
            }
            Ok((0..n)
                .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
                .collect())
        }
        _ => Err(format!(
            "{text:?}: expected START:STOP:COUNT or a single value"
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::parse_range;

    #[test]
    fn ranges_include_both_ends() {
        assert_eq!(
            parse_range("0:0.4:5").unwrap(),
            vec![0.0, 0.1, 0.2, 0.30000000000000004, 0.4]
        );
        assert_eq!(parse_range("60").unwrap(), vec![60.0]);
        assert!(parse_range("1:2").is_err());
        assert!(parse_range("1:2:1").is_err());
        assert!(parse_range("a:2:3").is_err());
    }
}
