//! Crease modes (paper Sec. 4.2, eqs. 3-5): the smallest generalized eigenmodes H v = lambda M v
//! of the shell with free creases, mapped to crease-angle space c = J v, oriented and ranked by
//! their agreement with the M/V assignment.

use serde::Serialize;

use crate::mesh::PeriodicMesh;
use crate::shell::Order;
use crate::shell::config::CellConfig;
use crate::shell::dihedral;
use crate::shell::energy::ShellSystem;
use crate::solve::{
    EigenError, EigenSettings, SolveError, SparseLdlt, SparserLdlt, smallest_eigenpairs_with,
};

/// Lumped (diagonal) mass in the reduced unknowns of a system: each vertex carries a third of
/// the area of its triangles divided by the cell area (so the sheet has unit mass), each of the
/// three tiling unknowns the cell's mass (DESIGN §5.1), the mid-edge normal tilts none (the
/// eigensolver handles massless unknowns exactly). Dimensionless; only the shape of M
/// matters for the modes.
pub fn lumped_mass(mesh: &PeriodicMesh, system: &ShellSystem) -> Vec<f64> {
    let cell = mesh.lattice.signed_area().abs();
    let mut vertex = vec![0.0; mesh.vertex_count()];
    for t in 0..mesh.triangles.len() {
        let a = mesh.rest_area(t) / cell;
        for c in mesh.triangles[t] {
            vertex[c.vertex as usize] += a / 3.0;
        }
    }
    let dofs = system.dofs();
    // Tiling unknowns: the cell's mass; mid-edge normal tilts: massless (DESIGN §4.2).
    let mut m: Vec<f64> = (0..dofs.len())
        .map(|d| if dofs.is_edge_dof(d) { 0.0 } else { 1.0 })
        .collect();
    for (v, mv) in vertex.iter().enumerate() {
        if let Some(b) = dofs.vertex_dof(v as u32) {
            for k in 0..3 {
                m[b as usize + k] = *mv;
            }
        }
    }
    m
}

/// Crease moments `L_e s_e` that follow the assignment (edge length times M/V sign), in
/// `ShellSystem::crease_edges` order.
fn assignment_moments(mesh: &PeriodicMesh, system: &ShellSystem) -> Vec<f64> {
    system
        .crease_edges()
        .iter()
        .map(|&e| {
            let ed = mesh.edges[e as usize];
            let l = (mesh.rest_corner(ed.ends[1]) - mesh.rest_corner(ed.ends[0])).length();
            l * ed.crease.expect("crease edge").assignment.sign()
        })
        .collect()
}

/// One crease mode.
#[derive(Clone, Debug, Serialize)]
pub struct CreaseMode {
    /// Rank by agreement (0 = best).
    pub rank: usize,
    /// Index of the eigenpair (0 = smallest eigenvalue).
    pub eigen_index: usize,
    /// Generalized eigenvalue lambda (M is unit-mass, so lambda is in J per m^2 of mode).
    pub eigenvalue: f64,
    /// Agreement with the M/V assignment: the length-weighted cosine between c and the sign
    /// vector s (s_e = +1 valley, -1 mountain), in \[0, 1\] after orientation; 1 means every crease
    /// moves as assigned, by the same amount.
    pub agreement: f64,
    /// The eigenpairs this mode combines (one, or a cluster of equal eigenvalues); empty for
    /// the assignment response.
    pub combined_from: Vec<usize>,
    /// Where the mode comes from.
    pub source: ModeSource,
    /// Crease angle rates c = J v per crease edge (in `ShellSystem::crease_edges` order),
    /// oriented to agree with the assignment and scaled to an RMS of 1 mrad.
    pub c: Vec<f64>,
    /// On a symmetric mesh, the fraction of `c` in the symmetric subspace (1: the mode has the
    /// pattern's symmetry; near 0: it breaks it); `None` elsewhere.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub symmetric_fraction: Option<f64>,
    /// A one-line picture: per pattern crease, its assignment letter when it moves as assigned
    /// (upper case), lower case when it moves against it, '.' when it barely moves (see
    /// [`short_picture`] for text).
    pub picture: String,
}

