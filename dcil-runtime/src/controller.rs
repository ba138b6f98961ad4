//! The controller: one deterministic tick per control period.

use dcil_core::format::LoadedPolicy;
use dcil_core::{
    ChainEvent, ChainState, GoalPolicy, GoalSpace, PolicyScratch, Recovery, SkillChain, TimeoutRule,
};

use crate::hal::{Actuator, Clock, Sensor};
use crate::safety::{FaultKind, SensorLimits, clamp_action};
use crate::trace::{Trace, TraceEntry};

/// Settings of a controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerConfig<const S: usize, const A: usize> {
    /// Range of every state coordinate; anything outside (or non-finite) is a fault.
    pub limits: SensorLimits<S>,
    /// Consecutive ticks without a fresh sample (or with a sensor error) tolerated before the
    /// stale fault. During them the safe action is written and the chain does not advance.
    pub stale_budget: u32,
    /// The action written in faults, on stale ticks, and once the chain has ended.
    pub safe_action: [f32; A],
    /// What the chain does when a skill times out.
    pub timeout_rule: TimeoutRule,
    /// Chain recovery: re-entry at the nearest skill when the state leaves the running
    /// skill's path (`None`: the paper's forward-only chain). See [`Recovery`].
    pub recovery: Option<Recovery>,
}

/// The most ticks without a fresh sample a controller may tolerate: a budget is a short gap in
/// the sensor stream (at a 40 ms period, this is 43 minutes), never "no limit".
pub const MAX_STALE_BUDGET: u32 = 65_535;

/// The recovery rule `dcil eval --pushes` measures by default (`docs/robustness.md`: chosen on
/// push seeds the reported runs do not use; re-entries only onto another skill's path, chosen
/// on the dev policies of issue 32).
pub const DEFAULT_RECOVERY: Recovery = Recovery {
    track_radius: 0.25,
    hold: 1,
    max_reentries: 4,
    max_step: 0.0,
    anywhere: false,
};

/// Controller settings no controller can run with (checked once, by [`Controller::new`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConfigError {
    /// A sensor bound is NaN, or a lower bound is above its upper bound (NaN bounds would
    /// switch the range check off).
    SensorLimits {
        /// The state coordinate.
        index: usize,
    },
    /// The stale budget is above [`MAX_STALE_BUDGET`].
    StaleBudget {
        /// The budget given.
        found: u32,
    },
    /// The safe action is not finite.
    SafeAction {
        /// The action coordinate.
        index: usize,
    },
    /// The recovery rule has a radius that is not finite and positive, or a hold of 0 ticks.
    Recovery,
}

impl core::fmt::Display for ConfigError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::SensorLimits { index } => {
                write!(f, "sensor limits of coordinate {index}: NaN or low > high")
            }
            Self::StaleBudget { found } => {
                write!(f, "stale budget {found} is above {MAX_STALE_BUDGET}")
            }
            Self::SafeAction { index } => write!(f, "safe action {index} is not finite"),
            Self::Recovery => write!(
                f,
                "recovery: the track radius must be finite and positive, the hold at least 1 tick"
            ),
        }
    }
}

impl<const S: usize, const A: usize> ControllerConfig<S, A> {
    /// Refuses settings that would switch a safety check off.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if let Some(index) = self.limits.first_invalid() {
            return Err(ConfigError::SensorLimits { index });
        }
        if self.stale_budget > MAX_STALE_BUDGET {
            return Err(ConfigError::StaleBudget {
                found: self.stale_budget,
            });
        }
        if let Some(index) = self.safe_action.iter().position(|a| !a.is_finite()) {
            return Err(ConfigError::SafeAction { index });
        }
        if self.recovery.is_some_and(|r| !r.is_valid()) {
            return Err(ConfigError::Recovery);
        }
        Ok(())
    }
}

/// The controller's mode: the chain's state, unless a fault overrides it
/// ([`Controller::mode`] derives it; nothing stores it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Not ticked yet: the chain starts on the first fresh sample.
    Ready,
    /// Running the chain.
    Running,
    /// The chain reached its last goal.
    Done,
    /// The chain ended without reaching its last goal.
    Failed,
    /// A fault; only [`Controller::reset`] leaves it.
    Fault(FaultKind),
}

/// What one tick did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickReport<const A: usize> {
    /// Tick counter (from 0).
    pub tick: u32,
    /// The skill acted for.
    pub skill: Option<u8>,
    /// The chain's event.
    pub event: Option<ChainEvent>,
    /// The action written (finite, within the bounds).
    pub action: [f32; A],
    /// The mode after the tick.
    pub mode: Mode,
    /// No fresh sample this tick.
    pub stale: bool,
}

