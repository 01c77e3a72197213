//! Fill-reducing orderings for [`super::SparseLdlt`].
//!
//! Nested dissection (METIS `METIS_NodeND`, vendored by `metis-sys`) works on the *compressed*
//! graph of the pattern: unknowns with the same closed neighbourhood (the three coordinates of
//! a vertex) are one node weighted by their count, so the ordering is the vertex graph's
//! (plus one node per mid-edge unknown), expanded back to the unknowns. Nodes adjacent to a
//! large share of the graph (the tiling unknowns of a periodic cell) are taken out of the
//! dissection and ordered last, where a dense row belongs.

use super::SymmetricPattern;

/// Which fill-reducing ordering the symbolic factorization uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum OrderingMethod {
    /// Nested dissection on the compressed graph for patterns of at least
    /// [`NESTED_DISSECTION_MIN_DIM`] unknowns, approximate minimum degree below.
    #[default]
    Auto,
    /// faer's approximate minimum degree on the scalar pattern.
    Amd,
    /// Nested dissection (METIS) on the compressed graph.
    NestedDissection,
}

/// Smallest dimension at which [`OrderingMethod::Auto`] picks nested dissection (measured on the
/// Miura-ori: below ~2k unknowns AMD's factor is as small and its ordering cheaper).
pub const NESTED_DISSECTION_MIN_DIM: usize = 2000;

/// Why an ordering could not be computed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum OrderingError {
    /// The graph is too large for METIS's 32-bit indices.
    #[error("the graph has {0} adjacency entries, more than METIS's 32-bit indices hold")]
    TooLarge(usize),
    /// METIS returned an error status.
    #[error("METIS_NodeND failed with status {0}")]
    Metis(i32),
}

/// A fill-reducing permutation: `forward[k]` is the unknown eliminated k-th, `inverse` its
/// inverse.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Permutation {
    /// New position -> old unknown.
    pub forward: Vec<usize>,
    /// Old unknown -> new position.
    pub inverse: Vec<usize>,
}

/// The symmetric adjacency (both triangles, no diagonal) of a pattern in compressed rows.
fn full_adjacency(pattern: &SymmetricPattern) -> (Vec<usize>, Vec<usize>) {
    let n = pattern.dim();
    let (col_ptr, row_idx) = pattern.raw();
    let mut degree = vec![0usize; n + 1];
    for c in 0..n {
        for &r in &row_idx[col_ptr[c]..col_ptr[c + 1]] {
            if r != c {
                degree[r + 1] += 1;
                degree[c + 1] += 1;
            }
        }
    }
    for i in 0..n {
        degree[i + 1] += degree[i];
    }
    let ptr = degree;
    let mut fill = ptr.clone();
    let mut adj = vec![0usize; ptr[n]];
    for c in 0..n {
        for &r in &row_idx[col_ptr[c]..col_ptr[c + 1]] {
            if r != c {
                adj[fill[r]] = c;
                fill[r] += 1;
                adj[fill[c]] = r;
                fill[c] += 1;
            }
        }
    }
    // Rows come out sorted: column c's entries are visited in increasing c.
    (ptr, adj)
}

/// Groups unknowns with identical closed neighbourhoods. Returns, per unknown, its group, and
/// the groups' members in increasing order.
fn compress(n: usize, ptr: &[usize], adj: &[usize]) -> (Vec<usize>, Vec<Vec<usize>>) {
    // The closed neighbourhood of i, sorted: adj row i with i inserted.
    let closed = |i: usize| {
        let row = &adj[ptr[i]..ptr[i + 1]];
        let at = row.partition_point(|&j| j < i);
        row[..at]
            .iter()
            .copied()
            .chain(std::iter::once(i))
            .chain(row[at..].iter().copied())
    };
    let key = |i: usize| {
        let mut h = 0xcbf2_9ce4_8422_2325u64;
        for j in closed(i) {
            h = (h ^ j as u64).wrapping_mul(0x0100_0000_01b3);
        }
        (ptr[i + 1] - ptr[i], h)
    };
    let mut order: Vec<(usize, u64, usize)> = (0..n)
        .map(|i| {
            let (d, h) = key(i);
            (d, h, i)
        })
        .collect();
    order.sort_unstable();
    let mut group = vec![usize::MAX; n];
    let mut members: Vec<Vec<usize>> = Vec::new();
    let mut start = 0;
    while start < n {
        let mut end = start + 1;
        while end < n && order[end].0 == order[start].0 && order[end].1 == order[start].1 {
            end += 1;
        }
        // Equal keys: split by the actual neighbourhoods (hash collisions are rare).
        let mut reps: Vec<usize> = Vec::new();
        for &(_, _, i) in &order[start..end] {
            match reps.iter().position(|&r| closed(r).eq(closed(i))) {
                Some(k) => {
                    let g = group[reps[k]];
                    group[i] = g;
                    members[g].push(i);
                }
                None => {
                    reps.push(i);
                    group[i] = members.len();
                    members.push(vec![i]);
                }
            }
        }
        start = end;
    }
    for m in &mut members {
        m.sort_unstable();
    }
    (group, members)
}

