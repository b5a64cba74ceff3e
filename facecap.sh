#!/usr/bin/env bash
# facecap's one entry point for a fresh Debian 12 machine (see README.md):
#   ./facecap.sh run     install what is missing, build the two programs (Release), run the
#                        built-in default: the GUI in demo mode where there is a display,
#                        `facecap-cli demo` otherwise
#   ./facecap.sh test    install what is missing, build Release and ASan+UBSan, run every test
#                        (GUI tests under a private Xvfb), then the threading tests under TSan
#   ./facecap.sh fuzz [SECONDS [TARGET...]]  build the libFuzzer parser targets (clang, build/fuzz) and run
#                        each for SECONDS (default 600), one at a time, niced (docs/robustness.md)
#   ./facecap.sh build   install and build Release only
#   ./facecap.sh format  rewrite the C++ sources as .clang-format lays them out (test checks it)
#   ./facecap.sh tidy    build Release, run .clang-tidy's checks on the core libraries (test runs it)
#   ./facecap.sh deps    install the Debian packages only
#   ./facecap.sh bench   build Release, run every benchmark, write docs/performance.md
#   ./facecap.sh soak [MINUTES]  the synthetic performer live at 60 frames/s through the pipeline for
#                        MINUTES (default 30); its figures go to docs/performance.md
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
  liblo-dev python3 clang-format clang-tidy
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

