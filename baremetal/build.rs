use std::{env, fs, path::PathBuf};

fn main() {
    // memory.x where the linker finds it; -Tlink.x here, not in rustflags (a RUSTFLAGS
    // variable would silently replace config rustflags).
    let out = PathBuf::from(env::var_os("OUT_DIR").unwrap());
    fs::copy("memory.x", out.join("memory.x")).unwrap();
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rustc-link-arg-bins=-Tlink.x");
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-changed=build.rs");
}
