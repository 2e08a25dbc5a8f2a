#!/usr/bin/env bash
# Writes the settings reference (`seamesh settings --markdown`) between the
# settings-reference markers of README.md. Usage: scripts/update_settings_reference.sh [SEAMESH]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
seamesh=${1:-$root/build/bin/seamesh}
readme=$root/README.md
ref=$(mktemp)
out=$(mktemp)
trap 'rm -f "$ref" "$out"' EXIT
"$seamesh" settings --markdown > "$ref"
grep -q '^<!-- settings-reference:begin' "$readme" || { echo "no settings-reference:begin marker in $readme" >&2; exit 1; }
grep -q '^<!-- settings-reference:end -->' "$readme" || { echo "no settings-reference:end marker in $readme" >&2; exit 1; }
awk -v ref="$ref" '
  /^<!-- settings-reference:begin/ { print; while ((getline line < ref) > 0) print line; skip = 1; next }
  /^<!-- settings-reference:end -->/ { skip = 0 }
  !skip { print }
' "$readme" > "$out"
cat "$out" > "$readme"
echo "updated the settings reference in $readme"
