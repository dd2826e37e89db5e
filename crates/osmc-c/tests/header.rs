//! `include/osmc.h` is what cbindgen generates from the crate's sources now: a changed
//! signature or doc comment without the header regenerated fails here.
//! `OSMC_BLESS=1 cargo test -p osmc-c --test suite header` writes it.

use std::path::Path;

#[test]
fn the_committed_header_is_the_generated_one() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).expect("cbindgen.toml");
    let mut generated = Vec::new();
    cbindgen::Builder::new()
        .with_config(config)
        .with_src(dir.join("src/lib.rs"))
        .generate()
        .expect("cbindgen parses the crate")
        .write(&mut generated);
    let generated = String::from_utf8(generated).expect("UTF-8 header");
    let path = dir.join("include/osmc.h");
    if std::env::var_os("OSMC_BLESS").is_some_and(|v| v == "1") {
        std::fs::write(&path, &generated).expect("write include/osmc.h");
        return;
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    if committed != generated {
        let line = committed
            .lines()
            .zip(generated.lines())
            .position(|(a, b)| a != b)
            .unwrap_or_else(|| committed.lines().count().min(generated.lines().count()));
        panic!(
            "include/osmc.h is stale from line {}: regenerate it with \
             `OSMC_BLESS=1 cargo test -p osmc-c --test suite header`\n\
             committed: {:?}\ngenerated: {:?}",
            line + 1,
            committed.lines().nth(line),
            generated.lines().nth(line)
        );
    }
}
