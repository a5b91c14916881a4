#!/usr/bin/env bash
# Builds and tests the FMUs for more platforms than this machine's (docs/platforms.md says how and why). Each
# step installs what it needs first, skipping what is there, as tools/setup.sh (sourced here) does.
#
#   bash tools/cross.sh [--out DIR]       the FMUs with binaries/linux64 (glibc 2.17) and binaries/win64 in
#                                         target/fmu (or DIR): `fmu-tools package --platforms linux64,win64`
#   bash tools/cross.sh build PLATFORM -p CRATE...
#                                         release build of the cdylib crates for linux64, win64 or aarch64; the
#                                         last line printed is the folder of the libraries (the packager runs it)
#   bash tools/cross.sh test [FMU_DIR]    the cross-platform tests over those FMUs (tools/test.sh runs them):
#                                         binary checks, the Windows builds under Wine, aarch64 under qemu
#   bash tools/cross.sh wine PROGRAM ARGS...   a Windows program under Wine, as the tests run them
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh" >&2
cd "$REPO_ROOT"

# Pinned like the Python requirements: a newer zig or cargo-zigbuild is taken on purpose, not by accident.
ZIGLANG_VERSION=0.17.1
CARGO_ZIGBUILD_VERSION=0.24.1
target_dir="${CARGO_TARGET_DIR:-$REPO_ROOT/target}"
cross_dir="$target_dir/cross"

log() { echo "cross: $*" >&2; }

# Debian packages, installed only when one of them is missing.
need_debian() {
  local missing=()
  for package in "$@"; do
    dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q 'install ok installed' || missing+=("$package")
  done
  if [ ${#missing[@]} -gt 0 ]; then
    log "installing ${missing[*]}"
    as_root apt-get update -qq
    DEBIAN_FRONTEND=noninteractive as_root apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  fi
}

# linux64: cargo-zigbuild links against glibc 2.17's symbol versions with zig, using the normal Rust toolchain;
# both come as prebuilt wheels from PyPI into .venv (seconds, where `cargo install cargo-zigbuild` takes minutes).
need_zig() {
  python3 -c 'import ziglang' 2>/dev/null ||
    { log "installing ziglang $ZIGLANG_VERSION into .venv"; python3 -m pip install -q --no-cache-dir --disable-pip-version-check "ziglang==$ZIGLANG_VERSION" >&2; }
  [ -x "$REPO_ROOT/.venv/bin/cargo-zigbuild" ] ||
    { log "installing cargo-zigbuild $CARGO_ZIGBUILD_VERSION into .venv"; python3 -m pip install -q --no-cache-dir --disable-pip-version-check "cargo-zigbuild==$CARGO_ZIGBUILD_VERSION" >&2; }
}

# win64 and aarch64: Debian's Rust 1.96 with its standard library's sources (rustup cannot fetch other targets
# here), which build-std compiles for the target; a CARGO_HOME and a target folder of their own, so that they
# share nothing with the normal toolchain's builds.
debian_rust() {
  need_debian rustc-web cargo-web rust-web-src "$@"
  export CARGO_HOME="$cross_dir/cargo-home"
  export RUSTC=/usr/bin/rustc RUSTDOC=/usr/bin/rustdoc RUSTC_BOOTSTRAP=1
  unset RUSTUP_TOOLCHAIN RUSTFLAGS CARGO_BUILD_TARGET
  # bindgen (fmi-sys, in the master and the tests) parses the FMI headers for the target with libclang, which
  # needs its own headers (mm_malloc.h) pointed at for a foreign target.
  local resource_dir
  resource_dir="$(ls -d /usr/lib/llvm-*/lib/clang/* | sort -V | tail -n 1)"
  export BINDGEN_EXTRA_CLANG_ARGS_x86_64_pc_windows_gnu="-resource-dir=$resource_dir"
  export BINDGEN_EXTRA_CLANG_ARGS_aarch64_unknown_linux_gnu="-resource-dir=$resource_dir -isystem /usr/aarch64-linux-gnu/include"
  export CARGO_TARGET_X86_64_PC_WINDOWS_GNU_LINKER=x86_64-w64-mingw32-gcc
  export CARGO_TARGET_X86_64_PC_WINDOWS_GNU_RUNNER="bash $REPO_ROOT/tools/cross.sh wine"
  export CARGO_TARGET_AARCH64_UNKNOWN_LINUX_GNU_LINKER=aarch64-linux-gnu-gcc
  export CARGO_TARGET_AARCH64_UNKNOWN_LINUX_GNU_RUNNER="qemu-aarch64 -L /usr/aarch64-linux-gnu"
  export CC_aarch64_unknown_linux_gnu=aarch64-linux-gnu-gcc
}

# cargo SUBCOMMAND for a Debian-toolchain platform: `debian_cargo win64 build -p fmu-driver`.
debian_cargo() {
  local platform="$1" subcommand="$2"
  shift 2
  /usr/bin/cargo "$subcommand" --locked --release -Zbuild-std=std,panic_unwind \
    --target "$(triple "$platform")" --target-dir "$cross_dir/$platform" "$@"
}

triple() {
  case "$1" in
    win64) echo x86_64-pc-windows-gnu ;;
    aarch64) echo aarch64-unknown-linux-gnu ;;
    *) echo "cross: unknown platform $1" >&2; return 1 ;;
  esac
}

