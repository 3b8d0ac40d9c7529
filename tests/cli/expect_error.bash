# Sourced by the CLI tests (not a test itself: CTest runs tests/cli/*.sh only).
# fail MESSAGE: reports a failure and marks the test failed ($status, which the test exits with).
# expect_error "<text the message must contain>" command...: the command must exit 1 and print it.
status=0
fail() { echo "FAIL: $*"; status=1; }
expect_error() {
  local want=$1; shift
  local out rc
  out=$("$@" 2>&1); rc=$?
  if [ "$rc" -ne 1 ] || ! grep -qF -- "$want" <<<"$out"; then fail "'$*' -> rc=$rc, output: $out (wanted rc 1 and '$want')"; fi
}