/// Longest [`CreaseMode::picture`] that [`short_picture`] shows letter by letter.
pub const PICTURE_LETTERS: usize = 64;

/// A mode's picture for a line of text: the picture itself up to [`PICTURE_LETTERS`] creases,
/// else its counts ("1,204 M + 812 V as assigned, 37 m + 20 v against, 951 barely move, of
/// 3,024"), since a drawing with thousands of creases makes a line no one can read.
pub fn short_picture(picture: &str) -> String {
    let n = picture.chars().count();
    if n <= PICTURE_LETTERS {
        return picture.to_owned();
    }
    let count = |c: char| picture.chars().filter(|&x| x == c).count();
    format!(
        "{} M + {} V as assigned, {} m + {} v against, {} barely move, of {n}",
        count('M'),
        count('V'),
        count('m'),
        count('v'),
        count('.')
    )
}

/// Where a crease mode comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ModeSource {
    /// One eigenpair.
    Eigenmode,
    /// The combination within a cluster of (near-)equal eigenvalues that best matches the
    /// assignment.
    Cluster,
    /// The linear response `v = H^{-1} J^T L s` to folding moments that follow the assignment
    /// (`L` the crease edge lengths, `s` the signs): every mode enters weighted by its overlap
    /// with the assignment over its stiffness, so a symmetric pattern gets a symmetric
    /// direction even when its softest modes come in degenerate pairs that break the symmetry
    /// one by one. Where `H` has a mechanism (a zero eigenvalue) or is indefinite it is
    /// `(H - sigma M)^{-1} J^T L s` with the eigensolver's small negative shift `sigma`: the
    /// mechanism's best-matching direction.
    AssignmentResponse,
}

/// RMS the crease modes are scaled to \[rad\]: with the paper's s = 30, a folding step then
/// advances the crease angles by about 30 c, i.e. an RMS of 30 mrad (1.7 degrees).
pub const MODE_RMS: f64 = 1e-3;

/// Calls `f(i, dof, d theta_i / d dof)` for every crease edge `i` (in
/// `ShellSystem::crease_edges` order) and every reduced unknown its dihedral angle depends on:
/// the entries of the crease Jacobian J at `config`.
fn for_each_jacobian_entry(
    system: &ShellSystem,
    config: &CellConfig,
    mut f: impl FnMut(usize, usize, f64),
) -> Result<(), crate::shell::ShellError> {
    let dofs = system.dofs();
    for i in 0..system.crease_edges().len() {
        let cs = system.crease_stencil(i);
        let (_, g) = dihedral::angle_gradient(&config.corners(cs))?;
        for (k, c) in cs.iter().enumerate() {
            for axis in 0..3 {
                let (terms, n) = dofs.corner_terms(*c, axis);
                for t in &terms[..n] {
                    f(i, t.dof as usize, g[3 * k + axis] * t.coef);
                }
            }
        }
    }
    Ok(())
}

/// J v: the first-order crease-angle change of a reduced displacement v.
pub fn crease_rates(
    system: &ShellSystem,
    config: &CellConfig,
    v: &[f64],
) -> Result<Vec<f64>, crate::shell::ShellError> {
    let mut rates = vec![0.0; system.crease_edges().len()];
    for_each_jacobian_entry(system, config, |i, dof, j| rates[i] += j * v[dof])?;
    Ok(rates)
}

/// J^T w: the generalized forces of crease moments `w` (one per crease edge, in
/// `ShellSystem::crease_edges` order), the transpose of [`crease_rates`].
pub fn crease_moment_forces(
    system: &ShellSystem,
    config: &CellConfig,
    w: &[f64],
) -> Result<Vec<f64>, crate::shell::ShellError> {
    let mut forces = vec![0.0; system.dofs().len()];
    for_each_jacobian_entry(system, config, |i, dof, j| forces[dof] += j * w[i])?;
    Ok(forces)
}

/// Below this fraction of the eigensolver's shift `|sigma|` the smallest eigenvalue counts as
/// a mechanism (round-off zero), and the assignment response keeps the shift.
const MECHANISM_EIGENVALUE: f64 = 1e-2;

