//! Post-training int8 quantisation of the exported actor (dcil-core's `nn::quant` contract).
//!
//! Weights: per output row, symmetric, `scale = max|w| / 127`, `q = round(w / scale)`.
//! Activations: per layer input, the multiplier `m = 32767 / max|x|` for the first layer's
//! (i16) and `255 / max x` for the hidden layers' (u8, after ReLU), with the maxima taken over
//! calibration inputs run through the f32 network (the trainer passes replay states with their
//! goals). The integer sum's output scale is `scale / m`. The forward pass below calls the
//! device's kernels, so it gives the loaded int8 blob's bits.

use dcil_core::format::Int8Layer;
use dcil_core::nn::{activation, kernel, quant};

/// One quantised layer (run-time sizes).
#[derive(Debug, Clone, PartialEq)]
pub struct QLayer {
    /// Inputs.
    pub fan_in: usize,
    /// The input multiplier `m`.
    pub in_mul: f32,
    /// Per-output scale of the integer sum.
    pub scale: Vec<f32>,
    /// Per-output bias.
    pub bias: Vec<f32>,
    /// Row-major weights, two's-complement bytes.
    pub weights: Vec<u8>,
}

/// The int8 actor: three layers, ReLU between them.
#[derive(Debug, Clone, PartialEq)]
pub struct Int8Actor {
    /// Input → hidden 1 → hidden 2 → output.
    pub layers: [QLayer; 3],
}

/// The largest |x| over `xs`, or 0.
fn max_abs(xs: &[f32]) -> f32 {
    xs.iter().fold(0.0f32, |m, x| m.max(x.abs()))
}

/// `levels / max`, or 1 when the calibration saw only zeros (or nothing finite).
fn multiplier(levels: f32, max: f32) -> f32 {
    if max.is_finite() && max > 0.0 {
        levels / max
    } else {
        1.0
    }
}

impl Int8Actor {
    /// Quantises the f32 actor `flat` (dcil-core's flat order: w1 b1 w2 b2 w3 b3, row-major) of
    /// layer sizes `sizes = [I, H1, H2, A]`, calibrated on `calibration`: normalised inputs,
    /// `I` values each. Without calibration inputs every multiplier is 1.
    pub fn calibrate(flat: &[f32], sizes: [usize; 4], calibration: &[f32]) -> Self {
        let mut at = 0;
        let mut split = |i: usize, o: usize| {
            let w = &flat[at..at + i * o];
            let b = &flat[at + i * o..at + i * o + o];
            at += i * o + o;
            (w, b)
        };
        let parts = [
            split(sizes[0], sizes[1]),
            split(sizes[1], sizes[2]),
            split(sizes[2], sizes[3]),
        ];
        // The largest input of each layer over the calibration set, through the f32 network.
        let mut max = [0.0f32; 3];
        let mut h1 = vec![0.0f32; sizes[1]];
        let mut h2 = vec![0.0f32; sizes[2]];
        for x in calibration.chunks_exact(sizes[0]) {
            kernel::affine_into(parts[0].0, parts[0].1, x, &mut h1);
            activation::relu_in_place(&mut h1);
            kernel::affine_into(parts[1].0, parts[1].1, &h1, &mut h2);
            activation::relu_in_place(&mut h2);
            max[0] = max[0].max(max_abs(x));
            max[1] = max[1].max(max_abs(&h1));
            max[2] = max[2].max(max_abs(&h2));
        }
        let layer = |k: usize| {
            let (w, b) = parts[k];
            let fan_in = sizes[k];
            let levels = if k == 0 {
                quant::IN_MAX
            } else {
                quant::HIDDEN_MAX
            };
            let in_mul = multiplier(levels, max[k]);
            let mut scale = Vec::with_capacity(b.len());
            let mut weights = Vec::with_capacity(w.len());
            for row in w.chunks_exact(fan_in) {
                let amax = max_abs(row);
                let s = if amax > 0.0 { amax / quant::W_MAX } else { 1.0 };
                weights.extend(row.iter().map(|v| quant::quantize_weight(*v, s)));
                scale.push(s / in_mul);
            }
            QLayer {
                fan_in,
                in_mul,
                scale,
                bias: b.to_vec(),
                weights,
            }
        };
        Self {
            layers: [layer(0), layer(1), layer(2)],
        }
    }

