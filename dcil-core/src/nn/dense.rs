use super::kernel;

/// A dense layer `y = W·x + b` with `I` inputs and `O` outputs, borrowing its weights.
#[derive(Debug, Clone, Copy)]
pub struct Dense<'w, const I: usize, const O: usize> {
    w: &'w [[f32; I]; O],
    b: &'w [f32; O],
}

impl<'w, const I: usize, const O: usize> Dense<'w, I, O> {
    /// A layer over row-major weights `w[o][i]` and biases `b[o]`; usable in `const` context, so
    /// a layer over `static` weights costs no copy.
    pub const fn new(w: &'w [[f32; I]; O], b: &'w [f32; O]) -> Self {
        Self { w, b }
    }

    /// The weights, row-major.
    pub fn weights(&self) -> &'w [[f32; I]; O] {
        self.w
    }

    /// The biases.
    pub fn biases(&self) -> &'w [f32; O] {
        self.b
    }

    /// Writes `W·x + b` into `out` (no activation).
    #[inline]
    pub fn forward_into(&self, x: &[f32; I], out: &mut [f32; O]) {
        kernel::affine_fixed::<I, O, false>(self.w, self.b, x, out);
    }

    /// Writes `relu(W·x + b)` into `out`.
    #[inline]
    pub fn forward_relu_into(&self, x: &[f32; I], out: &mut [f32; O]) {
        kernel::affine_fixed::<I, O, true>(self.w, self.b, x, out);
    }
}
