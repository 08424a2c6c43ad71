//! Gives liboctocell.so a soname that follows the ABI: `liboctocell.so.MAJOR` from 1.0 on,
//! `liboctocell.so.0.MINOR` before (where every minor version may change the ABI). Programs
//! linked with `-loctocell` record the soname, so the build also places a link of that name
//! beside the library in cargo's output folder: they then run from there too.
use std::path::PathBuf;

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    if std::env::var("CARGO_CFG_TARGET_OS").as_deref() != Ok("linux") {
        return;
    }
    let major = std::env::var("CARGO_PKG_VERSION_MAJOR").unwrap();
    let minor = std::env::var("CARGO_PKG_VERSION_MINOR").unwrap();
    let soname = if major == "0" { format!("liboctocell.so.0.{minor}") } else { format!("liboctocell.so.{major}") };
    println!("cargo:rustc-cdylib-link-arg=-Wl,-soname,{soname}");
    // OUT_DIR is <target>/<profile>/build/<package>-<hash>/out: the library goes to <profile>.
    let out = PathBuf::from(std::env::var("OUT_DIR").unwrap());
    if let Some(profile_dir) = out.ancestors().nth(3) {
        let link = profile_dir.join(&soname);
        let _ = std::fs::remove_file(&link);
        // Best effort: a read-only or foreign target folder only loses the convenience link.
        #[cfg(unix)]
        let _ = std::os::unix::fs::symlink("liboctocell.so", &link);
    }
}
