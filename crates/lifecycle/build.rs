//! No build step: this script exists so that cargo resolves lifecycle's [build-dependencies],
//! which hold the compile-time crates at the features the `viewer` feature's rerun turns on (so
//! that the viewer build reuses the default build's proc macros; Cargo.toml says why).

fn main() {
    println!("cargo::rerun-if-changed=build.rs");
}
