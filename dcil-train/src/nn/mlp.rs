use dcil_core::nn::{activation, kernel};
use rand_core::Rng;

use super::gemm::{MatMut, MatRef, affine, gemm};
use crate::rng::uniform_f32;

/// A trainable MLP: ReLU on hidden layers, linear output. Sizes `[in, h1, …, out]`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Mlp {
    sizes: Vec<usize>,
    params: Vec<f32>,
    /// Offset of each layer's weights in `params`; its biases follow them.
    offsets: Vec<usize>,
}

/// Activations and gradient buffers for one batch size, reused across steps.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct MlpWork {
    batch: usize,
    /// Post-activation output of each layer (the last one is the network's output).
    acts: Vec<Vec<f32>>,
    delta: [Vec<f32>; 2],
}

impl MlpWork {
    /// The network's output of the last `forward`, `batch × out` row-major.
    pub fn output(&self) -> &[f32] {
        self.acts.last().map(|a| &a[..]).unwrap_or(&[])
    }
}

impl Mlp {
    /// A network with PyTorch's default initialisation: weights and biases uniform in
    /// ±1/sqrt(fan_in).
    pub fn new(sizes: &[usize], rng: &mut impl Rng) -> Self {
        assert!(
            sizes.len() >= 2 && sizes.iter().all(|s| *s > 0),
            "MLP sizes must be positive"
        );
        let mut offsets = Vec::with_capacity(sizes.len() - 1);
        let mut n = 0;
        for w in sizes.windows(2) {
            offsets.push(n);
            n += w[0] * w[1] + w[1];
        }
        let mut params = vec![0.0; n];
        for (l, w) in sizes.windows(2).enumerate() {
            let bound = 1.0 / libm::sqrtf(w[0] as f32);
            let layer = &mut params[offsets[l]..offsets[l] + w[0] * w[1] + w[1]];
            for p in layer {
                *p = (2.0 * uniform_f32(rng) - 1.0) * bound;
            }
        }
        Self {
            sizes: sizes.to_vec(),
            params,
            offsets,
        }
    }

    /// `[in, h1, …, out]`.
    pub fn sizes(&self) -> &[usize] {
        &self.sizes
    }
    /// Input width.
    pub fn input_dim(&self) -> usize {
        self.sizes[0]
    }
    /// Output width.
    pub fn output_dim(&self) -> usize {
        self.sizes[self.sizes.len() - 1]
    }
    /// All parameters, dcil-core's flat order.
    pub fn params(&self) -> &[f32] {
        &self.params
    }
    /// All parameters, mutably.
    pub fn params_mut(&mut self) -> &mut [f32] {
        &mut self.params
    }
    /// Number of layers (weight matrices).
    pub fn layers(&self) -> usize {
        self.sizes.len() - 1
    }

    /// Layer `l`'s weights (`out × in`, row-major) and biases.
    pub fn layer(&self, l: usize) -> (&[f32], &[f32]) {
        let (i, o) = (self.sizes[l], self.sizes[l + 1]);
        let w = &self.params[self.offsets[l]..self.offsets[l] + i * o];
        let b = &self.params[self.offsets[l] + i * o..self.offsets[l] + i * o + o];
        (w, b)
    }

    /// A work area for batches of up to `batch` rows.
    pub fn work(&self, batch: usize) -> MlpWork {
        MlpWork {
            batch,
            acts: self.sizes[1..]
                .iter()
                .map(|s| vec![0.0; batch * s])
                .collect(),
            delta: {
                let widest = self.sizes.iter().copied().max().unwrap_or(0);
                [vec![0.0; batch * widest], vec![0.0; batch * widest]]
            },
        }
    }

    /// Batched forward pass of `n` rows of `x` (`n × in`); the output is `work.output()`.
    pub fn forward(&self, x: &[f32], n: usize, work: &mut MlpWork) {
        assert!(n <= work.batch, "batch larger than the work area");
        assert!(x.len() >= n * self.input_dim(), "input shorter than n rows");
        for l in 0..self.layers() {
            let (i, o) = (self.sizes[l], self.sizes[l + 1]);
            let (w, b) = self.layer(l);
            let (prev, rest) = work.acts.split_at_mut(l);
            let input: &[f32] = if l == 0 { x } else { &prev[l - 1] };
            // out (n × o) = input (n × i) · Wᵀ (i × o) + b, ReLU on hidden layers
            affine(
                MatRef::row_major(input, n, i),
                MatRef::row_major(w, o, i).t(),
                b,
                l + 1 < self.layers(),
                MatMut::row_major(&mut rest[0][..n * o], n, o),
            );
        }
    }

