#!/usr/bin/env bash
# `seamesh vocab train` and `vocab info`: a small vocabulary from a folder and
# a file, the same file for the same seed, and errors that name the file.
source "$(dirname "$0")/common.sh"
tmp="$E2E_DIR/vocab"
rm -rf "$tmp" && mkdir -p "$tmp"
imgs="$DATA/underwater/u45"
need_data "$imgs"
mkdir -p "$tmp/imgs/sub"
cp "$imgs"/1.png "$imgs"/2.png "$tmp/imgs/" && cp "$imgs"/3.png "$tmp/imgs/sub/"
"$SEAMESH" vocab train "$tmp/imgs" "$imgs/4.png" --out "$tmp/a.vocab" --k 4 --levels 3 --seed 3 > "$tmp/train.txt" 2>&1 \
  || { cat "$tmp/train.txt"; fail "vocab train failed"; }
grep -q "from 4 images" "$tmp/train.txt" || { cat "$tmp/train.txt"; fail "vocab train did not find the 4 images (folder recursion)"; }
"$SEAMESH" -q vocab train "$tmp/imgs" "$imgs/4.png" --out "$tmp/b.vocab" --k 4 --levels 3 --seed 3 || fail "second train failed"
cmp -s "$tmp/a.vocab" "$tmp/b.vocab" || fail "the same images and seed gave different vocabularies"
"$SEAMESH" vocab info "$tmp/a.vocab" > "$tmp/info.txt" || fail "vocab info failed"
grep -q "training images: 4" "$tmp/info.txt" || { cat "$tmp/info.txt"; fail "vocab info lacks the training images"; }
grep -q "branching (k): 4" "$tmp/info.txt" || { cat "$tmp/info.txt"; fail "vocab info lacks k"; }
# Without FILE: the shipped vocabulary, found from the build tree.
"$SEAMESH" vocab info > "$tmp/shipped.txt" || { cat "$tmp/shipped.txt"; fail "vocab info found no shipped vocabulary"; }
grep -q "seamesh_orb.vocab" "$tmp/shipped.txt" || { cat "$tmp/shipped.txt"; fail "vocab info did not show the shipped file"; }
expect_error "/nonexistent/images" "$SEAMESH" vocab train /nonexistent/images --out "$tmp/c.vocab"
expect_error "$tmp/info.txt" "$SEAMESH" vocab train "$tmp/info.txt" --out "$tmp/c.vocab"
expect_error "levels" "$SEAMESH" vocab train "$tmp/imgs" --levels 0 --out "$tmp/c.vocab"
expect_error "$tmp/info.txt" "$SEAMESH" vocab info "$tmp/info.txt"
expect_error "$tmp/missing.vocab" "$SEAMESH" vocab info "$tmp/missing.vocab"
echo "vocab ok"