    /// The network's output for the normalised input `x` (dcil-core's int8 arithmetic).
    pub fn forward(&self, x: &[f32], out: &mut [f32]) {
        let mut input = x.to_vec();
        for (k, l) in self.layers.iter().enumerate() {
            // The first layer's input, kept as the device keeps it (`quant::input_slot`).
            let mut first = vec![0i16; if k == 0 { l.fan_in } else { 0 }];
            quant::quantize_input_into(&input, l.in_mul, &mut first);
            let hidden: Vec<u8> = if k > 0 {
                input
                    .iter()
                    .map(|v| quant::quantize_hidden(*v, l.in_mul))
                    .collect()
            } else {
                Vec::new()
            };
            input = l
                .weights
                .chunks_exact(l.fan_in)
                .zip(l.scale.iter().zip(&l.bias))
                .map(|(row, (s, b))| {
                    let acc = if k == 0 {
                        quant::dot_input(row, &first)
                    } else {
                        quant::dot_hidden(row, &hidden)
                    };
                    let v = quant::dequantize(acc, *s, *b);
                    if k < 2 { activation::relu(v) } else { v }
                })
                .collect();
        }
        for (o, v) in out.iter_mut().zip(&input) {
            *o = *v;
        }
    }

    /// The layers as the blob encoder takes them.
    pub fn blob_layers(&self) -> [Int8Layer<'_>; 3] {
        self.layers.each_ref().map(|l| Int8Layer {
            in_mul: l.in_mul,
            scale: &l.scale,
            bias: &l.bias,
            weights: &l.weights,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantised_network_stays_close_to_the_f32_one() {
        let sizes = [5, 16, 12, 2];
        let count = 5 * 16 + 16 + 16 * 12 + 12 + 12 * 2 + 2;
        let flat: Vec<f32> = (0..count).map(|k| (k as f32 * 0.731).sin() * 0.5).collect();
        let calib: Vec<f32> = (0..500).map(|k| (k as f32 * 1.37).sin() * 3.0).collect();
        let q = Int8Actor::calibrate(&flat, sizes, &calib);
        let mut h1 = vec![0.0; 16];
        let mut h2 = vec![0.0; 12];
        let mut worst = 0.0f32;
        for x in calib.chunks_exact(5) {
            let mut f = [0.0f32; 2];
            kernel::affine_into(&flat[..80], &flat[80..96], x, &mut h1);
            activation::relu_in_place(&mut h1);
            kernel::affine_into(&flat[96..288], &flat[288..300], &h1, &mut h2);
            activation::relu_in_place(&mut h2);
            kernel::affine_into(&flat[300..324], &flat[324..326], &h2, &mut f);
            let mut g = [0.0f32; 2];
            q.forward(x, &mut g);
            worst = worst.max((f[0] - g[0]).abs()).max((f[1] - g[1]).abs());
        }
        // Outputs are O(1); 8-bit steps on three layers keep the error within a few percent.
        assert!(worst < 0.05, "largest error {worst}");
        assert!(worst > 0.0, "quantisation changes something");
    }

    #[test]
    fn weights_use_the_full_range_per_row() {
        // 2 → 1 → 1 → 1: w1 b1, w2 (a zero row) b2, w3 b3.
        let flat = [0.5f32, -0.25, 0.0, 0.0, 1.0, 2.0, 0.0];
        let q = Int8Actor::calibrate(&flat, [2, 1, 1, 1], &[1.0, -2.0]);
        let l = &q.layers[0];
        assert_eq!(
            l.weights.iter().map(|b| *b as i8).collect::<Vec<_>>(),
            [127, -64]
        );
        assert_eq!(l.in_mul, 32767.0 / 2.0);
        assert_eq!(l.scale, [(0.5 / 127.0) / (32767.0 / 2.0)]);
        // The zero row: scale 1 before the multiplier, weights 0.
        assert_eq!(q.layers[1].weights, [0]);
        assert_eq!(q.layers[2].weights, [127]);
    }
}
