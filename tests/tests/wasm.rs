//! The browser build: the same bits under node (wasm32) as natively, and the demo page in
//! headless Chromium giving the native outcome. `scripts/test-all.sh` installs wasm-bindgen-cli,
//! Debian's chromium and the node tools; this test builds the packages itself.

use shearband_tests::cases::{BLOCK3D, CLEAVE, TINY_PLANE_WAVE, ZRR33};
use std::path::PathBuf;
use std::process::Command;
use std::sync::OnceLock;

fn ws() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

/// Build web/pkg and target/wasm-pkg/node once per test binary; false (the test is skipped,
/// see [`shearband_tests::have`]) without node or a wasm-bindgen CLI.
fn build(test: &str) -> bool {
    if !shearband_tests::have("node", "node", &["--version"], test)
        || !shearband_tests::have("wasm-bindgen-cli", "wasm-bindgen", &["--version"], test)
    {
        return false;
    }
    static BUILT: OnceLock<()> = OnceLock::new();
    BUILT.get_or_init(|| {
        let st = Command::new("bash").arg(ws().join("scripts/build-web.sh")).env_remove("RUSTFLAGS").status().expect("bash");
        assert!(st.success(), "scripts/build-web.sh failed (is wasm-bindgen-cli installed? scripts/test-all.sh does it)");
    });
    true
}

/// The browser build has one static arena per process: native calls take turns.
fn arena_lock() -> std::sync::MutexGuard<'static, ()> {
    static L: std::sync::Mutex<()> = std::sync::Mutex::new(());
    L.lock().unwrap_or_else(|e| e.into_inner())
}

