#!/usr/bin/env bash
# sgdrive tokenize: encode / decode with the tiny preset, a tokenizer.json it trains itself, and
# clear errors for bad files and bad ids.
set -u
sgdrive=$1
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
status=0
check() {  # check "<description>" "<got>" "<want>"
  if [ "$2" != "$3" ]; then echo "FAIL: $1: got '$2', want '$3'"; status=1; fi
}
expect_error() {  # expect_error "<text the message must contain>" command...
  local want=$1; shift
  local out rc
  out=$("$@" 2>&1); rc=$?
  if [ "$rc" -ne 1 ] || ! grep -qF -- "$want" <<<"$out"; then
    echo "FAIL: '$*' -> rc=$rc, output: $out (wanted rc 1 and '$want')"; status=1
  fi
}

# The tiny preset: added tokens have fixed ids (2011 + their index in docs/reference/internvl3.md §8.2 order).
check "tiny added tokens" "$("$sgdrive" tokenize --tokenizer tiny '<img><IMG_CONTEXT></img>')" "[2033, 2035, 2034]"
ids=$("$sgdrive" tokenize "Turn left at the junction, then -t-0: (+1.23, -0.45, 0.0)")
check "tiny round trip" "$("$sgdrive" tokenize --decode "$ids")" "Turn left at the junction, then -t-0: (+1.23, -0.45, 0.0)"
check "skip special" "$("$sgdrive" tokenize --decode --skip-special '[2012, 2033, 2035, 2034]')" ""

# Train a small tokenizer on a small corpus, then use it as a file.
printf 'the ego vehicle turns left at the junction.\nthe ego vehicle goes straight.\n' > "$tmp/corpus.txt"
"$sgdrive" tokenize train --corpus "$tmp/corpus.txt" --vocab-size 320 --out "$tmp/tok.json" >/dev/null || { echo "FAIL: train"; status=1; }
check "trained round trip" "$("$sgdrive" tokenize --tokenizer "$tmp/tok.json" --decode "$("$sgdrive" tokenize --tokenizer "$tmp/tok.json" 'the ego vehicle')")" "the ego vehicle"
check "trained ids" "$("$sgdrive" tokenize --tokenizer "$tmp/tok.json" '<WORLD TOKEN>')" "[314]"

# Errors: a missing file, a file that is not a tokenizer, malformed JSON, bad ids, a corpus too small.
expect_error "$tmp/missing.json" "$sgdrive" tokenize --tokenizer "$tmp/missing.json" hi
echo '{"model": {"vocab": {"a": 0}, "merges": []}}' > "$tmp/bad.json"
expect_error "$tmp/bad.json: 1 vocabulary entries and 0 merges" "$sgdrive" tokenize --tokenizer "$tmp/bad.json" hi
echo '{"model": ' > "$tmp/syntax.json"
expect_error "$tmp/syntax.json" "$sgdrive" tokenize --tokenizer "$tmp/syntax.json" hi
expect_error "out of range" "$sgdrive" tokenize --decode '[99999]'
expect_error "JSON array of token ids" "$sgdrive" tokenize --decode 'hello'
expect_error "allows only" "$sgdrive" tokenize train --corpus "$tmp/corpus.txt" --vocab-size 100000 --out "$tmp/big.json"
[ -e "$tmp/big.json" ] && { echo "FAIL: a failed train left $tmp/big.json"; status=1; }
exit $status
