//! Tells the `flexlink` binary where cargo puts this profile's outputs (`target/<profile>`, three
//! folders above `OUT_DIR`), so that `flexlink fmu` finds the shared library (`libflexlink.so`,
//! this package's cdylib) built beside it, also when `cargo install` put the binary elsewhere.

fn main() {
    let out = std::env::var_os("OUT_DIR").map(std::path::PathBuf::from);
    if let Some(dir) = out.as_ref().and_then(|o| o.ancestors().nth(3)) {
        println!("cargo:rustc-env=FLEXLINK_PROFILE_DIR={}", dir.display());
    }
    println!("cargo:rerun-if-changed=build.rs");
}