    /// Backward pass after `forward` on the same `x` and `n`. `d_out` (`n × out`) is the loss
    /// gradient with respect to the output. Writes parameter gradients into `grads` (every
    /// entry overwritten) when given, and the gradient with respect to input columns
    /// `first..in` into `d_in = (buffer, first)` (`n × (in − first)`) when given: SAC's actor
    /// step needs only the action columns of a critic's input.
    pub fn backward(
        &self,
        x: &[f32],
        n: usize,
        work: &mut MlpWork,
        d_out: &[f32],
        mut grads: Option<&mut [f32]>,
        d_in: Option<(&mut [f32], usize)>,
    ) {
        let last = self.layers() - 1;
        let out_dim = self.output_dim();
        assert!(d_out.len() >= n * out_dim, "d_out shorter than n rows");
        if let Some(g) = grads.as_deref() {
            assert_eq!(g.len(), self.params.len(), "gradient buffer size");
        }
        let [da, db] = &mut work.delta;
        let (mut cur, mut nxt) = (da, db);
        cur[..n * out_dim].copy_from_slice(&d_out[..n * out_dim]);
        let mut d_in = d_in;
        for l in (0..=last).rev() {
            let (i, o) = (self.sizes[l], self.sizes[l + 1]);
            let delta = &mut cur[..n * o];
            if l < last {
                // Hidden layer: the gradient passes where ReLU was active.
                for (d, a) in delta.iter_mut().zip(&work.acts[l]) {
                    *d = if *a > 0.0 { *d } else { 0.0 };
                }
            }
            let input: &[f32] = if l == 0 { x } else { &work.acts[l - 1] };
            if let Some(g) = grads.as_deref_mut() {
                let (gw, gb) = g[self.offsets[l]..self.offsets[l] + i * o + o].split_at_mut(i * o);
                // dW (o × i) = deltaᵀ (o × n) · input (n × i)
                gemm(
                    1.0,
                    MatRef::row_major(delta, n, o).t(),
                    MatRef::row_major(input, n, i),
                    0.0,
                    MatMut::row_major(gw, o, i),
                );
                gb.fill(0.0);
                for row in delta.chunks_exact(o) {
                    for (g, d) in gb.iter_mut().zip(row) {
                        *g += d;
                    }
                }
            }
            let (w, _) = self.layer(l);
            if l > 0 {
                // d_input (n × i) = delta (n × o) · W (o × i)
                gemm(
                    1.0,
                    MatRef::row_major(delta, n, o),
                    MatRef::row_major(w, o, i),
                    0.0,
                    MatMut::row_major(&mut nxt[..n * i], n, i),
                );
            } else if let Some((d, first)) = d_in.as_mut() {
                let cols = i - *first;
                gemm(
                    1.0,
                    MatRef::row_major(delta, n, o),
                    MatRef::strided(&w[*first..], o, cols, i, 1),
                    0.0,
                    MatMut::row_major(&mut d[..n * cols], n, cols),
                );
            }
            std::mem::swap(&mut cur, &mut nxt);
        }
    }

    /// One input through the network with dcil-core's kernels: bit for bit what the device
    /// computes for the same weights. `scratch` needs two buffers of the widest layer.
    pub fn forward_one(&self, x: &[f32], out: &mut [f32], scratch: &mut [Vec<f32>; 2]) {
        let widest = self.sizes.iter().copied().max().unwrap_or(0);
        for s in scratch.iter_mut() {
            if s.len() < widest {
                s.resize(widest, 0.0);
            }
        }
        let [a, b] = scratch;
        let (mut cur, mut nxt) = (a, b);
        cur[..self.input_dim()].copy_from_slice(&x[..self.input_dim()]);
        for l in 0..self.layers() {
            let (i, o) = (self.sizes[l], self.sizes[l + 1]);
            let (w, bias) = self.layer(l);
            kernel::affine_into(w, bias, &cur[..i], &mut nxt[..o]);
            if l + 1 < self.layers() {
                activation::relu_in_place(&mut nxt[..o]);
            }
            std::mem::swap(&mut cur, &mut nxt);
        }
        out[..self.output_dim()].copy_from_slice(&cur[..self.output_dim()]);
    }
}

