#!/usr/bin/env bash
# End to end on a very small world: generate -> info -> viz scene; a truncated copy is rejected.
set -eu
sgdrive=$1
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
source "$(dirname "$0")/mini_world.bash"
make_mini_world "$sgdrive" 5 "$tmp/mini.sqlite"
"$sgdrive" info --data "$tmp/mini.sqlite" | tee "$tmp/info.txt"
grep -q "^test" "$tmp/info.txt"
grep -q "cam_f0" "$tmp/info.txt"
token=$("$sgdrive" info --data "$tmp/mini.sqlite" --list test | head -n 1)
if [ -z "$token" ]; then token=$("$sgdrive" info --data "$tmp/mini.sqlite" --list train | head -n 1); fi
[ ${#token} -eq 16 ]
"$sgdrive" viz scene --data "$tmp/mini.sqlite" --token "$token" --out "$tmp/scene.png"
[ "$(head -c 8 "$tmp/scene.png" | od -An -tx1 | tr -d ' \n')" = "89504e470d0a1a0a" ]
if "$sgdrive" viz scene --data "$tmp/mini.sqlite" --token ffffffffffffffff --out "$tmp/x.png" 2>"$tmp/err"; then
  echo "unknown token accepted"; exit 1
fi
grep -q ffffffffffffffff "$tmp/err"
head -c $(( $(stat -c %s "$tmp/mini.sqlite") / 2 )) "$tmp/mini.sqlite" > "$tmp/truncated.sqlite"
if "$sgdrive" info --data "$tmp/truncated.sqlite" 2>"$tmp/err"; then echo "truncated file accepted"; exit 1; fi
grep -q truncated.sqlite "$tmp/err"
