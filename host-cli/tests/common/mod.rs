//! What the integration tests share: whether an outside tool a test needs is here. The
//! tests crate includes this file too (`tests/src/lib.rs`), so both ask in one way.

/// Whether `cmd args…` runs and exits 0. When it does not, a test that needs it is skipped
/// with a line naming the tool, unless `SHEARBAND_REQUIRE_TOOLS` is set
/// (`scripts/test-all.sh` sets it, and installs every tool), where it fails instead.
pub fn have(tool: &str, cmd: impl AsRef<std::path::Path>, args: &[&str], test: &str) -> bool {
    let cmd = cmd.as_ref();
    let ok = std::process::Command::new(cmd)
        .args(args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !ok {
        assert!(
            std::env::var_os("SHEARBAND_REQUIRE_TOOLS").is_none(),
            "{test} needs {tool} (`{}`), which is missing; scripts/test-all.sh installs it",
            cmd.display()
        );
        eprintln!(
            "SKIPPED {test}: needs {tool} (`{}`); scripts/test-all.sh installs it",
            cmd.display()
        );
    }
    ok
}