/// What the node package's expression `expr` (with the package as `m`) returns, as text.
fn node_eval(expr: &str) -> String {
    let pkg = ws().join("target/wasm-pkg/node/shearband_wasm.js");
    let js = format!(
        "const m = require({:?}); process.stdout.write({expr});",
        pkg.display().to_string()
    );
    let o = Command::new("node")
        .args(["-e", &js])
        .output()
        .expect("node");
    assert!(
        o.status.success(),
        "node: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
}

fn node_digest(preset: &str, v: f64, spacing: f64, steps: u32, sigma_cr: f64, dim: u8) -> String {
    node_eval(&format!(
        "m.digestAfterWith({preset:?}, {v}, {spacing}, {steps}, {sigma_cr}, {dim})"
    ))
}

#[test]
fn wasm_under_node_gives_the_native_bits() {
    if !build("wasm_under_node_gives_the_native_bits") {
        return;
    }
    // The canonical cases of tests/determinism.rs, with the same pinned digests: the
    // elastic plane wave, the viscoplastic notched plate past band initiation, the erosion
    // path, and the 3D block.
    type Case = (&'static str, f64, f64, u32, f64, u8, (u64, u64));
    let cases: [Case; 4] = [
        ("plane-wave", 10.0, 4.0, 20, 0.0, 2, TINY_PLANE_WAVE),
        ("zrr", 33.0, 2.0, 300, 0.0, 2, ZRR33),
        ("smoke", 60.0, 1.0, 35, 2.5e9, 2, CLEAVE),
        ("plane-wave", 10.0, 4.0, 10, 0.0, 3, BLOCK3D),
    ];
    for (preset, v, dx, steps, scr, dim, pinned) in cases {
        let want = format!("{} {:016x}", pinned.0, pinned.1);
        let native = {
            let _g = arena_lock();
            shearband_wasm::digestAfterWith(preset, v, dx, steps, scr, dim).unwrap()
        };
        assert_eq!(
            native, want,
            "{preset} ({dim}D): native through the wasm crate vs the pinned digest"
        );
        let node = node_digest(preset, v, dx, steps, scr, dim);
        assert_eq!(
            node, want,
            "{preset} ({dim}D): wasm32 under node vs the pinned digest"
        );
    }
}

/// Multi-rate stepping gives the native bits in wasm32 too: the graded zrr plate of
/// `tests/determinism.rs` (ratios 4, 2, 1) through its band onset and first cleavage, against
/// the same case run natively through the wasm crate (and unlike its single-rate bits).
#[test]
fn wasm_under_node_gives_the_native_multi_rate_bits() {
    if !build("wasm_under_node_gives_the_native_multi_rate_bits") {
        return;
    }
    let js_case = |multi: bool| {
        node_eval(&format!(
            "m.digestAfterStepping('zrr', 37, 2, 400, 4, {multi})"
        ))
    };
    let native = |multi: bool| {
        let _g = arena_lock();
        shearband_wasm::digestAfterStepping("zrr", 37.0, 2.0, 400, 4, multi).unwrap()
    };
    let (n_multi, n_single) = (native(true), native(false));
    assert_ne!(n_multi, n_single, "multi-rate changes the bits");
    assert_eq!(
        js_case(true),
        n_multi,
        "wasm32 under node vs native, multi-rate"
    );
}

/// The core's serial digest of `spec` after `steps` steps, written as the wasm crate writes
/// it (`count hex`).
fn core_digest(spec: shearband_core::SceneSpec, steps: u64) -> String {
    let (n, d) = shearband_tests::cases::digest_on(spec, steps, None::<&shearband_core::Serial>);
    format!("{n} {d:016x}")
}

/// The regularised band gives the native bits in wasm32 too: the graded zrr plate of
/// `tests/regularised.rs` (2 mm, band path 0.5 mm, ℓ = 2 mm) through its band onset, against
/// the same case run natively through the wasm crate and through the core (and unlike the
/// local model's bits).
#[test]
fn wasm_under_node_gives_the_native_regularised_bits() {
    if !build("wasm_under_node_gives_the_native_regularised_bits") {
        return;
    }
    let node = node_eval("m.digestAfterRegularised('zrr', 37, 2, 400, 4, 2)");
    let native = {
        let _g = arena_lock();
        shearband_wasm::digestAfterRegularised("zrr", 37.0, 2.0, 400, 4, 2.0).unwrap()
    };
    let local = {
        let _g = arena_lock();
        shearband_wasm::digestAfterRegularised("zrr", 37.0, 2.0, 400, 4, 0.0).unwrap()
    };
    assert_ne!(native, local, "ℓ = 2 mm changes the bits");
    let core = core_digest(shearband_tests::cases::regularised_zrr(), 400);
    assert_eq!(native, core, "the wasm crate natively vs the core");
    assert_eq!(
        node, native,
        "wasm32 under node vs native, regularised band"
    );
}

/// The implicit step (`Material::implicit_above = 1`: wherever a step would take sub-steps)
/// gives the native bits in wasm32 too: the graded zrr plate (2 mm, band path 0.5 mm,
/// 37 m/s) through its band onset, where the band's points take it (so its bits differ from
/// the sub-stepped run's), against the core.
#[test]
fn wasm_under_node_gives_the_native_bits_of_the_implicit_step() {
    if !build("wasm_under_node_gives_the_native_bits_of_the_implicit_step") {
        return;
    }
    let node = node_eval("m.digestAfterImplicit('zrr', 37, 2, 400, 4, 1)");
    let (native, substeps) = {
        let _g = arena_lock();
        (
            shearband_wasm::digestAfterImplicit("zrr", 37.0, 2.0, 400, 4, 1).unwrap(),
            shearband_wasm::digestAfterImplicit("zrr", 37.0, 2.0, 400, 4, 0).unwrap(),
        )
    };
    assert_ne!(native, substeps, "the implicit step did not run");
    let mut spec = shearband_tests::cases::regularised_zrr();
    spec.material.band_length = 0.0;
    spec.material.implicit_above = 1;
    let core = core_digest(spec, 400);
    assert_eq!(native, core, "the wasm crate natively vs the core");
    assert_eq!(node, native, "wasm32 under node vs native, implicit step");
}

/// Cleavage with a length gives the native bits in wasm32 too: the case of
/// `tests/regularised.rs` whose notch root cleaves within its 400 steps (both strengths
/// 1 GPa, 28 cells), against the same case natively through the core.
#[test]
fn wasm_under_node_gives_the_native_bits_of_cleavage_with_a_length() {
    if !build("wasm_under_node_gives_the_native_bits_of_cleavage_with_a_length") {
        return;
    }
    let node = node_eval("m.digestAfterCleavingRegularised('zrr', 37, 2, 400, 4, 2, 1, 1)");
    let core = core_digest(shearband_tests::cases::cleaving_zrr(1e9, 1e9), 400);
    let native = {
        let _g = arena_lock();
        shearband_wasm::digestAfterCleavingRegularised("zrr", 37.0, 2.0, 400, 4, 2.0, 1.0, 1.0)
            .unwrap()
    };
    assert_eq!(native, core, "the wasm crate natively vs the core");
    assert_eq!(
        node, native,
        "wasm32 under node vs native, cleavage with a length"
    );
}

/// One case of the page's pair: a notched preset at the page's resolution (`spacing` mm, band
/// path refined `refine` times), a velocity and a loading.
#[derive(Clone, Copy)]
struct PairCase {
    velocity: f64,
    loading: &'static str,
}

/// The page's resolution and end time for the pair it opens with: 2 mm, the band path at
/// 0.5 mm, to 120 µs (web/index.html's first `spacing` and `end` options).
const PAIR_SPACING: (&str, f64, u32, f64) = ("2r4", 2.0, 4, 120.0);

/// Run a case the way a worker of the page does (web/worker.js): batches of 10 steps, the
/// band tracked after each, until the end time or a decided outcome. Returns the outcome, the
/// digest and the steps taken.
fn native_pair_case(c: PairCase) -> (String, String, f64) {
    let _g = arena_lock();
    let (_, dx, refine, end) = PAIR_SPACING;
    let mut s = shearband_wasm::Simulation::withOptions(
        "zrr", c.velocity, dx, refine, c.loading, end, false,
    )
    .unwrap();
    s.step(0).unwrap();
    while !s.finished() && !s.decided() {
        s.step(10).unwrap();
    }
    (s.outcome(), s.digest(), s.steps())
}

/// The page runs two cases side by side, each in its own Web Worker, and each ends with the
/// native run's outcome, step count and digest (the workers' batches do not depend on timing).
/// The pair is the map's two most different decided-or-not cases at this size: 45 m/s
/// penetrates, 25 m/s leaves its band arrested (docs/validation.md, "The failure-mode map").
#[test]
fn browser_demo_matches_native() {
    let test = "browser_demo_matches_native";
    if !build(test)
        || !shearband_tests::have(
            "Debian's chromium",
            "/usr/bin/chromium",
            &["--version"],
            test,
        )
        || !shearband_tests::have(
            "the node tools (npm ci in tools/)",
            "node",
            &[
                "-e",
                &format!(
                    "require({:?})",
                    ws().join("tools/node_modules/playwright-core")
                        .display()
                        .to_string()
                ),
            ],
            test,
        )
    {
        return;
    }
    let out = ws().join("target/test-output/browser");
    std::fs::create_dir_all(&out).unwrap();
    let digest = {
        let _g = arena_lock();
        shearband_wasm::digestAfter("zrr", 33.0, 2.0, 100).unwrap()
    };
    let pair = [
        PairCase {
            velocity: 45.0,
            loading: "clamp",
        },
        PairCase {
            velocity: 25.0,
            loading: "clamp",
        },
    ];
    let native: Vec<(String, String, f64)> = pair.iter().map(|&c| native_pair_case(c)).collect();
    // the pair is worth showing only if the two differ and one is decided
    assert!(
        native[0].0 != native[1].0 && native.iter().any(|n| n.0 != "undecided"),
        "the page's pair no longer differs natively: {native:?}"
    );
    let case = |c: &PairCase, n: &(String, String, f64)| {
        format!(
            "{{\"velocity\": {}, \"loading\": \"{}\", \"outcome\": \"{}\", \"digest\": \"{}\", \"steps\": {}}}",
            c.velocity, c.loading, n.0, n.1, n.2
        )
    };
    let native = format!(
        "{{\"digest\": {{\"args\": [\"zrr\", 33, 2, 100], \"value\": \"{digest}\"}}, \"pair\": {{\"spacing\": \"{}\", \"end_us\": {}, \"cases\": [{}, {}]}}}}",
        PAIR_SPACING.0,
        PAIR_SPACING.3,
        case(&pair[0], &native[0]),
        case(&pair[1], &native[1])
    );
    let np = out.join("native.json");
    std::fs::write(&np, native).unwrap();
    let o = Command::new("node")
        .arg(ws().join("tools/browser-test.mjs"))
        .arg(ws().join("web"))
        .arg(&out)
        .arg(&np)
        .output()
        .expect("node");
    let text = String::from_utf8_lossy(&o.stdout);
    eprintln!("{text}{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        o.status.success() && text.contains(" 0 failed"),
        "browser test failed:\n{text}"
    );
}

/// The options of a `<select id="…">` of the page, in order.
fn page_options(html: &str, id: &str) -> Vec<String> {
    let start = html
        .find(&format!("<select id=\"{id}\">"))
        .unwrap_or_else(|| panic!("web/index.html has no select `{id}`"));
    let body = &html[start..start + html[start..].find("</select>").unwrap()];
    body.split("<option value=\"")
        .skip(1)
        .map(|s| s[..s.find('"').unwrap()].to_string())
        .collect()
}

/// Every preset and spacing the page offers fits the browser build's static arenas (the
/// page would otherwise show "case too large" for it).
#[test]
fn every_case_the_page_offers_fits_the_browser_arenas() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let html = std::fs::read_to_string(root.join("web/index.html")).unwrap();
    let presets = page_options(&html, "preset");
    let spacings = page_options(&html, "spacing");
    assert!(
        presets.len() >= 3 && spacings.len() >= 3,
        "{presets:?} {spacings:?}"
    );
    let loadings = page_options(&html, "loadingA");
    assert_eq!(loadings, page_options(&html, "loadingB"));
    use shearband_core::presets::Loading;
    let loading = |l: &str| match l {
        "clamp" => Loading::Clamp,
        "release" => Loading::Release,
        "projectile" => Loading::Projectile,
        other => panic!("the page offers an unknown loading `{other}`"),
    };
    for p in &presets {
        for (s, l) in spacings
            .iter()
            .flat_map(|s| loadings.iter().map(move |l| (s, l)))
        {
            // "2r4": 2 mm, the band path refined 4 times
            let (dx, refine) = s.split_once('r').expect("a resolution `<mm>r<refine>`");
            let (dx, refine): (f64, u32) = (dx.parse().unwrap(), refine.parse().unwrap());
            let spec = shearband_core::presets::preset(
                p,
                shearband_core::presets::PresetOptions {
                    velocity: Some(45.0),
                    spacing: Some(dx * 1e-3),
                    refine: (refine > 1).then_some(refine),
                    loading: Some(loading(l)),
                    ..Default::default()
                },
            )
            .unwrap_or_else(|| panic!("the page's preset `{p}` is not a preset"));
            // (a case the scene check rejects gets the check's message on the page)
            let Ok(scene) = shearband_core::Scene::new_checked(spec) else {
                eprintln!("{p} at {s} ({l}): rejected by the scene check");
                continue;
            };
            let plan = shearband_core::Plan::new(&scene);
            eprintln!(
                "{p} at {s} ({l}): {} + {} words",
                plan.f64_words(),
                plan.u32_words()
            );
            assert!(
                plan.f64_words() <= shearband_wasm::F64_WORDS
                    && plan.u32_words() <= shearband_wasm::U32_WORDS,
                "{p} at {s} ({l}) needs {} + {} words, the arenas hold {} + {}",
                plan.f64_words(),
                plan.u32_words(),
                shearband_wasm::F64_WORDS,
                shearband_wasm::U32_WORDS
            );
        }
    }
}
