//! Records how the core was compiled, for `insloop._core.__build__`: the
//! benchmarks print it, so a figure says which build it is of (the plain
//! `pip install .`, or scripts/build_pgo.py's instrumented or optimised one).

fn main() {
    // Cargo hands a build script the rustc flags of the target it builds,
    // one per 0x1F-separated field.
    let flags = std::env::var("CARGO_ENCODED_RUSTFLAGS").unwrap_or_default();
    let flags: Vec<&str> = flags.split('\x1f').filter(|f| !f.is_empty()).collect();
    let has = |prefix: &str| {
        flags
            .iter()
            .zip(flags.iter().skip(1).chain(std::iter::once(&"")))
            .any(|(f, next)| {
                // "-Cname=…" or "-C" "name=…"
                f.strip_prefix("-C")
                    .is_some_and(|rest| rest.starts_with(prefix))
                    || (*f == "-C" && next.starts_with(prefix))
            })
    };
    let mut build = if has("profile-use") {
        "profile-guided".to_string()
    } else if has("profile-generate") {
        "instrumented".to_string()
    } else {
        "plain".to_string()
    };
    if has("target-cpu=native") {
        build.push_str(", target-cpu=native");
    }
    // The cargo profile's name (`dist` for pip): the folder above `build/`
    // in OUT_DIR (PROFILE says only "release" or "debug").
    let out_dir = std::env::var("OUT_DIR").unwrap_or_default();
    let parts: Vec<&str> = out_dir.split(['/', '\\']).collect();
    let profile = parts
        .iter()
        .rposition(|p| *p == "build")
        .and_then(|i| i.checked_sub(1))
        .map_or_else(
            || std::env::var("PROFILE").unwrap_or_default(),
            |i| parts[i].to_string(),
        );
    let opt = std::env::var("OPT_LEVEL").unwrap_or_default();
    println!("cargo:rustc-env=INSLOOP_BUILD={build} (cargo {profile}, opt-level {opt})");
    println!("cargo:rerun-if-env-changed=CARGO_ENCODED_RUSTFLAGS");
}
