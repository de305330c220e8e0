//! The vector kernels the solvers share: the sparse matrix-vector product, the dot product and the
//! projection onto the zero-mean subspace of a singular (all-periodic, no Dirichlet row) system.

use rayon::prelude::*;
use sprs::CsMat;

/// `y = A x` in parallel over rows.
pub(crate) fn spmv(a: &CsMat<f64>, x: &[f64], y: &mut [f64]) {
    let indptr = a.indptr();
    let indptr = indptr.raw_storage();
    let indices = a.indices();
    let data = a.data();
    y.par_iter_mut().enumerate().with_min_len(4096).for_each(|(r, yr)| {
        let mut s = 0.0;
        for k in indptr[r]..indptr[r + 1] {
            s += data[k] * x[indices[k]];
        }
        *yr = s;
    });
}

/// `y = A x` in parallel over rows, with `A`'s column indices as u32 (`columns`, the same order as
/// `a.indices()`): the same sums in the same order as [`spmv`], so the same bits, at 12 bytes a nonzero
/// read instead of 16.
pub(crate) fn spmv_u32(a: &CsMat<f64>, columns: &[u32], x: &[f64], y: &mut [f64]) {
    let indptr = a.indptr();
    let indptr = indptr.raw_storage();
    let data = a.data();
    y.par_iter_mut().enumerate().with_min_len(4096).for_each(|(r, yr)| {
        let mut s = 0.0;
        let (start, end) = (indptr[r], indptr[r + 1]);
        for (&c, &v) in columns[start..end].iter().zip(&data[start..end]) {
            s += v * x[c as usize];
        }
        *yr = s;
    });
}

/// [`spmv_u32`] with every row summed by [`split_dot`] (a different summation order: other bits).
pub(crate) fn spmv_u32_split(a: &CsMat<f64>, columns: &[u32], x: &[f64], y: &mut [f64]) {
    let indptr = a.indptr();
    let indptr = indptr.raw_storage();
    let data = a.data();
    y.par_iter_mut().enumerate().with_min_len(4096).for_each(|(r, yr)| {
        let (start, end) = (indptr[r], indptr[r + 1]);
        *yr = split_dot(&columns[start..end], &data[start..end], x);
    });
}

/// `sum_k values[k] x[columns[k]]` in four partial sums (entry `k` into sum `k mod 4`, the sums added
/// pairwise at the end): a fixed order, so the same bits on any number of threads, with four independent
/// chains of additions instead of one, which is what bounds a row sum of some 30 entries.
#[inline]
pub(crate) fn split_dot<T: Copy + Into<f64>>(columns: &[u32], values: &[T], x: &[f64]) -> f64 {
    split_dot_by(columns, values, |c| x[c])
}

/// [`split_dot`] with `x(column)` computed by `x` (a slice at an offset, a difference of two vectors).
#[inline]
pub(crate) fn split_dot_by<T: Copy + Into<f64>>(
    columns: &[u32],
    values: &[T],
    x: impl Fn(usize) -> f64,
) -> f64 {
    let mut s = [0.0f64; 4];
    let (c4, c_rest) = columns.split_at(columns.len() & !3);
    let (v4, v_rest) = values.split_at(c4.len());
    for (c, v) in c4.chunks_exact(4).zip(v4.chunks_exact(4)) {
        s[0] += v[0].into() * x(c[0] as usize);
        s[1] += v[1].into() * x(c[1] as usize);
        s[2] += v[2].into() * x(c[2] as usize);
        s[3] += v[3].into() * x(c[3] as usize);
    }
    for (k, (&c, &v)) in c_rest.iter().zip(v_rest).enumerate() {
        s[k] += v.into() * x(c as usize);
    }
    (s[0] + s[1]) + (s[2] + s[3])
}

/// Copies the column indices of `a` into `columns` as u32 (the caller guarantees fewer than 2^32 rows).
pub(crate) fn columns_u32(a: &CsMat<f64>, columns: &mut Vec<u32>) {
    let indices = a.indices();
    columns.resize(indices.len(), 0);
    columns.par_iter_mut().zip(indices.par_iter()).with_min_len(4096).for_each(|(c, &j)| *c = j as u32);
}

/// Serial dot product (deterministic; at solver sizes faster than a parallel one on 2 cores).
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Removes the mean of `v` (the component along the constant null vector).
pub(crate) fn project_out_mean(v: &mut [f64]) {
    if v.is_empty() {
        return;
    }
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    v.iter_mut().for_each(|x| *x -= mean);
}
