//! `cfg(dcil_dsp)` on targets with the ARMv7E-M DSP extension (Cortex-M4/M7, thumbv7em;
//! Cortex-M33/M55, thumbv8m.main), whose SMLAD the int8 kernel uses. Stable Rust has no
//! `target_feature = "dsp"` cfg, so the target name decides.
fn main() {
    println!("cargo::rustc-check-cfg=cfg(dcil_dsp)");
    println!("cargo::rerun-if-env-changed=TARGET");
    let target = std::env::var("TARGET").unwrap_or_default();
    if target.starts_with("thumbv7em") || target.starts_with("thumbv8m.main") {
        println!("cargo::rustc-cfg=dcil_dsp");
    }
}
