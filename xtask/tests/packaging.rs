//! The workspace's manifests carry what crates.io and docs.rs expect of a library crate, and
//! every internal dependency has a version beside its path (without one, `cargo package` drops
//! or cannot resolve it). Read through `cargo metadata`, the resolved view of every manifest.
//! `.ci/run` also packages every crate and dry-run publishes the libraries.

use std::path::Path;
use std::process::Command;

use serde_json::Value;

/// The library crates, in dependency (publishing) order.
const LIBRARIES: [&str; 7] = [
    "fqi-plants",
    "fqi-transitions",
    "fqi-tiles",
    "fqi-cmac",
    "fqi-trees",
    "fqi",
    "fqi-paper",
];

fn metadata() -> Value {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned());
    let out = Command::new(cargo)
        .args([
            "metadata",
            "--no-deps",
            "--format-version",
            "1",
            "--offline",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo metadata runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn every_library_crate_has_its_package_metadata() {
    let metadata = metadata();
    let packages = metadata["packages"].as_array().unwrap();
    let package = |name: &str| {
        packages
            .iter()
            .find(|p| p["name"] == name)
            .unwrap_or_else(|| panic!("no package {name}"))
    };
    let rust_versions: Vec<&str> = LIBRARIES
        .iter()
        .map(|name| package(name)["rust_version"].as_str().unwrap_or(""))
        .collect();
    for name in LIBRARIES {
        let p = package(name);
        for field in [
            "description",
            "repository",
            "documentation",
            "readme",
            "license",
        ] {
            let value = p[field].as_str().unwrap_or("");
            assert!(!value.is_empty(), "{name}: no {field}");
        }
        assert!(
            p["repository"].as_str().unwrap().starts_with("https://"),
            "{name}: repository"
        );
        assert_eq!(
            p["documentation"].as_str().unwrap(),
            format!("https://docs.rs/{name}"),
            "{name}: documentation"
        );
        // The readme exists beside the manifest.
        let manifest = Path::new(p["manifest_path"].as_str().unwrap());
        let readme = manifest
            .parent()
            .unwrap()
            .join(p["readme"].as_str().unwrap());
        assert!(readme.is_file(), "{name}: {} is missing", readme.display());
        for list in ["keywords", "categories"] {
            let values = p[list].as_array().unwrap();
            assert!(
                (1..=5).contains(&values.len()),
                "{name}: {list} should hold 1 to 5 entries"
            );
        }
        for keyword in p["keywords"].as_array().unwrap() {
            let k = keyword.as_str().unwrap();
            assert!(
                k.len() <= 20
                    && k.starts_with(|c: char| c.is_ascii_alphabetic())
                    && k.chars()
                        .all(|c| c.is_ascii_alphanumeric() || "-_".contains(c)),
                "{name}: keyword {k:?} is not one crates.io accepts"
            );
        }
        assert!(
            !rust_versions[0].is_empty() && rust_versions.iter().all(|v| *v == rust_versions[0]),
            "{name}: rust-version {rust_versions:?}"
        );
        // Every dependency on a workspace crate has a version beside its path, except a
        // dev-dependency on a crate that is never published (`fqi-testing`): `cargo package`
        // drops such a dev-dependency from the published manifest.
        for dep in p["dependencies"].as_array().unwrap() {
            let unpublished = packages.iter().any(|q| {
                q["name"] == dep["name"] && q["publish"].as_array().is_some_and(|r| r.is_empty())
            });
            if dep["kind"] == "dev" && unpublished {
                continue;
            }
            if dep.get("path").is_some_and(|path| !path.is_null()) {
                assert_ne!(
                    dep["req"], "*",
                    "{name}: the dependency {} has a path but no version",
                    dep["name"]
                );
            }
        }
    }
    let xtask = package("xtask");
    assert_eq!(
        xtask["publish"],
        serde_json::json!([]),
        "xtask is not published"
    );
}
