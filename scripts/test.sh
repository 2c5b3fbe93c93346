#!/usr/bin/env bash
# Builds and runs the test suite. Usage: scripts/test.sh [release|asan]
#   release: every test (unit and end-to-end, label e2e).
#   asan:    AddressSanitizer + UBSan on the unit tests of the instrumented modules and the
#            CLI/fault tests (DKVINS_SANITIZE_MODULES, CMakeLists.txt); the end-to-end runs and the
#            tests of the numerics modules are not built there (cmake/DkvinsModule.cmake), the
#            release suite covers them.
# Prints the ten slowest tests at the end.
set -euo pipefail
cd "$(dirname "$0")/.."
flavor=${1:-release}
scripts/build.sh "$flavor"
dir=build
[ "$flavor" = asan ] && dir=build-asan
# intercept_tls_get_addr=0: LibTorch's thread-locals are dynamic TLS (the plugin is dlopen'ed), whose
# ranges GCC 12's LeakSanitizer misreads on Debian 12's glibc and crashes on at exit ("Tracer caught
# signal 11"); not intercepting __tls_get_addr leaves them out of the leak scan.
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:intercept_tls_get_addr=0 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
log="$dir/ctest_output.log"
set +e
ctest --test-dir "$dir" --output-on-failure -j "$(nproc)" --timeout 900 2>&1 | tee "$log"
rc=${PIPESTATUS[0]}
set -e
echo "test.sh ($flavor): the ten slowest tests"
# (a parameterized test's name is followed by "# GetParam() = ..." before the dots)
grep -aE 'Test +#[0-9]+: ' "$log" | sed -nE 's/.*Test +#[0-9]+: ([^ ]+) .* ([0-9.]+) sec.*/\2 \1/p' | sort -rn |
  awk 'NR <= 10 {printf "  %8.1f s  %s\n", $1, $2}'  # awk reads all input: no SIGPIPE under pipefail
exit "$rc"
