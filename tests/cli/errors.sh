#!/usr/bin/env bash
# Bad input gives one clear error naming the file / field and a non-zero exit, never a crash.
set -u
sgdrive=$1
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
source "$(dirname "$0")/expect_error.bash"

expect_error "unknown world preset 'nope'" "$sgdrive" generate --preset nope --out "$tmp/x.sqlite"
echo '{"name": "t", "splits": {"test": {"towns": 1}}, "typo_key": 3}' > "$tmp/bad.json"
expect_error "unknown field 'typo_key'" "$sgdrive" generate --preset "$tmp/bad.json" --out "$tmp/x.sqlite"
echo '{"name": "t", "splits": {"test": {"towns": -4}}}' > "$tmp/range.json"
expect_error "'towns'" "$sgdrive" generate --preset "$tmp/range.json" --out "$tmp/x.sqlite"
echo '{"name": ' > "$tmp/syntax.json"
expect_error "$tmp/syntax.json" "$sgdrive" generate --preset "$tmp/syntax.json" --out "$tmp/x.sqlite"
[ -e "$tmp/x.sqlite" ] && { echo "FAIL: a failed generate left $tmp/x.sqlite"; status=1; }

head -c 5000 /dev/urandom > "$tmp/garbage.sqlite"
expect_error "$tmp/garbage.sqlite" "$sgdrive" info --data "$tmp/garbage.sqlite"
expect_error "$tmp/missing.sqlite" "$sgdrive" info --data "$tmp/missing.sqlite"

# CLI11 usage errors exit non-zero too.
"$sgdrive" generate >/dev/null 2>&1 && { echo "FAIL: generate without --out succeeded"; status=1; }
"$sgdrive" --help | grep -q generate || { echo "FAIL: --help does not list generate"; status=1; }
exit $status
