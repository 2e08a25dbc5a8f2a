#!/usr/bin/env bash
# The settings reference: generated from the code's declarations, the same
# as the README's, read back by the readers, and every key declared once.
source "$(dirname "$0")/common.sh"
tmp="$E2E_DIR/settings_reference"
rm -rf "$tmp" && mkdir -p "$tmp"

# 1. The README's reference is what the code declares.
"$SEAMESH" settings --markdown > "$tmp/generated.md" || fail "seamesh settings --markdown failed"
awk '/^<!-- settings-reference:end -->/ { on = 0 } on { print } /^<!-- settings-reference:begin/ { on = 1 }' \
  "$root/README.md" > "$tmp/readme.md"
[ -s "$tmp/readme.md" ] || fail "README.md has no settings reference between its markers"
diff -u "$tmp/readme.md" "$tmp/generated.md" > "$tmp/diff.txt" ||
  { cat "$tmp/diff.txt"; fail "README's settings reference differs from the code: run scripts/update_settings_reference.sh"; }

# 2. Every key at its default reads back, and no key is unread.
"$SEAMESH" settings --defaults > "$tmp/defaults.yaml" || fail "seamesh settings --defaults failed"
"$SEAMESH" settings --check "$tmp/defaults.yaml" > "$tmp/check.txt" 2>&1 || { cat "$tmp/check.txt"; fail "defaults do not read back"; }
# With a camera, every key of the file is read by some stage.
{ cat "$tmp/defaults.yaml"; printf 'Camera.fx: 500\nCamera.fy: 500\nCamera.cx: 319.5\nCamera.cy: 239.5\nCamera.width: 640\nCamera.height: 480\n'; } \
  > "$tmp/with_camera.yaml"
"$SEAMESH" settings --check "$tmp/with_camera.yaml" > "$tmp/check2.txt" 2>&1 || { cat "$tmp/check2.txt"; fail "check failed"; }
grep -q "(0 not read by any stage)" "$tmp/check2.txt" || { cat "$tmp/check2.txt"; fail "keys of the defaults that no stage reads"; }

# 3. The shipped settings are valid.
for f in "$root"/settings/*.yaml; do
  "$SEAMESH" settings --check "$f" > "$tmp/ship.txt" 2>&1 || { cat "$tmp/ship.txt"; fail "$f does not pass --check"; }
done

# 4. A bad value is named with its key and file, and the run's exit is 1.
printf '%%YAML:1.0\nMapping.texel_density: 9\n' > "$tmp/bad.yaml"
expect_error "Mapping.texel_density" "$SEAMESH" settings --check "$tmp/bad.yaml"
expect_error "bad.yaml" "$SEAMESH" settings --check "$tmp/bad.yaml"

# 5. Every key is declared once in the library sources (the CLI's flags set
#    keys by name, so apps/ is left out; tests and benches set keys too).
grep -oE '^\| `[^`]+`' "$tmp/generated.md" | sed 's/^| `//; s/`$//' > "$tmp/keys.txt"
[ "$(wc -l < "$tmp/keys.txt")" -gt 100 ] || fail "too few keys in the reference"
while read -r key; do
  n=$(grep -rlF "\"$key\"" "$root/src" --include='*.cc' --include='*.h' |
      grep -v -e '_test\.cc$' -e '_bench\.cc$' -e '/testdata/' | wc -l)
  [ "$n" = 1 ] || fail "settings key $key is spelled in $n library files, not 1: $(grep -rlF "\"$key\"" "$root/src" | tr '\n' ' ')"
done < "$tmp/keys.txt"
echo "settings reference ok ($(wc -l < "$tmp/keys.txt") keys)"