/// Nested-dissection permutation of a symmetric pattern (see the module docs).
pub fn nested_dissection(pattern: &SymmetricPattern) -> Result<Permutation, OrderingError> {
    nested_dissection_weighted(pattern, &vec![1; pattern.dim()])
}

/// As [`nested_dissection`], on a graph whose node i stands for `weight[i]` unknowns (the
/// dissection balances the parts' weights).
pub fn nested_dissection_weighted(
    pattern: &SymmetricPattern,
    weight: &[i32],
) -> Result<Permutation, OrderingError> {
    let n = pattern.dim();
    assert_eq!(weight.len(), n);
    let (ptr, adj) = full_adjacency(pattern);
    let (group, members) = compress(n, &ptr, &adj);
    let g = members.len();
    // The quotient graph's adjacency, sorted and deduplicated per node.
    let mut q_adj: Vec<Vec<usize>> = members
        .iter()
        .enumerate()
        .map(|(k, m)| {
            let i = m[0];
            let mut row: Vec<usize> = adj[ptr[i]..ptr[i + 1]]
                .iter()
                .map(|&j| group[j])
                .filter(|&h| h != k)
                .collect();
            row.sort_unstable();
            row.dedup();
            row
        })
        .collect();
    // Dense nodes (adjacent to more than a tenth of the graph, and well above the mean
    // degree) are ordered last and left out of the dissection.
    let total: usize = q_adj.iter().map(Vec::len).sum();
    let mean = total as f64 / g.max(1) as f64;
    let dense: Vec<bool> = q_adj
        .iter()
        .map(|r| r.len() as f64 > (0.1 * g as f64).max(10.0 * mean))
        .collect();
    let mut local = vec![usize::MAX; g];
    let mut kept = Vec::new();
    for k in 0..g {
        if !dense[k] {
            local[k] = kept.len();
            kept.push(k);
        }
    }
    for row in &mut q_adj {
        row.retain(|&h| !dense[h]);
    }
    let mut xadj: Vec<i32> = Vec::with_capacity(kept.len() + 1);
    let mut adjncy: Vec<i32> = Vec::new();
    let mut vwgt: Vec<i32> = Vec::with_capacity(kept.len());
    xadj.push(0);
    for &k in &kept {
        adjncy.extend(q_adj[k].iter().map(|&h| local[h] as i32));
        let len = adjncy.len();
        xadj.push(i32::try_from(len).map_err(|_| OrderingError::TooLarge(len))?);
        vwgt.push(members[k].iter().map(|&i| weight[i]).sum());
    }
    let order = metis_node_nd(&mut xadj, &mut adjncy, &mut vwgt)?;
    let mut forward = Vec::with_capacity(n);
    for &p in &order {
        forward.extend_from_slice(&members[kept[p]]);
    }
    for k in 0..g {
        if dense[k] {
            forward.extend_from_slice(&members[k]);
        }
    }
    debug_assert_eq!(forward.len(), n);
    let mut inverse = vec![0; n];
    for (k, &i) in forward.iter().enumerate() {
        inverse[i] = k;
    }
    Ok(Permutation { forward, inverse })
}

/// Groups `(key, value)` pairs by key with a counting sort (stable): the values of key k are
/// `values[ptr[k]..ptr[k + 1]]`, in input order. `pairs` is walked twice.
pub(super) fn group_by_key<T: Copy + Default>(
    keys: usize,
    pairs: impl Iterator<Item = (usize, T)> + Clone,
) -> (Vec<usize>, Vec<T>) {
    let mut ptr = vec![0usize; keys + 1];
    for (k, _) in pairs.clone() {
        ptr[k + 1] += 1;
    }
    for k in 0..keys {
        ptr[k + 1] += ptr[k];
    }
    let mut next = ptr.clone();
    let mut values = vec![T::default(); ptr[keys]];
    for (k, v) in pairs {
        values[next[k]] = v;
        next[k] += 1;
    }
    (ptr, values)
}

