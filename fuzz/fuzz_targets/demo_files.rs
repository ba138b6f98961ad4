//! Demonstration files (CSV, JSON, NumPy `.npy`) of any bytes: an error or a demonstration of
//! at least two finite states, never a panic.
#![no_main]

use std::path::Path;

use dcil_maze::policy::STATE_NAMES;
use dcil_train::demo;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let path = Path::new("fuzz");
    let text = String::from_utf8_lossy(data);
    for d in [
        demo::parse_csv(path, &text, &STATE_NAMES),
        demo::parse_json::<3>(path, &text),
        demo::parse_npy::<3>(path, data),
    ]
    .into_iter()
    .flatten()
    {
        assert!(d.states.len() >= demo::MIN_STATES);
        assert!(d.states.iter().flatten().all(|v| v.is_finite()));
        let _ = dcil_maze::env::check_demo(&d);
    }
});
