//! Builds the DART shim (cpp/dart_shim.cc) through cxx-build and links
//! Debian's DART 6.12 libraries by name.

fn main() {
    // Fail early with the fix, not with a missing header deep in the C++ build.
    let found = std::process::Command::new("pkg-config").args(["--exists", "dart"]).status().is_ok_and(|s| s.success());
    if !found {
        panic!(
            "DART 6.12 not found by pkg-config: install Debian's libdart-dev libdart-utils-urdf-dev \
             libdart-collision-ode-dev libdart-collision-bullet-dev pkg-config (./dev.sh setup does it)"
        );
    }
    let mut build = cxx_build::bridge("src/lib.rs");
    build.file("cpp/dart_shim.cc");
    // pkg-config's flags for dart inject -std=c++11; add ours after them.
    if let Ok(out) = std::process::Command::new("pkg-config").args(["--cflags", "dart"]).output() {
        let flags = String::from_utf8_lossy(&out.stdout).to_string();
        for flag in flags.split_whitespace() {
            if let Some(dir) = flag.strip_prefix("-I") {
                build.include(dir);
            }
        }
    }
    build.include("/usr/include/eigen3");
    build.include("/usr/include/bullet");
    build.flag("-std=c++17");
    build.flag_if_supported("-Wno-deprecated-declarations");
    build.flag_if_supported("-Wno-unused-parameter");
    build.opt_level(2);
    build.compile("quadgait_dart_shim");

    println!("cargo:rerun-if-changed=src/lib.rs");
    println!("cargo:rerun-if-changed=cpp/dart_shim.h");
    println!("cargo:rerun-if-changed=cpp/dart_shim.cc");
    for lib in [
        "dart-utils-urdf",
        "dart-utils",
        "dart-collision-ode",
        "dart-collision-bullet",
        "dart-external-odelcpsolver",
        "dart",
        "fcl",
        "ccd",
        "BulletCollision",
        "LinearMath",
        "ode",
    ] {
        println!("cargo:rustc-link-lib=dylib={lib}");
    }
}
