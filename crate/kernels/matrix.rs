//! Kernel matrices K(X, X') and their gradients (thesis eq. 3.19; K = k(X, X) of eq. 2.26).

use super::Kernel;
use crate::points::Points;
use faer::Mat;

/// K(A, B), |A| × |B|. Points of different sets are never "the same" (white noise is zero).
pub fn kernel_matrix(k: &dyn Kernel, a: &Points, b: &Points) -> Mat<f64> {
    Mat::from_fn(a.len(), b.len(), |i, j| k.eval(a.row(i), b.row(j), false))
}

/// K(X, X), symmetric, with white noise on the diagonal. Evaluates the lower triangle once.
pub fn kernel_matrix_symmetric(k: &dyn Kernel, x: &Points) -> Mat<f64> {
    let n = x.len();
    let mut m = Mat::zeros(n, n);
    for j in 0..n {
        for i in j..n {
            let v = k.eval(x.row(i), x.row(j), i == j);
            m[(i, j)] = v;
            m[(j, i)] = v;
        }
    }
    m
}

/// diag K(X, X), including white noise.
pub fn kernel_diagonal(k: &dyn Kernel, x: &Points) -> Vec<f64> {
    (0..x.len()).map(|i| k.eval(x.row(i), x.row(i), true)).collect()
}