/// Polyak averaging `target ← (1 − τ)·target + τ·source`, as SB3's `polyak_update`.
pub fn polyak(target: &mut Mlp, source: &Mlp, tau: f32) {
    for (t, s) in target.params.iter_mut().zip(&source.params) {
        *t = *t * (1.0 - tau) + tau * s;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_core::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    fn net(sizes: &[usize]) -> Mlp {
        Mlp::new(sizes, &mut Xoshiro256PlusPlus::seed_from_u64(7))
    }

    fn inputs(n: usize, d: usize) -> Vec<f32> {
        (0..n * d).map(|k| ((k as f32) * 0.7123).sin()).collect()
    }

    /// Loss = Σ c ⊙ output with fixed random c: its gradient w.r.t. the output is c.
    fn loss(m: &Mlp, x: &[f32], n: usize, c: &[f32]) -> f64 {
        let mut w = m.work(n);
        m.forward(x, n, &mut w);
        w.output()
            .iter()
            .zip(c)
            .map(|(o, c)| (*o as f64) * (*c as f64))
            .sum()
    }

    #[test]
    fn gradients_match_finite_differences() {
        for sizes in [vec![3, 5, 4, 2], vec![4, 6, 1], vec![2, 3]] {
            let m = net(&sizes);
            let n = 6;
            let x = inputs(n, sizes[0]);
            let c: Vec<f32> = (0..n * m.output_dim())
                .map(|k| ((k as f32) * 1.37).cos())
                .collect();
            let mut w = m.work(n);
            m.forward(&x, n, &mut w);
            let mut g = vec![0.0; m.params().len()];
            let mut dx = vec![0.0; n * sizes[0]];
            m.backward(&x, n, &mut w, &c, Some(&mut g), Some((&mut dx, 0)));
            let h = 1e-3f32;
            for k in 0..m.params().len() {
                let (mut p, mut q) = (m.clone(), m.clone());
                p.params_mut()[k] += h;
                q.params_mut()[k] -= h;
                let fd = (loss(&p, &x, n, &c) - loss(&q, &x, n, &c)) / (2.0 * h as f64);
                assert!(
                    (fd - g[k] as f64).abs() < 2e-3 * (1.0 + fd.abs()),
                    "{sizes:?} param {k}: fd {fd} vs {}",
                    g[k]
                );
            }
            for k in 0..x.len() {
                let (mut xp, mut xq) = (x.clone(), x.clone());
                xp[k] += h;
                xq[k] -= h;
                let fd = (loss(&m, &xp, n, &c) - loss(&m, &xq, n, &c)) / (2.0 * h as f64);
                assert!(
                    (fd - dx[k] as f64).abs() < 2e-3 * (1.0 + fd.abs()),
                    "{sizes:?} input {k}: fd {fd} vs {}",
                    dx[k]
                );
            }
        }
    }

    #[test]
    fn backward_without_weight_gradients_gives_the_same_input_gradient() {
        let m = net(&[3, 8, 8, 1]);
        let n = 4;
        let x = inputs(n, 3);
        let c = vec![1.0; n];
        let mut w = m.work(n);
        m.forward(&x, n, &mut w);
        let (mut a, mut b) = (vec![0.0; n * 3], vec![0.0; n * 3]);
        let mut g = vec![0.0; m.params().len()];
        m.backward(&x, n, &mut w, &c, Some(&mut g), Some((&mut a, 0)));
        m.backward(&x, n, &mut w, &c, None, Some((&mut b, 0)));
        assert_eq!(a, b);
        // Only the last column: the same numbers as the full gradient's last column.
        let mut last = vec![0.0; n];
        m.backward(&x, n, &mut w, &c, None, Some((&mut last, 2)));
        for r in 0..n {
            assert!((last[r] - a[r * 3 + 2]).abs() < 1e-6);
        }
    }

    #[test]
    fn single_sample_path_is_dcil_core_bit_for_bit() {
        let m = net(&[5, 16, 16, 1]);
        let mut p = dcil_core::MlpParams::<5, 16, 16, 1>::ZERO;
        for (d, s) in p.iter_mut().zip(m.params()) {
            *d = *s;
        }
        let mut scratch = [Vec::new(), Vec::new()];
        let mut core_scratch = dcil_core::MlpScratch::ZERO;
        for k in 0..100 {
            let x: [f32; 5] = std::array::from_fn(|i| ((k * 5 + i) as f32 * 0.31).sin() * 3.0);
            let mut a = [0.0];
            let mut b = [0.0];
            m.forward_one(&x, &mut a, &mut scratch);
            p.view().forward_into(&x, &mut core_scratch, &mut b);
            assert_eq!(a[0].to_bits(), b[0].to_bits());
        }
    }

    #[test]
    fn batched_and_single_paths_agree_closely() {
        let m = net(&[5, 32, 32, 3]);
        let n = 9;
        let x = inputs(n, 5);
        let mut w = m.work(n);
        m.forward(&x, n, &mut w);
        let mut scratch = [Vec::new(), Vec::new()];
        for r in 0..n {
            let mut o = [0.0; 3];
            m.forward_one(&x[r * 5..r * 5 + 5], &mut o, &mut scratch);
            for (a, b) in o.iter().zip(&w.output()[r * 3..r * 3 + 3]) {
                assert!((a - b).abs() < 1e-5);
            }
        }
    }

    #[test]
    fn polyak_moves_towards_the_source() {
        let mut t = net(&[2, 2]);
        let mut s = t.clone();
        s.params_mut().iter_mut().for_each(|p| *p += 1.0);
        let before = t.params()[0];
        polyak(&mut t, &s, 0.25);
        assert!((t.params()[0] - (before + 0.25)).abs() < 1e-6);
    }
}