/// The static assignment response `H^-1 J^T L s` (`forces`) where `H` has no mechanism: its
/// smallest eigenvalue is above [`MECHANISM_EIGENVALUE`] `|sigma|` and `H` factors positive
/// definite. `None` otherwise (a mechanism, or `H` indefinite at a folded state): the caller
/// keeps the shifted response `(H - sigma M)^-1 J^T L s`.
///
/// The shifted response depends on the gauge: `M` is a mass in the gauge-fixed unknowns
/// (vertex 0 pinned, `t_a` along `a`, the tiling unknowns with the cell's mass each), which no
/// symmetry of the pattern maps onto itself once the rigid motion that restores the gauge is
/// composed in, so `sigma M` breaks the group (on the symmetric spiral-4 mesh the shifted
/// response was 97.2 % symmetric at the shipped edge, 99.91 % at twice it). At the rest state
/// `H` and `J^T L s` are invariant under rigid motions, so `H^-1 J^T L s` moves the creases
/// the same in every gauge, and on a symmetric mesh it is symmetric to round-off.
fn static_response(
    ldlt: &mut SparseLdlt,
    hess: &[f64],
    pairs: &crate::solve::EigenPairs,
    mut forces: Vec<f64>,
) -> Option<Vec<f64>> {
    let lowest = *pairs.values.first()?;
    if !(pairs.shift < 0.0 && lowest > MECHANISM_EIGENVALUE * pairs.shift.abs()) {
        return None;
    }
    let inertia = ldlt.factorize(hess).ok()?;
    if !inertia.is_positive_definite() {
        return None;
    }
    ldlt.solve_vec(&mut forces).ok()?;
    forces.iter().all(|x| x.is_finite()).then_some(forces)
}

/// The Rayleigh quotient `v^T H v / v^T M v` of a response `v` (`None` when not finite).
fn rayleigh_quotient(system: &ShellSystem, hess: &[f64], mass: &[f64], v: &[f64]) -> Option<f64> {
    let mut hv = vec![0.0; v.len()];
    system.pattern().mul_vec(hess, v, &mut hv);
    let vhv: f64 = v.iter().zip(&hv).map(|(a, b)| a * b).sum();
    let vmv: f64 = v.iter().zip(mass).map(|(a, m)| a * a * m).sum();
    let q = vhv / vmv;
    q.is_finite().then_some(q)
}

/// A crease-angle direction before orientation, scaling and ranking.
struct Candidate {
    eigen_index: usize,
    eigenvalue: f64,
    c: Vec<f64>,
    combined_from: Vec<usize>,
    source: ModeSource,
}