# Configures `dir` with the cmake arguments and builds it: everything, or only the targets named
# in $build_targets (with the libraries they link).
build_targets=""
configure_and_build() {  # dir, extra cmake args...
  local dir=$1
  shift
  cmake -S "$root" -B "$dir" "$@" >"$dir.configure.log" 2>&1 || {
    cat "$dir.configure.log"
    exit 1
  }
  if [ -n "$build_targets" ]; then
    # shellcheck disable=SC2086  # a list of target names
    cmake --build "$dir" -j "$jobs" --target $build_targets
  else
    cmake --build "$dir" -j "$jobs"
  fi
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

# The test run's peak disk use under $build_dir: the Release, ASan and TSan trees, plus the
# sessions of the two tests running at a time (a passing test's folder is removed as it ends;
# tests/test_tmp_cleanup.h), plus what ccache adds. Checked first, so that a full disk is said
# in one line before the build rather than as a failing test an hour later.
tests_need_gib=4
check_disk() {
  mkdir -p "$build_dir"
  local free_kib have_kib
  free_kib=$(df -Pk "$build_dir" | awk 'NR == 2 { print $4 }')
  have_kib=$(du -sk "$build_dir" | cut -f1)  # trees built before are reused, not added
  echo "facecap: $((free_kib / 1048576)) GiB free for $build_dir, which holds" \
    "$((have_kib / 1048576)) GiB (the tests need about $1 GiB in all)"
  if ((free_kib + have_kib < $1 * 1048576)); then
    echo "facecap: not enough disk space for the tests under $build_dir: free some, or set" \
      "FACECAP_BUILD_DIR to a folder on a larger disk" >&2
    exit 1
  fi
}

# The repository's own C++ sources, which .clang-format lays out.
cxx_sources() {
  if git -C "$root" rev-parse --is-inside-work-tree >/dev/null 2>&1; then
    git -C "$root" ls-files -- '*.cpp' '*.h'
  else
    (cd "$root" && find app src tests bench fuzz tools \( -name '*.cpp' -o -name '*.h' \) -print)
  fi
}

check_format() {
  local differ
  differ=$(cd "$root" && cxx_sources | xargs clang-format --dry-run -Werror 2>&1 |
    sed -n 's/^\([^:]*\):[0-9]*:[0-9]*: error: code should be clang-formatted.*/\1/p' | sort -u)
  if [ -n "$differ" ]; then
    echo "facecap: these files differ from .clang-format:" $differ >&2
    echo "facecap: ./facecap.sh format rewrites them" >&2
    exit 1
  fi
  echo "facecap: every C++ source as .clang-format lays it out"
}

# The core libraries (src/ but the Qt renderer) through .clang-tidy's checks, with the Release
# build's compile commands; any finding fails. About ten minutes of one core.
run_tidy() {
  echo "facecap: clang-tidy on the core libraries (src/ but render/)"
  local log="$build_dir/release/clang-tidy.log"
  if ! run-clang-tidy -quiet -p "$build_dir/release" -j "$jobs" -extra-arg=-Wno-unknown-warning-option \
    "^$root/src/(?!render/).*\.cpp\$" >"$log" 2>&1; then
    sed 's/\x1b\[[0-9;]*m//g' "$log" | grep -v ' warnings\( and [0-9]* errors\)\? generated\.$' |
      grep -A3 -E '^/.*: (error|warning): ' >&2 || true
    echo "facecap: clang-tidy found the above in the core (whole log: $log)" >&2
    exit 1
  fi
  echo "facecap: clang-tidy found nothing in the core"
}

format_sources() {
  (cd "$root" && cxx_sources | xargs clang-format -i)
}

run_tests() {
  check_disk "$tests_need_gib"
  check_format
  build_release
  run_tidy
  echo "facecap: Release tests"
  (cd "$build_dir/release" && with_xvfb ctest --output-on-failure -j "$jobs")
  echo "facecap: ASan+UBSan build and tests (core and CLI)"
  # Debug keeps the assertions; -O1 is what ASan's authors advise (-O0 makes the slowest tests
  # an order of magnitude slower) and -g1 keeps the line tables its reports need at a third of
  # full -g's disk.
  configure_and_build "$build_dir/asan" -DCMAKE_BUILD_TYPE=Debug "-DCMAKE_CXX_FLAGS_DEBUG=-O1 -g1" \
    -DFACECAP_GUI=OFF -DFACECAP_BENCH=OFF -DFACECAP_SANITIZE=address,undefined
  (cd "$build_dir/asan" &&
    ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
      ctest --output-on-failure -j "$jobs")
  run_tsan_tests
}

# The tests that run threads (the capture worker and its queue, the session writer it feeds,
# the recorder killed mid-write) under ThreadSanitizer. Only their executables are built, so this
# stage adds a few minutes (ctest names the unbuilt ones *_NOT_BUILT; the filter skips them).
tsan_targets=(capture_worker_test session_recovery_test remote_control_test)
tsan_filter='^(BoundedQueue|CaptureWorker|Kinds/CaptureWorkerErrors|SessionRecovery|RemoteControl)\.'
run_tsan_tests() {
  echo "facecap: ThreadSanitizer build and the threading tests (${tsan_targets[*]})"
  mkdir -p "$build_dir"
  cmake -S "$root" -B "$build_dir/tsan" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DFACECAP_GUI=OFF \
    -DFACECAP_BENCH=OFF -DFACECAP_SANITIZE=thread >"$build_dir/tsan.configure.log" 2>&1 || {
    cat "$build_dir/tsan.configure.log"
    exit 1
  }
  cmake --build "$build_dir/tsan" -j "$jobs" --target "${tsan_targets[@]}"
  (cd "$build_dir/tsan" &&
    TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1 \
      ctest --output-on-failure -j "$jobs" -R "$tsan_filter")
}

# Builds every libFuzzer target of fuzz/targets.cmake with clang in build/fuzz and runs each for
# $1 seconds (default 600) from its seed corpus, one fuzzer at a time at the lowest priority
# (the machine is shared). -fork=1 with -ignore_crashes keeps one fuzzing process that saves
# each crash to fuzz/crashes/<target>/ and goes on for the whole time. Each log is kept in
# build/fuzz/logs/<target>.log and its last status line (executions, coverage, features, corpus,
# crashes) summarised in build/fuzz/summary.txt, the figures docs/robustness.md quotes.
run_fuzz() {
  local seconds=${1:-600}
  shift || true
  local only=("$@")  # optional: just these targets
  local dir=$build_dir/fuzz
  mkdir -p "$dir"
  cmake -S "$root" -B "$dir" -DCMAKE_CXX_COMPILER=clang++ -DFACECAP_FUZZ=ON \
    -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -gline-tables-only" \
    -DFACECAP_GUI=OFF -DFACECAP_TESTS=OFF -DFACECAP_BENCH=OFF >"$dir.configure.log" 2>&1 || {
    cat "$dir.configure.log"
    exit 1
  }
  nice -n 19 cmake --build "$dir" -j "$jobs" --target fuzz_all
  mkdir -p "$dir/logs" "$dir/work"
  : >"$dir/summary.txt"
  local status=0 target before after
  while read -r target; do
    [ -n "$target" ] || continue
    if ((${#only[@]} > 0)) && [[ ! " ${only[*]} " =~ " $target " ]]; then continue; fi
    mkdir -p "$root/fuzz/crashes/$target" "$dir/work/$target"
    echo "facecap: fuzzing $target for ${seconds}s"
    before=$(find "$root/fuzz/crashes/$target" -type f | wc -l)
    # The corpus grows in build/fuzz/work (the committed seeds stay small); -rss_limit_mb keeps
    # a runaway allocation a reported crash rather than a stalled machine.
    ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
      nice -n 19 "$dir/fuzz/fuzz_$target" -max_total_time="$seconds" -rss_limit_mb=2048 \
      -timeout=25 -fork=1 -ignore_crashes=1 -ignore_ooms=1 -ignore_timeouts=1 \
      -artifact_prefix="$root/fuzz/crashes/$target/" \
      "$dir/work/$target" "$root/fuzz/corpus/$target" </dev/null >"$dir/logs/$target.log" 2>&1 || status=1
    after=$(find "$root/fuzz/crashes/$target" -type f | wc -l)
    if ((after > before)); then
      status=1
      echo "facecap: $target found $((after - before)) crash(es): fuzz/crashes/$target/, $dir/logs/$target.log"
    fi
    printf '%s: %s\n' "$target" "$(grep -E '^#[0-9]+' "$dir/logs/$target.log" | tail -1)" >>"$dir/summary.txt"
  done <"$dir/fuzz_targets.txt"
  cat "$dir/summary.txt"
  return $status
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
  perf_report
}

perf_report() {  # docs/performance.md from the latest benchmark and soak results
  python3 "$root/tools/perf_report.py" "$build_dir/bench-results" "$root/docs/performance.md" \
    "$build_dir/soak-results/soak.json"
}

run_soak() {  # $1 minutes of the live synthetic performer through the pipeline (not in CI)
  build_release
  mkdir -p "$build_dir/soak-results"
  "$build_dir/release/app/facecap-cli" soak --minutes "$1" --fps 60 --out "$build_dir/soak-results/soak.json"
  if [ -d "$build_dir/bench-results" ]; then
    perf_report
  else
    echo "facecap: no benchmark results yet: ./facecap.sh bench writes docs/performance.md with the soak"
  fi
}

run_default() {
  # The two programs and their libraries only: the tests and benchmarks take most of a full build.
  build_targets="facecap facecap-cli"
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
  format) install_deps && format_sources ;;
  tidy) install_deps && build_release && run_tidy ;;
  bench) install_deps && run_bench ;;
  soak) install_deps && run_soak "${2:-30}" ;;
  fuzz) packages+=(clang libclang-rt-14-dev) && install_deps && run_fuzz "${2:-600}" "${@:3}" ;;
  *)
    sed -n '2,17p' "$0"
    exit 2
    ;;
esac
