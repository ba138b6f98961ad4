//! Small fallible traits for the controller's peripherals (embedded-hal style: each has its
//! own error type, and nothing here allocates).

/// A state sensor: fills `out` with the current state.
pub trait Sensor<const S: usize> {
    /// The sensor's error.
    type Error: core::fmt::Debug;
    /// Reads the state. `Ok(false)` means no new sample this tick (stale).
    fn read(&mut self, out: &mut [f32; S]) -> Result<bool, Self::Error>;
}

/// An actuator that takes one action per tick.
pub trait Actuator<const A: usize> {
    /// The actuator's error.
    type Error: core::fmt::Debug;
    /// Applies `action` (always finite and within the policy's bounds).
    fn write(&mut self, action: &[f32; A]) -> Result<(), Self::Error>;
}

/// A monotonic clock in microseconds.
pub trait Clock {
    /// The clock's error.
    type Error: core::fmt::Debug;
    /// The current time.
    fn now_us(&mut self) -> Result<u64, Self::Error>;
}

impl<T: Sensor<S> + ?Sized, const S: usize> Sensor<S> for &mut T {
    type Error = T::Error;
    fn read(&mut self, out: &mut [f32; S]) -> Result<bool, Self::Error> {
        (**self).read(out)
    }
}

impl<T: Actuator<A> + ?Sized, const A: usize> Actuator<A> for &mut T {
    type Error = T::Error;
    fn write(&mut self, action: &[f32; A]) -> Result<(), Self::Error> {
        (**self).write(action)
    }
}
