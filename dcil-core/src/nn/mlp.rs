use super::Dense;

/// A multilayer perceptron `I → H1 → H2 → O` with ReLU hidden layers and a linear output.
///
/// Two hidden layers is the architecture of every dcil policy (the paper's SAC actor); the sizes
/// are in the type, so a blob for another size is refused at load time.
#[derive(Debug, Clone, Copy)]
pub struct Mlp<'w, const I: usize, const H1: usize, const H2: usize, const O: usize> {
    /// Input → first hidden layer.
    pub l1: Dense<'w, I, H1>,
    /// First → second hidden layer.
    pub l2: Dense<'w, H1, H2>,
    /// Second hidden layer → output.
    pub l3: Dense<'w, H2, O>,
}

/// Caller-owned activations of an [`Mlp`] forward pass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MlpScratch<const H1: usize, const H2: usize> {
    /// First hidden layer, after ReLU.
    pub h1: [f32; H1],
    /// Second hidden layer, after ReLU.
    pub h2: [f32; H2],
}

impl<const H1: usize, const H2: usize> MlpScratch<H1, H2> {
    /// Zeroed scratch.
    pub const ZERO: Self = Self {
        h1: [0.0; H1],
        h2: [0.0; H2],
    };
}

/// A flat weight buffer that does not hold exactly the parameters of the MLP type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ShapeError {
    /// Number of values the MLP type needs.
    pub expected: usize,
    /// Number of values given.
    pub found: usize,
}

impl<'w, const I: usize, const H1: usize, const H2: usize, const O: usize> Mlp<'w, I, H1, H2, O> {
    /// Number of parameters, in the flat order `w1, b1, w2, b2, w3, b3` (weights row-major).
    pub const PARAM_COUNT: usize = I * H1 + H1 + H1 * H2 + H2 + H2 * O + O;

    /// Borrows the layers from one flat slice in the order of [`Self::PARAM_COUNT`]; this is how
    /// weights are read in place from an aligned blob.
    pub fn from_flat(p: &'w [f32]) -> Result<Self, ShapeError> {
        let err = ShapeError {
            expected: Self::PARAM_COUNT,
            found: p.len(),
        };
        if p.len() != Self::PARAM_COUNT {
            return Err(err);
        }
        let (l1, p) = dense_from_flat::<I, H1>(p).ok_or(err)?;
        let (l2, p) = dense_from_flat::<H1, H2>(p).ok_or(err)?;
        let (l3, _) = dense_from_flat::<H2, O>(p).ok_or(err)?;
        Ok(Self { l1, l2, l3 })
    }

    /// Runs the network on `x`, keeping hidden activations in `scratch`, writing `out`.
    #[inline]
    pub fn forward_into(&self, x: &[f32; I], scratch: &mut MlpScratch<H1, H2>, out: &mut [f32; O]) {
        self.l1.forward_relu_into(x, &mut scratch.h1);
        self.l2.forward_relu_into(&scratch.h1, &mut scratch.h2);
        self.l3.forward_into(&scratch.h2, out);
    }
}

fn dense_from_flat<'w, const I: usize, const O: usize>(
    p: &'w [f32],
) -> Option<(Dense<'w, I, O>, &'w [f32])> {
    let (w, rest) = p.split_at_checked(I * O)?;
    let (b, rest) = rest.split_at_checked(O)?;
    let (rows, tail) = w.as_chunks::<I>();
    if !tail.is_empty() {
        return None;
    }
    let w: &[[f32; I]; O] = rows.try_into().ok()?;
    let b: &[f32; O] = b.try_into().ok()?;
    Some((Dense::new(w, b), rest))
}

/// Owned parameters of an [`Mlp`], for weights decoded into RAM or written as a `static`.
#[derive(Debug, Clone, PartialEq)]
pub struct MlpParams<const I: usize, const H1: usize, const H2: usize, const O: usize> {
    /// First layer weights, `[out][in]`.
    pub w1: [[f32; I]; H1],
    /// First layer biases.
    pub b1: [f32; H1],
    /// Second layer weights.
    pub w2: [[f32; H1]; H2],
    /// Second layer biases.
    pub b2: [f32; H2],
    /// Output layer weights.
    pub w3: [[f32; H2]; O],
    /// Output layer biases.
    pub b3: [f32; O],
}

impl<const I: usize, const H1: usize, const H2: usize, const O: usize> MlpParams<I, H1, H2, O> {
    /// All-zero parameters (a valid `static` initialiser).
    pub const ZERO: Self = Self {
        w1: [[0.0; I]; H1],
        b1: [0.0; H1],
        w2: [[0.0; H1]; H2],
        b2: [0.0; H2],
        w3: [[0.0; H2]; O],
        b3: [0.0; O],
    };

