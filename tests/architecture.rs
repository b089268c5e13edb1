//! Architecture invariant (ARCHITECTURE.md): the numerical core is pure. It does no
//! I/O and never imports the async or HTTP stack, the job store or the file system.

use std::path::Path;

const FORBIDDEN: [&str; 13] = [
    "axum",
    "tokio",
    "tower",
    "tower_http",
    "hyper",
    "reqwest",
    "rusqlite",
    "sqlx",
    "metrics",
    "tracing",
    "std::fs",
    "std::net",
    "std::process",
];

fn rust_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

#[test]
fn the_core_imports_no_service_crate_and_does_no_io() {
    let mut files = Vec::new();
    rust_files(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("src/core"),
        &mut files,
    );
    assert!(files.len() > 10, "found only {} core files", files.len());
    for file in files {
        let text = std::fs::read_to_string(&file).unwrap();
        for (n, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            for crate_name in FORBIDDEN {
                let used = code.contains(&format!("use {crate_name}"))
                    || code.contains(&format!("{crate_name}::"));
                assert!(
                    !used,
                    "{}:{}: the core must not use {crate_name}: {line}",
                    file.display(),
                    n + 1
                );
            }
        }
    }
}
