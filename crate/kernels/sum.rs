//! Sum of kernels: k = Σ_i k_i (e.g. k_H + k_L, the alternative to the product of eq. 4.32). Its theta is the concatenation of the terms' thetas.

use super::{HyperparameterInfo, Kernel, KernelNode, LeafCore, LeafKind, UnsetBounds};
use crate::error::Result;
use serde_json::{json, Value};

/// Sum of kernels k = Σ_i k_i.
#[derive(Debug, Clone)]
pub struct Sum {
    terms: Vec<Box<dyn Kernel>>,
    /// Start of each term's slice of theta (and one past the end).
    offsets: Vec<usize>,
}

pub(super) fn theta_offsets(children: &[Box<dyn Kernel>]) -> Vec<usize> {
    let mut offsets = vec![0];
    for c in children {
        offsets.push(offsets.last().unwrap() + c.n_theta());
    }
    offsets
}

impl Sum {
    /// The sum of `terms`.
    pub fn new(terms: Vec<Box<dyn Kernel>>) -> Self {
        let offsets = theta_offsets(&terms);
        Sum { terms, offsets }
    }
    /// The terms, in spec order.
    pub fn terms(&self) -> &[Box<dyn Kernel>] {
        &self.terms
    }
}

impl Kernel for Sum {
    fn eval(&self, a: &[f64], b: &[f64], same: bool) -> f64 {
        self.terms.iter().map(|t| t.eval(a, b, same)).sum()
    }

    fn eval_grad(&self, a: &[f64], b: &[f64], same: bool, grad: &mut [f64]) -> f64 {
        let mut v = 0.0;
        for (i, t) in self.terms.iter().enumerate() {
            v += t.eval_grad(a, b, same, &mut grad[self.offsets[i]..self.offsets[i + 1]]);
        }
        v
    }

    fn n_theta(&self) -> usize {
        *self.offsets.last().unwrap()
    }
    fn theta(&self, out: &mut Vec<f64>) {
        self.terms.iter().for_each(|t| t.theta(out))
    }
    fn set_theta(&mut self, theta: &[f64]) -> usize {
        let mut used = 0;
        for t in &mut self.terms {
            used += t.set_theta(&theta[used..]);
        }
        used
    }
    fn bounds(&self, out: &mut Vec<(f64, f64)>) {
        self.terms.iter().for_each(|t| t.bounds(out))
    }
    fn widen_unset_bounds(&mut self, widen: &mut dyn FnMut(UnsetBounds) -> (f64, f64)) {
        self.terms.iter_mut().for_each(|k| k.widen_unset_bounds(widen))
    }
    fn hyperparameters(&self, prefix: &str, out: &mut Vec<HyperparameterInfo>) {
        for (i, t) in self.terms.iter().enumerate() {
            t.hyperparameters(&format!("{prefix}terms[{i}]."), out);
        }
    }
    fn check_input_dims(&self, d: usize) -> Result<()> {
        for (i, t) in self.terms.iter().enumerate() {
            t.check_input_dims(d).map_err(|e| e.within(&format!("terms[{i}]")))?;
        }
        Ok(())
    }
    fn min_input_dims(&self) -> usize {
        self.terms.iter().map(|t| t.min_input_dims()).max().unwrap_or(1)
    }
    fn to_spec(&self) -> Value {
        json!({"type": "sum", "terms": self.terms.iter().map(|t| t.to_spec()).collect::<Vec<_>>()})
    }
    fn node(&self) -> KernelNode<'_> {
        KernelNode::Sum(&self.terms)
    }
    fn for_each_leaf_mut(&mut self, f: &mut dyn FnMut(LeafKind, &mut LeafCore)) {
        self.terms.iter_mut().for_each(|c| c.for_each_leaf_mut(f));
        // fixing or freeing a parameter moves the children's θ offsets
        self.offsets = theta_offsets(&self.terms);
    }
    fn clone_box(&self) -> Box<dyn Kernel> {
        Box::new(self.clone())
    }
}