    /// The network over these parameters (no copy).
    pub const fn view(&self) -> Mlp<'_, I, H1, H2, O> {
        Mlp {
            l1: Dense::new(&self.w1, &self.b1),
            l2: Dense::new(&self.w2, &self.b2),
            l3: Dense::new(&self.w3, &self.b3),
        }
    }

    /// Every parameter in the flat order of [`Mlp::PARAM_COUNT`].
    pub fn iter(&self) -> impl Iterator<Item = &f32> {
        self.w1
            .as_flattened()
            .iter()
            .chain(&self.b1)
            .chain(self.w2.as_flattened())
            .chain(&self.b2)
            .chain(self.w3.as_flattened())
            .chain(&self.b3)
    }

    /// Every parameter, mutably, in the same order.
    pub fn iter_mut(&mut self) -> impl Iterator<Item = &mut f32> {
        self.w1
            .as_flattened_mut()
            .iter_mut()
            .chain(&mut self.b1)
            .chain(self.w2.as_flattened_mut())
            .chain(&mut self.b2)
            .chain(self.w3.as_flattened_mut())
            .chain(&mut self.b3)
    }

    /// Fills the parameters from little-endian f32 bytes (`4 × PARAM_COUNT` of them). On error
    /// nothing is written.
    pub fn fill_from_le_bytes(&mut self, bytes: &[u8]) -> Result<(), ShapeError> {
        let count = Mlp::<I, H1, H2, O>::PARAM_COUNT;
        let (words, tail) = bytes.as_chunks::<4>();
        if words.len() != count || !tail.is_empty() {
            return Err(ShapeError {
                expected: count * 4,
                found: bytes.len(),
            });
        }
        for (p, word) in self.iter_mut().zip(words) {
            *p = f32::from_le_bytes(*word);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    type Tiny = MlpParams<2, 3, 2, 1>;

    fn counting() -> Tiny {
        let mut p = Tiny::ZERO;
        for (i, v) in p.iter_mut().enumerate() {
            *v = (i as f32) * 0.125 - 1.0;
        }
        p
    }

    #[test]
    fn flat_view_equals_owned_view() {
        let p = counting();
        let flat: [f32; 20] = core::array::from_fn(|i| (i as f32) * 0.125 - 1.0);
        assert_eq!(Mlp::<2, 3, 2, 1>::PARAM_COUNT, 20);
        let a = p.view();
        let b = Mlp::<2, 3, 2, 1>::from_flat(&flat).unwrap();
        let (mut s1, mut s2) = (MlpScratch::ZERO, MlpScratch::ZERO);
        let (mut o1, mut o2) = ([0.0], [0.0]);
        a.forward_into(&[0.3, -0.7], &mut s1, &mut o1);
        b.forward_into(&[0.3, -0.7], &mut s2, &mut o2);
        assert_eq!(o1[0].to_bits(), o2[0].to_bits());
    }

    #[test]
    fn from_flat_refuses_wrong_lengths() {
        let flat = [0.0f32; 21];
        assert_eq!(
            Mlp::<2, 3, 2, 1>::from_flat(&flat[..19]).unwrap_err(),
            ShapeError {
                expected: 20,
                found: 19
            }
        );
        assert!(Mlp::<2, 3, 2, 1>::from_flat(&flat).is_err());
    }

    #[test]
    fn le_bytes_round_trip_and_refusal() {
        let p = counting();
        let mut bytes = [0u8; 80];
        for (chunk, v) in bytes.chunks_exact_mut(4).zip(p.iter()) {
            chunk.copy_from_slice(&v.to_le_bytes());
        }
        let mut q = Tiny::ZERO;
        q.fill_from_le_bytes(&bytes).unwrap();
        assert_eq!(p, q);
        let mut r = Tiny::ZERO;
        assert!(r.fill_from_le_bytes(&bytes[..79]).is_err());
        assert_eq!(r, Tiny::ZERO);
    }

    #[test]
    fn hidden_layers_use_relu() {
        let mut p = MlpParams::<1, 1, 1, 1>::ZERO;
        p.w1 = [[1.0]];
        p.w2 = [[1.0]];
        p.w3 = [[1.0]];
        let mut s = MlpScratch::ZERO;
        let mut out = [0.0];
        p.view().forward_into(&[-3.0], &mut s, &mut out);
        assert_eq!(out, [0.0]);
        p.view().forward_into(&[3.0], &mut s, &mut out);
        assert_eq!(out, [3.0]);
    }
}
