//! Settings files of any text: an error or a valid configuration that round-trips, never a
//! panic.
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
    }
});