/// A tick that could not act normally. The safe action has been written where possible.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RuntimeError<SE, AE> {
    /// The sensor failed (counted against the stale budget).
    Sensor(SE),
    /// The actuator failed; the controller is now in its fault state.
    Actuator(AE),
    /// The controller is in (or just entered) its fault state.
    Fault(FaultKind),
}

/// The controller over a loaded policy, keeping the last `D` ticks in a trace.
#[derive(Debug)]
pub struct Controller<
    't,
    'w,
    const S: usize,
    const G: usize,
    const IN: usize,
    const H1: usize,
    const H2: usize,
    const A: usize,
    const N: usize,
    const D: usize,
> {
    policy: &'t GoalPolicy<'w, S, G, IN, H1, H2, A>,
    space: &'t GoalSpace<S, G>,
    chain: SkillChain<'t, S, G, N>,
    cfg: ControllerConfig<S, A>,
    safe: [f32; A],
    scratch: PolicyScratch<IN, H1, H2, A>,
    state: [f32; S],
    /// The latched fault; only [`Controller::reset`] clears it.
    fault: Option<FaultKind>,
    tick: u32,
    stale: u32,
    last_now: Option<u64>,
    trace: Trace<A, D>,
}

impl<
    't,
    'w,
    const S: usize,
    const G: usize,
    const IN: usize,
    const H1: usize,
    const H2: usize,
    const A: usize,
    const N: usize,
    const D: usize,
