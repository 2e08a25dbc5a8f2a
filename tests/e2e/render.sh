#!/usr/bin/env bash
# `seamesh render`: a known mesh at known poses gives the depth the geometry
# says (16-bit, DepthMapFactor) and a non-empty colour image; the output
# folder is a small dataset (rgb/, depth/, poses.tum echoing the poses); bad
# input fails with exit 1, a message naming what is wrong, and nothing written.
source "$(dirname "$0")/common.sh"
tmp="$E2E_DIR/render"
rm -rf "$tmp"
mkdir -p "$tmp/mapdir"
px() { python3 "$root/tests/e2e/png_pixel.py" "$@"; }
# A red 2 m x 2 m square in the plane z = 2 (world), seen by the camera at the origin.
cat > "$tmp/quad.ply" <<'PLY'
ply
format ascii 1.0
element vertex 4
property float x
property float y
property float z
property uchar red
property uchar green
property uchar blue
element face 2
property list uchar int vertex_indices
end_header
-1 -1 2 255 0 0
1 -1 2 255 0 0
1 1 2 255 0 0
-1 1 2 255 0 0
3 0 2 1
3 0 3 2
PLY
cp "$tmp/quad.ply" "$tmp/mapdir/mesh.ply"
cat > "$tmp/settings.yaml" <<'YAML'
%YAML:1.0
Camera.fx: 50.0
Camera.fy: 50.0
Camera.cx: 31.5
Camera.cy: 23.5
Camera.width: 64
Camera.height: 48
DepthMapFactor: 5000.0
YAML
printf '# poses\n10.5 0 0 0 0 0 0 1\n11.25 0 0 -0.5 0 0 0 1\n' > "$tmp/poses.tum"

# Two poses from a file: depth 2 m and 2.5 m at the centre, nothing beyond the square's edge.
"$SEAMESH" render "$tmp/quad.ply" --poses "$tmp/poses.tum" --settings "$tmp/settings.yaml" --out "$tmp/out" \
  > "$tmp/log.txt" 2>&1 || { cat "$tmp/log.txt"; fail "render --poses exited non-zero"; }
expect_files "$tmp/out" rgb/000000.png rgb/000001.png depth/000000.png depth/000001.png poses.tum rgb.txt depth.txt \
  associations.txt
check_tum "$tmp/out/poses.tum"
[ "$(awk '{ print $1, $2, $4, $8 }' "$tmp/out/poses.tum" | tr '\n' ';')" = "10.500000 0 0 1;11.250000 0 -0.5 1;" ] ||
  { cat "$tmp/out/poses.tum"; fail "poses.tum does not echo the poses"; }
[ "$(px "$tmp/out/depth/000000.png" 32 24)" = 10000 ] || fail "depth at the centre: $(px "$tmp/out/depth/000000.png" 32 24), want 2 m x 5000"
[ "$(px "$tmp/out/depth/000001.png" 32 24)" = 12500 ] || fail "depth of the second pose: want 2.5 m x 5000"
# Column 3 sees x = (3 - 31.5) / 50 * 2 = -1.14 m: beyond the square, no surface.
[ "$(px "$tmp/out/depth/000000.png" 3 24)" = 0 ] || fail "depth off the square should be 0 (no surface)"
[ "$(px "$tmp/out/rgb/000000.png" 32 24)" = "255 0 0" ] || fail "colour at the centre: $(px "$tmp/out/rgb/000000.png" 32 24), want red"
# The square covers columns 7-56 of all 48 rows: 50 x 48 pixels.
[ "$(px "$tmp/out/rgb/000000.png" --count-nonzero)" = 2400 ] || fail "covered pixels: $(px "$tmp/out/rgb/000000.png" --count-nonzero), want 2400"

# --from/--look-at: 3 m in front of the square, looking at it; an output folder: its mesh named in the log.
"$SEAMESH" render "$tmp/mapdir" --from "0 0 -1" --look-at "0 0 2" --up "0 -1 0" --settings "$tmp/settings.yaml" \
  --out "$tmp/out" --overwrite > "$tmp/log.txt" 2>&1 || { cat "$tmp/log.txt"; fail "render --from/--look-at exited non-zero"; }
grep -qF "mesh: $tmp/mapdir/mesh.ply" "$tmp/log.txt" || { cat "$tmp/log.txt"; fail "the log does not say which mesh file"; }
[ "$(px "$tmp/out/depth/000000.png" 32 24)" = 15000 ] || fail "look-at depth: want 3 m x 5000"
[ -e "$tmp/out/rgb/000001.png" ] && fail "the previous render's images were not replaced"
# --pose, and --set overriding the depth scale.
"$SEAMESH" render "$tmp/quad.ply" --pose "0 0 0 0 0 0 1" --settings "$tmp/settings.yaml" --set DepthMapFactor=1000 \
  --out "$tmp/out" --overwrite > "$tmp/log.txt" 2>&1 || { cat "$tmp/log.txt"; fail "render --pose exited non-zero"; }
