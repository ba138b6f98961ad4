//! A `fetch` build remembers where libmujoco was at build time (an rpath), so that `dcil`
//! starts without `source target/mujoco/env.sh`.
fn main() {
    println!("cargo:rerun-if-env-changed=MUJOCO_DYNAMIC_LINK_DIR");
    if std::env::var_os("CARGO_FEATURE_FETCH").is_none() {
        return;
    }
    if let Ok(dir) = std::env::var("MUJOCO_DYNAMIC_LINK_DIR") {
        for kind in ["bins", "tests"] {
            println!("cargo:rustc-link-arg-{kind}=-Wl,-rpath,{dir}");
        }
    }
}