/// The same fill-reducing order with the elimination tree postordered (children before their
/// parent, every subtree a contiguous range, children visited in increasing order): the fill is
/// unchanged (a postorder is an equivalent reordering, Liu, SIAM J. Matrix Anal. Appl. 11, 1990)
/// and faer's supernodes then come with each subtree contiguous, which the tree-parallel
/// factorization ([`super::tree_ldlt`]) needs. The tree is Liu's (1986) elimination-tree
/// algorithm with path compression on the permuted pattern.
pub fn postordered(pattern: &SymmetricPattern, perm: &Permutation) -> Permutation {
    let n = pattern.dim();
    let parent = elimination_tree(pattern, perm);
    const NONE: usize = usize::MAX;
    // Children lists (increasing) and an iterative depth-first postorder from the roots.
    let (child_ptr, child) = group_by_key(
        n,
        parent
            .iter()
            .enumerate()
            .filter(|&(_, &p)| p != NONE)
            .map(|(k, &p)| (p, k)),
    );
    let mut order = Vec::with_capacity(n);
    let mut stack: Vec<(usize, usize)> = Vec::new();
    for root in (0..n).filter(|&k| parent[k] == NONE) {
        stack.push((root, child_ptr[root]));
        while let Some(top) = stack.last_mut() {
            let (node, at) = *top;
            if at < child_ptr[node + 1] {
                top.1 += 1;
                let c = child[at];
                stack.push((c, child_ptr[c]));
            } else {
                order.push(node);
                stack.pop();
            }
        }
    }
    let forward: Vec<usize> = order.iter().map(|&p| perm.forward[p]).collect();
    let mut inverse = vec![0; n];
    for (k, &i) in forward.iter().enumerate() {
        inverse[i] = k;
    }
    Permutation { forward, inverse }
}

/// The elimination tree of the pattern permuted by `perm`: `parent[k]` of column k (new order),
/// `usize::MAX` at a root.
fn elimination_tree(pattern: &SymmetricPattern, perm: &Permutation) -> Vec<usize> {
    let n = pattern.dim();
    let (col_ptr, row_idx) = pattern.raw();
    // For each permuted row r, the permuted columns c < r of its entries.
    let entries = (0..n).flat_map(|j| {
        row_idx[col_ptr[j]..col_ptr[j + 1]]
            .iter()
            .filter_map(move |&i| {
                let (a, b) = (perm.inverse[i], perm.inverse[j]);
                (a != b).then_some(if a > b { (a, b) } else { (b, a) })
            })
    });
    let (count, cols) = group_by_key(n, entries);
    const NONE: usize = usize::MAX;
    let mut parent = vec![NONE; n];
    let mut ancestor = vec![NONE; n];
    for k in 0..n {
        for &i in &cols[count[k]..count[k + 1]] {
            let mut r = i;
            while ancestor[r] != NONE && ancestor[r] != k {
                let next = ancestor[r];
                ancestor[r] = k;
                r = next;
            }
            if ancestor[r] == NONE {
                ancestor[r] = k;
                parent[r] = k;
            }
        }
    }
    parent
}

