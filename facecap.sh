#!/usr/bin/env bash
# facecap's one entry point for a fresh Debian 12 machine (see README.md):
#   ./facecap.sh run     install what is missing, build (Release), run the built-in default:
#                        the GUI in demo mode where there is a display, `facecap-cli demo` otherwise
#   ./facecap.sh test    install what is missing, build Release and ASan+UBSan, run every test
#                        (GUI tests under a private Xvfb)
#   ./facecap.sh build   install and build Release only
#   ./facecap.sh deps    install the Debian packages only
#   ./facecap.sh bench   build Release, run every benchmark, write docs/performance.md
# Environment: FACECAP_JOBS (default 2), FACECAP_BUILD_DIR (default ./build).
set -euo pipefail
cd "$(dirname "$0")"
root=$(pwd)
jobs=${FACECAP_JOBS:-2}
build_dir=${FACECAP_BUILD_DIR:-$root/build}

packages=(
  g++ cmake make ccache pkg-config
  libeigen3-dev libopenmesh-dev nlohmann-json3-dev libcli11-dev libglm-dev
  googletest libgtest-dev libgmock-dev libbenchmark-dev
  libopencv-dev libdc1394-dev
  qt6-base-dev libqt6opengl6-dev qt6-charts-dev libgl-dev libegl-dev
  libgl1-mesa-dri libglx-mesa0 mesa-utils xvfb xauth x11-utils imagemagick
  liblo-dev python3
)
# The glTF validator test runs the npm package gltf-validator under Node.js; Debian's nodejs and
# npm only where no node is installed already (a node from elsewhere would conflict).
command -v node >/dev/null 2>&1 || packages+=(nodejs)
command -v npm >/dev/null 2>&1 || packages+=(npm)

install_deps() {
  local missing=()
  for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if ((${#missing[@]} == 0)); then
    echo "facecap: all ${#packages[@]} Debian packages present"
    return
  fi
  echo "facecap: installing ${missing[*]}"
  local sudo=""
  [ "$(id -u)" -eq 0 ] || sudo=sudo
  $sudo apt-get update -q
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
}

configure_and_build() {  # dir, extra cmake args...
  local dir=$1
  shift
  cmake -S "$root" -B "$dir" "$@" >"$dir.configure.log" 2>&1 || {
    cat "$dir.configure.log"
    exit 1
  }
  cmake --build "$dir" -j "$jobs"
}

build_release() {
  mkdir -p "$build_dir"
  configure_and_build "$build_dir/release" -DCMAKE_BUILD_TYPE=Release
}

with_xvfb() {  # runs "$@" with DISPLAY on a private Xvfb
  local display=:$((90 + RANDOM % 100))
  Xvfb "$display" -screen 0 1600x1000x24 -nolisten tcp >/dev/null 2>&1 &
  local xvfb_pid=$!
  for _ in $(seq 50); do
    DISPLAY=$display xdpyinfo >/dev/null 2>&1 && break
    sleep 0.1
  done
  local status=0
  DISPLAY=$display LIBGL_ALWAYS_SOFTWARE=1 "$@" || status=$?
  kill "$xvfb_pid" 2>/dev/null || true
  wait "$xvfb_pid" 2>/dev/null || true
  return $status
}

run_tests() {
  build_release
  echo "facecap: Release tests"
  (cd "$build_dir/release" && with_xvfb ctest --output-on-failure -j "$jobs")
  echo "facecap: ASan+UBSan build and tests (core and CLI)"
  configure_and_build "$build_dir/asan" -DCMAKE_BUILD_TYPE=Debug -DFACECAP_GUI=OFF \
    -DFACECAP_BENCH=OFF -DFACECAP_SANITIZE=address,undefined
  (cd "$build_dir/asan" &&
    ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
      ctest --output-on-failure -j "$jobs")
}

run_bench() {  # every benchmark in bench/, Release, then docs/performance.md
  build_release
  local out="$build_dir/bench-results"
  rm -rf "$out"
  mkdir -p "$out"
  for b in "$build_dir"/release/bench/*_bench; do
    echo "facecap: $(basename "$b")"
    "$b" --benchmark_repetitions=5 --benchmark_report_aggregates_only=true \
      --benchmark_out="$out/$(basename "$b").json" --benchmark_out_format=json
  done
  python3 "$root/tools/perf_report.py" "$out" "$root/docs/performance.md"
}

run_default() {
  build_release
  if [ -n "${DISPLAY:-}" ] && xdpyinfo >/dev/null 2>&1; then
    exec "$build_dir/release/app/gui/facecap" --demo
  fi
  echo "facecap: no display; running facecap-cli demo"
  "$build_dir/release/app/facecap-cli" demo --out "$root/facecap-demo"
}

case "${1:-}" in
  run) install_deps && run_default ;;
  test) install_deps && run_tests ;;
  build) install_deps && build_release ;;
  deps) install_deps ;;
  bench) install_deps && run_bench ;;
  *)
    sed -n '2,10p' "$0"
    exit 2
    ;;
esac