[ "$(px "$tmp/out/depth/000000.png" 32 24)" = 2000 ] || fail "DepthMapFactor 1000: want 2000"

# --markers: a frontal view per marker at --distance; --seen-by says which the poses saw.
printf 'kind,label,code,x,y,z,nx,ny,nz,right_x,right_y,right_z,width_m,height_m\n' > "$tmp/markers.csv"
printf 'plate,K7,123,0,0,2,0,0,-1,1,0,0,1.0,0.5\nplate,A1,456,0,0,2,0,0,1,1,0,0,1.0,0.5\n' >> "$tmp/markers.csv"
"$SEAMESH" render "$tmp/quad.ply" --markers "$tmp/markers.csv" --distance 1.5 --seen-by "$tmp/poses.tum" \
  --settings "$tmp/settings.yaml" --out "$tmp/out" --overwrite > "$tmp/log.txt" 2>&1 || { cat "$tmp/log.txt"; fail "render --markers exited non-zero"; }
[ "$(px "$tmp/out/depth/000000.png" 32 24)" = 7500 ] || fail "frontal marker view: want 1.5 m x 5000"
expect_files "$tmp/out" ocr/000000.png markers.csv
# The first faces the poses (seen by both), the second faces away (never seen).
[ "$(tail -n +2 "$tmp/out/markers.csv" | cut -d, -f3,5,6 | tr '\n' ';')" = "K7,1,2;A1,0,0;" ] ||
  { cat "$tmp/out/markers.csv"; fail "markers.csv: wrong seen flags"; }
grep -q "1 of 2 seen" "$tmp/log.txt" || { cat "$tmp/log.txt"; fail "the summary does not say how many markers were seen"; }

# Bad input: exit 1, the message names the problem, nothing written.
bad() {
  local want=$1; shift
  rm -rf "$tmp/bad" "$tmp/bad.partial"
  expect_error "$want" "$SEAMESH" render "$@" --settings "$tmp/settings.yaml" --out "$tmp/bad"
  [ -e "$tmp/bad" ] || [ -e "$tmp/bad.partial" ] && fail "output written despite the error: $*"
  return 0
}
bad "$tmp/none.ply: no such mesh file or output folder" "$tmp/none.ply" --pose "0 0 0 0 0 0 1"
bad "folder holds neither mesh.obj nor mesh.ply" "$tmp/out" --pose "0 0 0 0 0 0 1"
touch "$tmp/scene.glb"
bad "GLB is not read back" "$tmp/scene.glb" --pose "0 0 0 0 0 0 1"
bad "--pose: 'nan' is not finite" "$tmp/quad.ply" --pose "0 0 0 nan 0 0 1"
bad "--pose: 6 numbers given, expected 7" "$tmp/quad.ply" --pose "0 0 0 0 0 1"
bad "has norm 2.0000, not 1" "$tmp/quad.ply" --pose "0 0 0 0 0 0 2"
printf '1 0 0 0 0 0 0 1\n2 0 0 0 0 0 1\n' > "$tmp/short.tum"
bad "short.tum:2" "$tmp/quad.ply" --poses "$tmp/short.tum"
printf '1 0 0 0 nan 0 0 1\n' > "$tmp/nan.tum"
bad "nan.tum:1" "$tmp/quad.ply" --poses "$tmp/nan.tum"
bad "give exactly one of" "$tmp/quad.ply" --pose "0 0 0 0 0 0 1" --from "0 0 0" --look-at "0 0 1"
bad "are the same" "$tmp/quad.ply" --from "0 0 1" --look-at "0 0 1"
printf 'a\nb\n' > "$tmp/broken.ply"
bad "broken.ply" "$tmp/broken.ply" --pose "0 0 0 0 0 0 1"
# A non-empty --out is refused without --overwrite, and left as it was.
mkdir -p "$tmp/keep" && echo precious > "$tmp/keep/notes.txt"
expect_error "pass --overwrite" "$SEAMESH" render "$tmp/quad.ply" --pose "0 0 0 0 0 0 1" \
  --settings "$tmp/settings.yaml" --out "$tmp/keep"
[ "$(cat "$tmp/keep/notes.txt")" = precious ] || fail "--out folder was modified"
printf '%%YAML:1.0\nDepthMapFactor: 5000.0\n' > "$tmp/nocam.yaml"
expect_error "no camera" "$SEAMESH" render "$tmp/quad.ply" --pose "0 0 0 0 0 0 1" --settings "$tmp/nocam.yaml" --out "$tmp/bad"
echo "render: OK"