# Builds for one platform; prints the folder of the release artifacts.
build() {
  local platform="$1"
  shift
  case "$platform" in
    linux64)
      need_zig
      cargo zigbuild --locked --release --target x86_64-unknown-linux-gnu.2.17 "$@" >&2
      echo "$target_dir/x86_64-unknown-linux-gnu/release"
      ;;
    win64)
      debian_rust gcc-mingw-w64-x86-64
      debian_cargo win64 build "$@" >&2
      echo "$cross_dir/win64/x86_64-pc-windows-gnu/release"
      ;;
    aarch64)
      debian_rust gcc-aarch64-linux-gnu libc6-dev-arm64-cross
      debian_cargo aarch64 build "$@" >&2
      echo "$cross_dir/aarch64/aarch64-unknown-linux-gnu/release"
      ;;
    *)
      log "unknown platform $platform (linux64, win64, aarch64)"
      return 1
      ;;
  esac
}

# Wine 8 (Debian 12's) with a throw-away prefix, quiet, and the test-only ProcessPrng stand-in on its DLL path.
wine() {
  need_debian wine64 gcc-mingw-w64-x86-64
  local helpers="$cross_dir/wine-helpers"
  if [ ! -f "$helpers/bcryptprimitives.dll" ] || [ "$REPO_ROOT/tools/cross/process_prng.c" -nt "$helpers/bcryptprimitives.dll" ]; then
    mkdir -p "$helpers"
    x86_64-w64-mingw32-gcc -shared -O2 -o "$helpers/bcryptprimitives.dll" "$REPO_ROOT/tools/cross/process_prng.c" -ladvapi32
  fi
  local own_prefix=""
  if [ -z "${WINEPREFIX:-}" ]; then
    own_prefix="$(mktemp -d)"
    export WINEPREFIX="$own_prefix"
  fi
  local status=0
  # Wine's drive Z: is the Unix root.
  WINEDEBUG=-all WINEPATH="Z:${helpers//\//\\}" \
    /usr/lib/wine/wine64 "$@" || status=$?
  if [ -n "$own_prefix" ]; then
    /usr/lib/wine/wineserver -k 2>/dev/null || true
    rm -rf "$own_prefix"
  fi
  return "$status"
}

# The cross-platform tests over the multi-platform FMUs in $1.
cross_test() {
  local fmu_dir
  fmu_dir="$(cd "${1:-$target_dir/fmu}" && pwd)"
  # One throw-away Wine prefix for the whole run (a new one costs seconds to boot).
  WINEPREFIX="$(mktemp -d)"
  export WINEPREFIX
  trap '/usr/lib/wine/wineserver -k 2>/dev/null || true; rm -rf "$WINEPREFIX"' EXIT

  echo "== Windows builds under Wine: fmi-slave's tests (a panic in a DLL is fmi2Fatal), the misuse harness and FMU state on the win64 DLLs"
  (
    debian_rust gcc-mingw-w64-x86-64 wine64
    debian_cargo win64 test --no-fail-fast -p fmi-slave
    FMU_DIR="$fmu_dir" debian_cargo win64 test --no-fail-fast -p integration-tests --test misuse --test fmu_state
    # In one invocation, with the example's dev-dependencies, so the dependencies built for the tests are reused.
    debian_cargo win64 build -p fmu-tools --bin fmu-tools -p integration-tests --example fmu_state_probe
  )

  echo "== aarch64 under qemu: the misuse harness on aarch64 libraries (binaries/linux64 of a test-only FMU set)"
  local aarch64_fmus="$cross_dir/fmu-aarch64"
  cargo run --locked --release -p fmu-tools -- package --platforms aarch64 --out "$aarch64_fmus" >/dev/null
  (
    debian_rust gcc-aarch64-linux-gnu libc6-dev-arm64-cross qemu-user
    debian_cargo aarch64 test -p fmi-slave
    FMU_DIR="$aarch64_fmus" debian_cargo aarch64 test -p integration-tests --test misuse
  )

  echo "== binary checks, the Wine closed loop and FMU state from Linux to Windows and back"
  FMU_DIR="$fmu_dir" \
    WIN64_PROGRAMS="$cross_dir/win64/x86_64-pc-windows-gnu/release" \
    AARCH64_FMU_DIR="$aarch64_fmus" \
    CROSS_WINE="$REPO_ROOT/tools/cross.sh" \
    cargo test --locked --release -p integration-tests --features cross-platform --test cross_platform
}

command="${1:-package}"
case "$command" in
  build)
    shift
    build "$@"
    ;;
  wine)
    shift
    wine "$@"
    ;;
  test)
    shift
    cross_test "$@"
    ;;
  package | --out)
    [ "$command" = package ] && shift
    out="$target_dir/fmu"
    if [ "${1:-}" = --out ]; then out="$2"; fi
    cargo run --locked --release -p fmu-tools -- package --platforms linux64,win64 --out "$out"
    ;;
  *)
    echo "usage: bash tools/cross.sh [--out DIR] | build PLATFORM -p CRATE... | test [FMU_DIR] | wine PROGRAM ARGS..." >&2
    exit 2
    ;;
esac
