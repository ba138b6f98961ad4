//! Settings files of any text: an error or a valid configuration that round-trips (in both
//! its plain and its full text), never a panic; its memory estimate is a figure for every
//! accepted configuration (saturating, never an overflow), at least the replay buffer's size.
#![no_main]

use dcil_train::config::TrainConfig;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(c) = TrainConfig::from_toml(text) {
        assert!(c.validate().is_ok());
        let again = TrainConfig::from_toml(&c.to_toml()).expect("what it writes reads back");
        assert_eq!(again.hash(), c.hash());
        let full = TrainConfig::from_toml(&c.to_toml_full()).expect("the full text reads back");
        assert_eq!(full.hash(), c.hash());
        for (s, g, a) in [(3, 2, 1), (46, 4, 9)] {
            let m = c.memory_estimate(s, g, a);
            assert!(m >= c.sac.buffer_size as u64, "{m}");
        }
    }
});