/// Why the crease modes could not be computed.
#[derive(Debug, thiserror::Error)]
pub enum ModeError {
    /// The pattern has no crease edges.
    #[error("the pattern has no creases to fold")]
    NoCreases,
    /// An element could not be evaluated.
    #[error(transparent)]
    Element(#[from] crate::shell::assembly::ElementError),
    /// A kernel failed.
    #[error(transparent)]
    Shell(#[from] crate::shell::ShellError),
    /// The eigensolver failed.
    #[error("crease-mode eigensolver: {0}")]
    Eigen(#[from] EigenError),
    /// The symbolic factorization of the system failed.
    #[error("crease-mode factorization: {0}")]
    Symbolic(#[from] SolveError),
    /// No mode moves the creases.
    #[error("none of the {0} smallest modes moves the creases")]
    NoCreaseMotion(usize),
}

/// Computes the `count` smallest modes of `system` (whose creases should be free) at `config`
/// and returns them as crease modes, ranked by agreement with the assignment.
pub fn crease_modes(
    mesh: &PeriodicMesh,
    system: &mut ShellSystem,
    config: &CellConfig,
    count: usize,
) -> Result<Vec<CreaseMode>, ModeError> {
    if system.crease_edges().is_empty() {
        return Err(ModeError::NoCreases);
    }
    let mut ldlt = SparseLdlt::new(system.pattern().clone())?;
    crease_modes_with(mesh, system, config, count, &mut ldlt)
}

/// As [`crease_modes`], with the symbolic factorization `ldlt` of `system.pattern()` (built
/// once, e.g. shared with the fold steps). At the flat rest state the modes are computed on a
/// factorization of the Hessian's non-zero part ([`SparseLdlt::sparser_for`]) and `ldlt` is
/// left as it was; elsewhere it is left holding a numeric factorization.
pub fn crease_modes_with(
    mesh: &PeriodicMesh,
    system: &mut ShellSystem,
    config: &CellConfig,
    count: usize,
    ldlt: &mut SparseLdlt,
) -> Result<Vec<CreaseMode>, ModeError> {
    if system.crease_edges().is_empty() {
        return Err(ModeError::NoCreases);
    }
    let hess = hessian(system, config)?;
    // At the flat rest state the in-plane and out-of-plane unknowns decouple exactly: the
    // eigensolver's factorizations (two or three) then run on the Hessian's non-zero part.
    match ldlt.sparser_for(&hess)? {
        Some(sparser) => modes_on_part(mesh, system, config, count, &hess, sparser),
        None => modes_from(mesh, system, config, count, &hess, ldlt, &hess),
    }
}

/// As [`crease_modes_with`] at a state whose Hessian's non-zero part is sparse enough to
/// factor alone without comparing it with the full pattern's factor
/// ([`SparseLdlt::sparser_of`]: the flat rest state), needing no analysis of the full
/// pattern; `None` where it is not (then call [`crease_modes_with`]). The fold runs it beside
/// the full pattern's analysis, which its steps need.
pub fn crease_modes_at_rest(
    mesh: &PeriodicMesh,
    system: &mut ShellSystem,
    config: &CellConfig,
    count: usize,
) -> Result<Option<Vec<CreaseMode>>, ModeError> {
    if system.crease_edges().is_empty() {
        return Err(ModeError::NoCreases);
    }
    let hess = hessian(system, config)?;
    match SparseLdlt::sparser_of(system.pattern(), &hess)? {
        Some(sparser) => modes_on_part(mesh, system, config, count, &hess, sparser).map(Some),
        None => Ok(None),
    }
}

/// [`modes_from`] with the factorization `sparser` of the Hessian's non-zero part.
fn modes_on_part(
    mesh: &PeriodicMesh,
    system: &ShellSystem,
    config: &CellConfig,
    count: usize,
    hess: &[f64],
    mut sparser: SparserLdlt,
) -> Result<Vec<CreaseMode>, ModeError> {
    let values = sparser.gather(hess);
    modes_from(
        mesh,
        system,
        config,
        count,
        hess,
        &mut sparser.ldlt,
        &values,
    )
}

/// The Hessian of `system` at `config`, in its pattern's order.
fn hessian(system: &mut ShellSystem, config: &CellConfig) -> Result<Vec<f64>, ModeError> {
    let mut grad = vec![0.0; system.dofs().len()];
    let mut hess = vec![0.0; system.pattern().nnz()];
    system.evaluate(config, Order::Hessian, &mut grad, Some(&mut hess))?;
    Ok(hess)
}

/// The crease modes from the Hessian `hess` of `system` at `config`, its eigenproblem solved
/// with `ldlt`, a symbolic factorization of the matrix `solver_hess` (`hess` itself or its
/// non-zero part).
fn modes_from(
    mesh: &PeriodicMesh,
    system: &ShellSystem,
    config: &CellConfig,
    count: usize,
    hess: &[f64],
    ldlt: &mut SparseLdlt,
    solver_hess: &[f64],
) -> Result<Vec<CreaseMode>, ModeError> {
    let n = system.dofs().len();
    let mass = lumped_mass(mesh, system);
    // The assignment response (H - sigma M)^-1 J^T L s is solved with the eigensolver's own
    // factorization at its shift sigma.
    let moments = assignment_moments(mesh, system);
    let forces = crease_moment_forces(system, config, &moments)?;
    let mut extra = [forces.clone()];
    let pairs = smallest_eigenpairs_with(
        ldlt,
        solver_hess,
        &mass,
        &EigenSettings::with_count(count.min(n)),
        &mut extra,
    )?;
    let [shifted_response] = extra;
    let response = static_response(ldlt, solver_hess, &pairs, forces).unwrap_or(shifted_response);
    let edges: Vec<_> = system
        .crease_edges()
        .iter()
        .map(|&e| mesh.edges[e as usize])
        .collect();
    let lengths: Vec<f64> = edges
        .iter()
        .map(|e| (mesh.rest_corner(e.ends[1]) - mesh.rest_corner(e.ends[0])).length())
        .collect();
    let signs: Vec<f64> = edges
        .iter()
        .map(|e| e.crease.expect("crease edge").assignment.sign())
        .collect();
    let total: f64 = lengths.iter().sum();
    let weighted_dot = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .zip(&lengths)
            .map(|((x, y), l)| l * x * y)
            .sum::<f64>()
            / total
    };
    let raw: Vec<Vec<f64>> = pairs
        .vectors
        .iter()
        .map(|v| crease_rates(system, config, v))
        .collect::<Result<_, _>>()?;
    // Candidates: every eigenmode, and for every cluster of (near-)equal eigenvalues the
    // combination in its span that best matches the assignment (its eigenbasis is arbitrary:
    // the flat Miura-ori has a two-dimensional null space, of which only one direction folds
    // every crease as assigned).
    let mut candidates: Vec<Candidate> = raw
        .iter()
        .enumerate()
        .map(|(i, c)| Candidate {
            eigen_index: i,
            eigenvalue: pairs.values[i],
            c: c.clone(),
            combined_from: vec![i],
            source: ModeSource::Eigenmode,
        })
        .collect();
    for cluster in degenerate_clusters(&pairs.values) {
        if cluster.len() < 2 {
            continue;
        }
        // Least squares min |C a - s|_L over the cluster's crease vectors C.
        let m = cluster.len();
        let mut gram = vec![vec![0.0; m]; m];
        let mut rhs = vec![0.0; m];
        for (a, &i) in cluster.iter().enumerate() {
            rhs[a] = weighted_dot(&raw[i], &signs);
            for (b, &j) in cluster.iter().enumerate() {
                gram[a][b] = weighted_dot(&raw[i], &raw[j]);
            }
        }
        if let Some(alpha) = solve_small_spd(gram, rhs) {
            let mut c = vec![0.0; lengths.len()];
            for (a, &i) in cluster.iter().enumerate() {
                for (ce, re) in c.iter_mut().zip(&raw[i]) {
                    *ce += alpha[a] * re;
                }
            }
            let lambda = cluster
                .iter()
                .map(|&i| pairs.values[i])
                .fold(f64::NEG_INFINITY, f64::max);
            candidates.push(Candidate {
                eigen_index: cluster[0],
                eigenvalue: lambda,
                c,
                combined_from: cluster.clone(),
                source: ModeSource::Cluster,
            });
        }
    }
    if let Some(quotient) = rayleigh_quotient(system, hess, &mass, &response) {
        let c = crease_rates(system, config, &response)?;
        candidates.push(Candidate {
            eigen_index: 0,
            eigenvalue: quotient,
            c,
            combined_from: vec![],
            source: ModeSource::AssignmentResponse,
        });
    }
    let mut modes = Vec::new();
    for Candidate {
        eigen_index,
        eigenvalue,
        mut c,
        combined_from,
        source,
    } in candidates
    {
        let norm2 = weighted_dot(&c, &c);
        let rms = norm2.sqrt();
        if !(rms > 0.0) || !rms.is_finite() {
            continue;
        }
        // Cosine between c and the assignment signs, length weighted.
        let mut agreement = weighted_dot(&c, &signs) / (rms * weighted_dot(&signs, &signs).sqrt());
        let flip = if agreement < 0.0 { -1.0 } else { 1.0 };
        agreement *= flip;
        for x in c.iter_mut() {
            *x *= flip * MODE_RMS / rms;
        }
        let picture = picture(mesh, system.crease_edges(), &c);
        modes.push(CreaseMode {
            rank: 0,
            eigen_index,
            eigenvalue,
            agreement,
            c,
            picture,
            combined_from,
            source,
            symmetric_fraction: None,
        });
    }
    if modes.is_empty() {
        return Err(ModeError::NoCreaseMotion(pairs.values.len()));
    }
    // Rank by agreement in bands of 0.02 (closer agreements are a tie), then by eigenvalue:
    // among modes that move the creases alike, the softest comes first.
    let band = |a: f64| (a / 0.02).floor() as i64;
    modes.sort_by(|a, b| {
        band(b.agreement)
            .cmp(&band(a.agreement))
            .then(a.eigenvalue.total_cmp(&b.eigenvalue))
    });
    for (r, m) in modes.iter_mut().enumerate() {
        m.rank = r;
    }
    Ok(modes)
}

fn picture(mesh: &PeriodicMesh, edges: &[u32], c: &[f64]) -> String {
    let ncrease = edges
        .iter()
        .map(|&e| mesh.edges[e as usize].crease.unwrap().crease as usize + 1)
        .max()
        .unwrap_or(0);
    let mut sum = vec![0.0; ncrease];
    let mut count = vec![0usize; ncrease];
    let mut assignment = vec![None; ncrease];
    for (&e, &ci) in edges.iter().zip(c) {
        let tag = mesh.edges[e as usize].crease.unwrap();
        sum[tag.crease as usize] += ci;
        count[tag.crease as usize] += 1;
        assignment[tag.crease as usize] = Some(tag.assignment);
    }
    let means: Vec<f64> = sum
        .iter()
        .zip(&count)
        .map(|(s, &n)| if n > 0 { s / n as f64 } else { 0.0 })
        .collect();
    let big = means.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    means
        .iter()
        .zip(&assignment)
        .map(|(m, a)| match a {
            None => ' ',
            Some(_) if m.abs() < 0.1 * big => '.',
            Some(a) => {
                let letter = if matches!(a, crate::pattern::Assignment::Mountain) {
                    'M'
                } else {
                    'V'
                };
                if m * a.sign() > 0.0 {
                    letter
                } else {
                    letter.to_ascii_lowercase()
                }
            }
        })
        .collect()
}

/// Groups ascending eigenvalues into clusters of nearly equal values: neighbours within 5 % of
/// each other (symmetric patterns have degenerate mode pairs, which an unstructured mesh splits
/// by about a percent), or both within 1e-6 of the largest magnitude of zero (mechanisms).
fn degenerate_clusters(values: &[f64]) -> Vec<Vec<usize>> {
    let scale = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut out: Vec<Vec<usize>> = Vec::new();
    for (i, v) in values.iter().enumerate() {
        match out.last_mut() {
            Some(last)
                if {
                    let u = values[*last.last().unwrap()];
                    (v - u).abs() <= 1e-6 * scale || (v - u).abs() <= 0.05 * v.abs().max(u.abs())
                } =>
            {
                last.push(i)
            }
            _ => out.push(vec![i]),
        }
    }
    out
}

/// Solves a small symmetric positive (semi)definite system by Cholesky with a relative pivot
/// floor; `None` when it is singular.
fn solve_small_spd(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let n = b.len();
    let scale = (0..n).fold(0.0f64, |m, i| m.max(a[i][i]));
    for j in 0..n {
        let mut d = a[j][j];
        for k in 0..j {
            d -= a[j][k] * a[j][k];
        }
        if !(d > 1e-12 * scale) {
            return None;
        }
        let d = d.sqrt();
        a[j][j] = d;
        for i in j + 1..n {
            let mut v = a[i][j];
            for k in 0..j {
                v -= a[i][k] * a[j][k];
            }
            a[i][j] = v / d;
        }
    }
    for i in 0..n {
        for k in 0..i {
            b[i] -= a[i][k] * b[k];
        }
        b[i] /= a[i][i];
    }
    for i in (0..n).rev() {
        for k in i + 1..n {
            b[i] -= a[k][i] * b[k];
        }
        b[i] /= a[i][i];
    }
    Some(b)
}

#[cfg(test)]
mod picture_tests {
    use super::{PICTURE_LETTERS, short_picture};

    #[test]
    fn a_long_picture_is_told_by_its_counts() {
        assert_eq!(short_picture("MVVmMv."), "MVVmMv.");
        let long = format!("{}{}{}", "M".repeat(40), "v".repeat(20), ".".repeat(10));
        assert!(long.len() > PICTURE_LETTERS);
        assert_eq!(
            short_picture(&long),
            "40 M + 0 V as assigned, 0 m + 20 v against, 10 barely move, of 70"
        );
    }
}