/// METIS_NodeND on a graph in CSR form (no self loops, symmetric) with vertex weights; returns
/// the elimination order (position -> vertex).
fn metis_node_nd(
    xadj: &mut [i32],
    adjncy: &mut [i32],
    vwgt: &mut [i32],
) -> Result<Vec<usize>, OrderingError> {
    let mut nvtxs = vwgt.len() as i32;
    if nvtxs == 0 {
        return Ok(Vec::new());
    }
    if adjncy.is_empty() {
        // No edges: any order is fill free (METIS rejects an edgeless graph's empty array).
        return Ok((0..vwgt.len()).collect());
    }
    let mut perm = vec![0i32; vwgt.len()];
    let mut iperm = vec![0i32; vwgt.len()];
    // METIS keeps its random generator in process-wide state (reseeded at each call): two
    // calls at once draw from one stream and give orders that differ from run to run (the
    // homogenization's two symmetry blocks, analysed together, came out 1e-12 apart between
    // runs). One call at a time keeps every ordering reproducible.
    static METIS: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _one_at_a_time = METIS.lock().unwrap_or_else(|e| e.into_inner());
    // SAFETY: the arrays are a valid CSR graph of `nvtxs` vertices (xadj has nvtxs + 1
    // non-decreasing offsets into adjncy, whose entries are vertex indices in 0..nvtxs) and
    // vwgt, perm, iperm hold nvtxs entries; a null options pointer selects METIS's defaults.
    // METIS only reads the inputs and writes perm and iperm.
    let status = unsafe {
        metis_sys::METIS_NodeND(
            &mut nvtxs,
            xadj.as_mut_ptr(),
            adjncy.as_mut_ptr(),
            vwgt.as_mut_ptr(),
            std::ptr::null_mut(),
            perm.as_mut_ptr(),
            iperm.as_mut_ptr(),
        )
    };
    if status != metis_sys::rstatus_et_METIS_OK {
        return Err(OrderingError::Metis(status));
    }
    // METIS: row i of the permuted matrix is row perm[i] of the original.
    Ok(perm.into_iter().map(|p| p as usize).collect())
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The pattern of a 2D grid Laplacian with `b` unknowns per grid point (all coupled):
    /// unknown `p` of grid point `v` is `b v + p`.
    pub(crate) fn block_grid(m: usize, b: usize) -> SymmetricPattern {
        let node = |i: usize, j: usize| i + m * j;
        let mut entries = vec![];
        for j in 0..m {
            for i in 0..m {
                let mut nbrs = vec![node(i, j)];
                if i + 1 < m {
                    nbrs.push(node(i + 1, j));
                }
                if j + 1 < m {
                    nbrs.push(node(i, j + 1));
                }
                for &v in &nbrs {
                    for p in 0..b {
                        for q in 0..b {
                            entries.push(((b * v + p) as u32, (b * node(i, j) + q) as u32));
                        }
                    }
                }
            }
        }
        SymmetricPattern::from_entries(m * m * b, &entries).0
    }

    #[test]
    fn compression_groups_the_coordinates_of_a_vertex() {
        let p = block_grid(5, 3);
        let (ptr, adj) = full_adjacency(&p);
        let (group, members) = compress(p.dim(), &ptr, &adj);
        assert_eq!(members.len(), 25);
        for v in 0..25 {
            assert_eq!(group[3 * v], group[3 * v + 1]);
            assert_eq!(group[3 * v], group[3 * v + 2]);
        }
    }

    #[test]
    fn the_postorder_keeps_the_tree_and_makes_every_subtree_contiguous() {
        let p = block_grid(12, 3);
        let nd = nested_dissection(&p).unwrap();
        let post = postordered(&p, &nd);
        let n = p.dim();
        let mut seen = vec![false; n];
        for (k, &i) in post.forward.iter().enumerate() {
            assert!(!seen[i]);
            seen[i] = true;
            assert_eq!(post.inverse[i], k);
        }
        // The same tree: subtree sizes (so the fill) are the order's own, relabelled.
        let subtree_sizes = |parent: &[usize]| {
            let mut size = vec![1usize; n];
            let mut first: Vec<usize> = (0..n).collect();
            for k in 0..n {
                if parent[k] != usize::MAX {
                    assert!(parent[k] > k, "a parent comes after its child");
                    size[parent[k]] += size[k];
                    first[parent[k]] = first[parent[k]].min(first[k]);
                }
            }
            (size, first)
        };
        let (before, _) = subtree_sizes(&elimination_tree(&p, &nd));
        let (after, first) = subtree_sizes(&elimination_tree(&p, &post));
        let mut a = before.clone();
        let mut b = after.clone();
        a.sort_unstable();
        b.sort_unstable();
        assert_eq!(a, b);
        // Postordered: the subtree of k is the contiguous range first[k]..=k.
        for k in 0..n {
            assert_eq!(first[k] + after[k], k + 1, "subtree of {k}");
        }
        // The nested-dissection order itself is not postordered on this grid.
        let (size_nd, first_nd) = subtree_sizes(&elimination_tree(&p, &nd));
        assert!((0..n).any(|k| first_nd[k] + size_nd[k] != k + 1));
    }

    #[test]
    fn nested_dissection_is_a_permutation_that_keeps_blocks_together() {
        let p = block_grid(12, 3);
        let perm = nested_dissection(&p).unwrap();
        let mut seen = vec![false; p.dim()];
        for &i in &perm.forward {
            assert!(!seen[i]);
            seen[i] = true;
        }
        for (k, &i) in perm.forward.iter().enumerate() {
            assert_eq!(perm.inverse[i], k);
        }
        for k in (0..p.dim()).step_by(3) {
            let v = perm.forward[k] / 3;
            assert!((0..3).all(|d| perm.forward[k + d] == 3 * v + d));
        }
    }

    #[test]
    fn a_node_coupled_to_everything_goes_last() {
        // A path of 200 nodes and one node coupled to all of them (like a tiling unknown).
        let n = 201;
        let mut entries = vec![];
        for i in 0..200u32 {
            entries.push((i, i));
            entries.push((200, i));
            if i + 1 < 200 {
                entries.push((i + 1, i));
            }
        }
        entries.push((200, 200));
        let (p, _) = SymmetricPattern::from_entries(n, &entries);
        let perm = nested_dissection(&p).unwrap();
        assert_eq!(*perm.forward.last().unwrap(), 200);
    }
}
