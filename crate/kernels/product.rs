//! Product of kernels (thesis eq. 4.19, 4.32): k = Π_i k_i, with ∂k/∂θ_i = (∂k_i/∂θ_i) Π_{j≠i} k_j (computed with
//! prefix/suffix products, so a zero factor does not need a division).

use super::sum::theta_offsets;
use super::{HyperparameterInfo, Kernel, KernelNode, LeafCore, LeafKind, UnsetBounds};
use crate::error::Result;
use serde_json::{json, Value};

/// Factors kept on the stack when evaluating; longer products fall back to the heap.
const STACK_FACTORS: usize = 16;

/// Product of kernels k = Π_i k_i (thesis eq. 4.19 is one).
#[derive(Debug, Clone)]
pub struct Product {
    factors: Vec<Box<dyn Kernel>>,
    offsets: Vec<usize>,
}

impl Product {
    /// The product of `factors`.
    pub fn new(factors: Vec<Box<dyn Kernel>>) -> Self {
        let offsets = theta_offsets(&factors);
        Product { factors, offsets }
    }
    /// The factors, in spec order.
    pub fn factors(&self) -> &[Box<dyn Kernel>] {
        &self.factors
    }

    fn grad_with(
        &self,
        a: &[f64],
        b: &[f64],
        same: bool,
        grad: &mut [f64],
        values: &mut [f64],
    ) -> f64 {
        for (i, f) in self.factors.iter().enumerate() {
            values[i] = f.eval_grad(a, b, same, &mut grad[self.offsets[i]..self.offsets[i + 1]]);
        }
        // others[i] = Π_{j<i} v_j · Π_{j>i} v_j
        let n = self.factors.len();
        let mut prefix = 1.0;
        for i in 0..n {
            let mut suffix = 1.0;
            for v in &values[i + 1..n] {
                suffix *= v;
            }
            let scale = prefix * suffix;
            for g in &mut grad[self.offsets[i]..self.offsets[i + 1]] {
                *g *= scale;
            }
            prefix *= values[i];
        }
        prefix
    }
}

impl Kernel for Product {
    fn eval(&self, a: &[f64], b: &[f64], same: bool) -> f64 {
        self.factors.iter().map(|f| f.eval(a, b, same)).product()
    }

    fn eval_grad(&self, a: &[f64], b: &[f64], same: bool, grad: &mut [f64]) -> f64 {
        let n = self.factors.len();
        if n <= STACK_FACTORS {
            let mut values = [0.0; STACK_FACTORS];
            self.grad_with(a, b, same, grad, &mut values[..n])
        } else {
            let mut values = vec![0.0; n];
            self.grad_with(a, b, same, grad, &mut values)
        }
    }

    fn n_theta(&self) -> usize {
        *self.offsets.last().unwrap()
    }
    fn theta(&self, out: &mut Vec<f64>) {
        self.factors.iter().for_each(|f| f.theta(out))
    }
    fn set_theta(&mut self, theta: &[f64]) -> usize {
        let mut used = 0;
        for f in &mut self.factors {
            used += f.set_theta(&theta[used..]);
        }
        used
    }
    fn bounds(&self, out: &mut Vec<(f64, f64)>) {
        self.factors.iter().for_each(|f| f.bounds(out))
    }
    fn widen_unset_bounds(&mut self, widen: &mut dyn FnMut(UnsetBounds) -> (f64, f64)) {
        self.factors.iter_mut().for_each(|k| k.widen_unset_bounds(widen))
    }
    fn hyperparameters(&self, prefix: &str, out: &mut Vec<HyperparameterInfo>) {
        for (i, f) in self.factors.iter().enumerate() {
            f.hyperparameters(&format!("{prefix}factors[{i}]."), out);
        }
    }
    fn check_input_dims(&self, d: usize) -> Result<()> {
        for (i, f) in self.factors.iter().enumerate() {
            f.check_input_dims(d).map_err(|e| e.within(&format!("factors[{i}]")))?;
        }
        Ok(())
    }
    fn min_input_dims(&self) -> usize {
        self.factors.iter().map(|f| f.min_input_dims()).max().unwrap_or(1)
    }
    fn to_spec(&self) -> Value {
        json!({"type": "product", "factors": self.factors.iter().map(|f| f.to_spec()).collect::<Vec<_>>()})
    }
    fn node(&self) -> KernelNode<'_> {
        KernelNode::Product(&self.factors)
    }
    fn for_each_leaf_mut(&mut self, f: &mut dyn FnMut(LeafKind, &mut LeafCore)) {
        self.factors.iter_mut().for_each(|c| c.for_each_leaf_mut(f));
        // fixing or freeing a parameter moves the children's θ offsets
        self.offsets = theta_offsets(&self.factors);
    }
    fn clone_box(&self) -> Box<dyn Kernel> {
        Box::new(self.clone())
    }
}