> Controller<'t, 'w, S, G, IN, H1, H2, A, N, D>
{
    /// A controller for `loaded`, once `cfg` is valid ([`ControllerConfig::validate`]). The
    /// safe action is clamped into the policy's bounds.
    pub fn new(
        loaded: &'t LoadedPolicy<'w, S, G, IN, H1, H2, A, N>,
        cfg: ControllerConfig<S, A>,
    ) -> Result<Self, ConfigError> {
        cfg.validate()?;
        let bounds = loaded.policy.bounds();
        let mut safe = cfg.safe_action;
        clamp_action(&mut safe, bounds.low(), bounds.high(), bounds.mid());
        Ok(Self {
            policy: &loaded.policy,
            space: &loaded.goal_space,
            chain: SkillChain::new(&loaded.skills, &loaded.goal_space, cfg.timeout_rule)
                .with_recovery(cfg.recovery),
            cfg,
            safe,
            scratch: PolicyScratch::ZERO,
            state: [0.0; S],
            fault: None,
            tick: 0,
            stale: 0,
            last_now: None,
            trace: Trace::new(),
        })
    }

    /// The mode: the fault if one is latched, else the chain's state.
    pub fn mode(&self) -> Mode {
        match (self.fault, self.chain.state()) {
            (Some(kind), _) => Mode::Fault(kind),
            (None, ChainState::Idle) => Mode::Ready,
            (None, ChainState::Running { .. }) => Mode::Running,
            (None, ChainState::Done) => Mode::Done,
            (None, ChainState::Failed { .. }) => Mode::Failed,
        }
    }
    /// The last fresh state.
    pub fn state(&self) -> &[f32; S] {
        &self.state
    }
    /// The trace of the last ticks.
    pub fn trace(&self) -> &Trace<A, D> {
        &self.trace
    }
    /// Skills reached so far.
    pub fn skills_reached(&self) -> usize {
        self.chain.reached_count()
    }
    /// The (clamped) safe action.
    pub fn safe_action(&self) -> &[f32; A] {
        &self.safe
    }

    /// Back to `Ready` (clears faults, the chain and the stale count; keeps the trace).
    pub fn reset(&mut self) {
        self.chain.reset();
        self.fault = None;
        self.stale = 0;
        self.last_now = None;
    }

    fn record(
        &mut self,
        now_us: u64,
        skill: Option<u8>,
        event: Option<ChainEvent>,
        action: [f32; A],
        fault: Option<FaultKind>,
    ) {
        self.trace.push(TraceEntry {
            tick: self.tick,
            now_us,
            skill,
            event,
            action,
            fault,
        });
    }

    fn fault<SE, AE>(
        &mut self,
        now_us: u64,
        kind: FaultKind,
        act: &mut impl Actuator<A>,
    ) -> RuntimeError<SE, AE> {
        self.fault = Some(kind);
        // Best effort: the actuator may be what failed.
        let _ = act.write(&self.safe);
        self.record(now_us, None, None, self.safe, Some(kind));
        self.tick = self.tick.wrapping_add(1);
        RuntimeError::Fault(kind)
    }

    /// One control tick at time `now_us`.
    pub fn tick<Se: Sensor<S>, Ac: Actuator<A>>(
        &mut self,
        now_us: u64,
        sensor: &mut Se,
        actuator: &mut Ac,
    ) -> Result<TickReport<A>, RuntimeError<Se::Error, Ac::Error>> {
        if let Some(kind) = self.fault {
            let _ = actuator.write(&self.safe);
            return Err(RuntimeError::Fault(kind));
        }
        match self.last_now {
            Some(t) if now_us < t => {
                return Err(self.fault(now_us, FaultKind::ClockWentBack, actuator));
            }
            Some(t) if now_us == t => {
                return Err(self.fault(now_us, FaultKind::ClockStalled, actuator));
            }
            _ => {}
        }
        self.last_now = Some(now_us);

        let mut fresh = [0.0f32; S];
        let read = sensor.read(&mut fresh);
        let sensor_err = match read {
            Ok(true) => None,
            Ok(false) => Some(None),
            Err(e) => Some(Some(e)),
        };
        if let Some(err) = sensor_err {
            self.stale = self.stale.saturating_add(1);
            if self.stale > self.cfg.stale_budget {
                let kind = if err.is_some() {
                    FaultKind::SensorError
                } else {
                    FaultKind::Stale { ticks: self.stale }
                };
                return Err(self.fault(now_us, kind, actuator));
            }
            if let Err(e) = actuator.write(&self.safe) {
                return Err(self.actuator_failed(now_us, e));
            }
            self.record(now_us, None, None, self.safe, None);
            let report = TickReport {
                tick: self.tick,
                skill: None,
                event: None,
                action: self.safe,
                mode: self.mode(),
                stale: true,
            };
            self.tick = self.tick.wrapping_add(1);
            return match err {
                Some(e) => Err(RuntimeError::Sensor(e)),
                None => Ok(report),
            };
        }
        self.stale = 0;
        if let Err(kind) = self.cfg.limits.check(&fresh) {
            return Err(self.fault(now_us, kind, actuator));
        }
        self.state = fresh;

        let started = (self.chain.state() == ChainState::Idle).then(|| self.chain.start());
        let step = self.chain.step(&self.space.project(&self.state));
        let event = step.event.or(started);
        let (skill, action) = match step.active {
            Some((i, sk)) => {
                let mut a = [0.0f32; A];
                self.policy
                    .act_into(&self.state, &sk.goal, &mut self.scratch, &mut a);
                clamp_action(
                    &mut a,
                    self.policy.bounds().low(),
                    self.policy.bounds().high(),
                    &self.safe,
                );
                (u8::try_from(i).ok(), a)
            }
            None => (None, self.safe),
        };
        if let Err(e) = actuator.write(&action) {
            return Err(self.actuator_failed(now_us, e));
        }
        self.record(now_us, skill, event, action, None);
        let report = TickReport {
            tick: self.tick,
            skill,
            event,
            action,
            mode: self.mode(),
            stale: false,
        };
        self.tick = self.tick.wrapping_add(1);
        Ok(report)
    }

    /// [`Self::tick`] at the time `clock` reads. A clock error writes the safe action and is
    /// a fault ([`FaultKind::ClockWentBack`] covers both a failing and a backwards clock).
    pub fn tick_with_clock<Cl: Clock, Se: Sensor<S>, Ac: Actuator<A>>(
        &mut self,
        clock: &mut Cl,
        sensor: &mut Se,
        actuator: &mut Ac,
    ) -> Result<TickReport<A>, RuntimeError<Se::Error, Ac::Error>> {
        match clock.now_us() {
            Ok(now) => self.tick(now, sensor, actuator),
            Err(_) => {
                let now = self.last_now.unwrap_or(0);
                Err(self.fault(now, FaultKind::ClockWentBack, actuator))
            }
        }
    }

    fn actuator_failed<SE, AE>(&mut self, now_us: u64, e: AE) -> RuntimeError<SE, AE> {
        let _ = self.fault::<SE, AE>(now_us, FaultKind::ActuatorError, &mut NoActuator);
        RuntimeError::Actuator(e)
    }
}

/// Stands in for a failed actuator when recording the fault.
struct NoActuator;

impl<const A: usize> Actuator<A> for NoActuator {
    type Error = ();
    fn write(&mut self, _: &[f32; A]) -> Result<(), ()> {
        Ok(())
    }
}
