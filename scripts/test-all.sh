#!/usr/bin/env bash
# Installs what the tests need (idempotently) and runs them all. `.ci/run` calls this.
# On a fresh machine: rust targets (via rustup), Debian's qemu-system-arm; everything else
# comes from crates.io through cargo.
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TERM_COLOR=never
# every tool below is installed, so a test that finds one missing fails instead of skipping
export SHEARBAND_REQUIRE_TOOLS=1
t0=$SECONDS
step() { echo "=== [$((SECONDS - t0))s] $*"; }

step "toolchain: $(rustc --version)"
installed=$(rustup target list --installed)
for t in wasm32-unknown-unknown thumbv7em-none-eabihf; do
  grep -qx "$t" <<<"$installed" || rustup target add "$t"
done

need_apt=()
command -v qemu-system-arm >/dev/null 2>&1 || need_apt+=(qemu-system-arm)
[ -x /usr/bin/chromium ] || need_apt+=(chromium)
# MPI for the distributed runs' test (host `mpi` feature: Open MPI, and libclang for the
# bindings the mpi crate generates)
command -v mpirun >/dev/null 2>&1 || need_apt+=(openmpi-bin)
command -v mpicc >/dev/null 2>&1 || need_apt+=(libopenmpi-dev)
ls /usr/lib/llvm-*/lib/libclang.so >/dev/null 2>&1 || need_apt+=(libclang-dev clang)
if [ ${#need_apt[@]} -gt 0 ]; then
  step "apt: ${need_apt[*]}"
  if [ "$(id -u)" = 0 ]; then SUDO=""; else SUDO="sudo"; fi
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${need_apt[@]}" >/dev/null
fi
command -v cargo-nextest >/dev/null 2>&1 || { step "cargo-nextest"; cargo install --locked cargo-nextest; }

# wasm-bindgen-cli must match the wasm-bindgen crate in Cargo.lock (a mismatch is a hard
# error). Built from crates.io (~4 min once; `--locked` fails for this crate).
WB_VER=$(awk '/^name = "wasm-bindgen"$/ { getline; gsub(/version = |"/, ""); print; exit }' Cargo.lock)
if [ "$(wasm-bindgen --version 2>/dev/null | awk '{print $2}')" != "$WB_VER" ]; then
  step "wasm-bindgen-cli $WB_VER"
  cargo install --quiet wasm-bindgen-cli --version "$WB_VER"
fi

# Python's mcap reader (decodes the logs in host-cli/tests/cli.rs) and the Node tools
# (Foxglove's official schemas + ajv), pinned.
if ! .venv/bin/python -c "import mcap" >/dev/null 2>&1; then
  step "python venv with mcap"
  python3 -m venv .venv
  .venv/bin/pip install -q "mcap==1.6.0"
fi
if [ ! -d tools/node_modules/@foxglove/schemas ] || [ ! -d tools/node_modules/ajv ]; then
  step "node tools (npm ci)"
  (cd tools && npm ci --no-audit --no-fund --silent)
fi

step "format"
cargo fmt --all -- --check

step "no import cycles between modules (tools/imports.py)"
python3 tools/imports.py

step "clippy (host crates with the mpi feature, -D warnings)"
cargo clippy --workspace --all-targets --features shearband-cli/mpi --quiet -- -D warnings

step "core for wasm32 and thumbv7em (never --workspace: host crates need std)"
cargo build --quiet -p shearband-core --target wasm32-unknown-unknown --release
cargo build --quiet -p shearband-core --target thumbv7em-none-eabihf --release

step "bare-metal program links without an allocator"
cargo build --quiet --manifest-path baremetal/Cargo.toml --target thumbv7em-none-eabihf --release
elf=baremetal/target/thumbv7em-none-eabihf/release/shearband-baremetal
if nm "$elf" | grep -qiE '__rust_alloc|__rdl_alloc|__rg_alloc'; then
  echo "allocator symbols found in $elf"; exit 1
fi

step "determinism digests in the dev profile (opt-level 0) too"
cargo test --quiet --profile dev -p shearband-tests --test determinism -- pinned

# (No doc tests exist; nextest does not run them. Add `cargo test --doc --workspace` here if
# any are written.)

step "tests"
cargo nextest run --workspace --features shearband-cli/mpi --no-fail-fast
