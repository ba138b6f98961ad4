//! A DCIL run's checkpoint: its [`State`] in the envelope of [`crate::checkpoint`].

use super::{State, Trainer};
use crate::checkpoint::{self, CheckpointError};
use crate::config::TrainConfig;

impl<const S: usize, const G: usize, const A: usize> Trainer<S, G, A> {
    /// The run's state as checkpoint bytes. Call it when [`Trainer::run`] has returned (the
    /// environment's state is then part of the run's state).
    pub fn checkpoint(&mut self) -> Vec<u8> {
        self.st.wall_before += self.t0.elapsed().as_secs_f64();
        self.t0 = std::time::Instant::now();
        checkpoint::seal(&self.st, &self.config)
    }

    /// A run resumed from checkpoint `bytes`, made with the same `config` for a table of
    /// `skills` skills.
    pub fn resume(
        bytes: &[u8],
        config: &TrainConfig,
        skills: usize,
    ) -> Result<Self, CheckpointError> {
        let st: State<S, G, A> = checkpoint::open(bytes, config)?;
        if st.stats.len() != skills || st.skill >= skills {
            return Err(CheckpointError::Decode(format!(
                "made for {} skills, not {skills}",
                st.stats.len()
            )));
        }
        Ok(Self::with_state(st, config))
    }
}
