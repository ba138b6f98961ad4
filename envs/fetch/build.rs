//! With the simulator (feature `mujoco`), the library folder and the assets folder that
//! `target/mujoco/env.sh` set at build time are remembered, so that tests and examples run
//! without that environment: an rpath for libmujoco, and the assets' folder as the fallback
//! of `DCIL_FETCH_ASSETS` (`sim::assets_dir`).
fn main() {
    println!("cargo:rerun-if-env-changed=MUJOCO_DYNAMIC_LINK_DIR");
    println!("cargo:rerun-if-env-changed=DCIL_FETCH_ASSETS");
    if std::env::var_os("CARGO_FEATURE_MUJOCO").is_none() {
        return;
    }
    if let Ok(dir) = std::env::var("MUJOCO_DYNAMIC_LINK_DIR") {
        for kind in ["tests", "examples"] {
            println!("cargo:rustc-link-arg-{kind}=-Wl,-rpath,{dir}");
        }
    }
    if let Ok(assets) = std::env::var("DCIL_FETCH_ASSETS") {
        println!("cargo:rustc-env=DCIL_FETCH_ASSETS_AT_BUILD={assets}");
    }
}
