//! From trained networks to dcil-core's fixed-size policy.
//!
//! The actor's two hidden layers are copied as they are; of its output layer only the mean
//! head (the first `A` rows) is kept, since the deployed policy is SAC's deterministic action
//! `tanh(mean)`.

use dcil_core::MlpParams;

use crate::nn::Mlp;

/// The trained actor does not have the shape of the fixed-size policy type.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ExportShapeError {
    /// The trained actor's layer sizes.
    pub trained: Vec<usize>,
    /// The sizes the policy type needs (`[IN, H1, H2, 2·A]`).
    pub wanted: [usize; 4],
}

impl std::fmt::Display for ExportShapeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "actor has layers {:?}, the policy type needs {:?}",
            self.trained, self.wanted
        )
    }
}

impl std::error::Error for ExportShapeError {}

/// Copies the actor's weights into dcil-core's parameters (mean head only).
pub fn actor_params<const IN: usize, const H1: usize, const H2: usize, const A: usize>(
    actor: &Mlp,
) -> Result<MlpParams<IN, H1, H2, A>, ExportShapeError> {
    let wanted = [IN, H1, H2, 2 * A];
    if actor.sizes() != wanted {
        return Err(ExportShapeError {
            trained: actor.sizes().to_vec(),
            wanted,
        });
    }
    let mut p = MlpParams::ZERO;
    let (w1, b1) = actor.layer(0);
    let (w2, b2) = actor.layer(1);
    let (w3, b3) = actor.layer(2);
    p.w1.as_flattened_mut().copy_from_slice(w1);
    p.b1.copy_from_slice(b1);
    p.w2.as_flattened_mut().copy_from_slice(w2);
    p.b2.copy_from_slice(b2);
    // Row-major: the first A rows of the output layer are the mean head.
    p.w3.as_flattened_mut().copy_from_slice(&w3[..A * H2]);
    p.b3.copy_from_slice(&b3[..A]);
    Ok(p)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::norm::RunningNorm;
    use crate::sac::{Sac, SacConfig};
    use dcil_core::{ActionBounds, GoalPolicy, PolicyScratch};
    use rand_core::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    #[test]
    fn trainer_and_core_deterministic_actions_are_bit_identical() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let cfg = SacConfig {
            actor_hidden: [32, 24],
            critic_hidden: vec![16],
            ..SacConfig::default()
        };
        let mut sac = Sac::new(cfg, 5, 2, 4, &mut rng);
        let mut norm = RunningNorm::new(5, 10.0);
        for k in 0..50 {
            norm.update(&[k as f32 * 0.1, 2.0, (k as f32).sin(), 1.0, -(k as f32)]);
        }
        let params = actor_params::<5, 32, 24, 2>(sac.actor()).unwrap();
        let bounds = ActionBounds::new([-1.0; 2], [1.0; 2]).unwrap();
        let policy: GoalPolicy<'_, 3, 2, 5, 32, 24, 2> =
            GoalPolicy::new(norm.snapshot().unwrap(), params.view(), bounds).unwrap();
        let mut scratch = PolicyScratch::ZERO;
        let mut obs = [0.0; 5];
        for k in 0..200 {
            let x: [f32; 5] = std::array::from_fn(|i| ((k * 5 + i) as f32 * 0.37).sin() * 4.0);
            norm.normalize(&x, &mut obs);
            let mut trainer = [0.0; 2];
            sac.act_deterministic(&obs, &mut trainer);
            let mut device = [0.0; 2];
            scratch.input = x;
            policy.act_on_input(&mut scratch, &mut device);
            assert_eq!(
                trainer.map(f32::to_bits),
                device.map(f32::to_bits),
                "input {x:?}"
            );
        }
    }

    #[test]
    fn wrong_shapes_are_refused() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let sac = Sac::new(
            SacConfig {
                actor_hidden: [8, 8],
                ..SacConfig::default()
            },
            5,
            1,
            4,
            &mut rng,
        );
        let e = actor_params::<5, 8, 16, 1>(sac.actor()).unwrap_err();
        assert_eq!(e.wanted, [5, 8, 16, 2]);
        assert_eq!(e.trained, vec![5, 8, 8, 2]);
    }
}
