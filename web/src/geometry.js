// Pure helpers of the viewer, without three.js, so they are easy to reason about.

// Parses a TUM trajectory ("stamp tx ty tz qx qy qz qw" per line, '#'
// comments) into [{stamp, t: [x,y,z], q: [x,y,z,w]}]. Throws naming the file
// and line on a malformed row.
export function parseTum(text, name) {
  const out = [];
  const lines = text.split(/\r?\n/);
  for (let i = 0; i < lines.length; i++) {
    const line = lines[i].trim();
    if (!line || line.startsWith('#')) continue;
    const v = line.split(/\s+/).map(Number);
    if (v.length !== 8 || v.some((x) => !Number.isFinite(x))) {
      throw new Error(`${name}:${i + 1}: expected 8 numbers "stamp tx ty tz qx qy qz qw"`);
    }
    out.push({ stamp: v[0], t: [v[1], v[2], v[3]], q: [v[4], v[5], v[6], v[7]] });
  }
  return out;
}

// Rotates vector v by unit quaternion q = [x,y,z,w].
function rotate(q, v) {
  const [x, y, z, w] = q;
  const n = Math.hypot(x, y, z, w) || 1;
  const qx = x / n, qy = y / n, qz = z / n, qw = w / n;
  // t = 2 q_vec x v ; v' = v + w t + q_vec x t
  const tx = 2 * (qy * v[2] - qz * v[1]);
  const ty = 2 * (qz * v[0] - qx * v[2]);
  const tz = 2 * (qx * v[1] - qy * v[0]);
  return [
    v[0] + qw * tx + (qy * tz - qz * ty),
    v[1] + qw * ty + (qz * tx - qx * tz),
    v[2] + qw * tz + (qx * ty - qy * tx),
  ];
}

// Line segments (flat xyz array, world frame) of a pinhole frustum per pose:
// apex at the camera centre, image corners back-projected to depth `depth_m`
// with the intrinsics {width,height,fx,fy,cx,cy}; camera x right, y down, z forward.
export function frustumSegments(poses, cam, depth_m) {
  const corners = [
    [0, 0],
    [cam.width, 0],
    [cam.width, cam.height],
    [0, cam.height],
  ].map(([u, v]) => [((u - cam.cx) / cam.fx) * depth_m, ((v - cam.cy) / cam.fy) * depth_m, depth_m]);
  const out = [];
  for (const p of poses) {
    const world = corners.map((c) => {
      const r = rotate(p.q, c);
      return [r[0] + p.t[0], r[1] + p.t[1], r[2] + p.t[2]];
    });
    for (let i = 0; i < 4; i++) {
      out.push(...p.t, ...world[i]);
      out.push(...world[i], ...world[(i + 1) % 4]);
    }
  }
  return out;
}

// Axis-aligned bounds {min, max} of the positions of several trajectories, or null.
export function trajectoryBounds(trajectories) {
  let min = null, max = null;
  for (const traj of trajectories) {
    for (const p of traj) {
      if (!min) {
        min = [...p.t];
        max = [...p.t];
      }
      for (let k = 0; k < 3; k++) {
        min[k] = Math.min(min[k], p.t[k]);
        max[k] = Math.max(max[k], p.t[k]);
      }
    }
  }
  return min ? { min, max } : null;
}

// Loop edges of a run's summary.json: line segments (flat xyz array, world
// frame) from each closure's query_position to its match_position, split by
// kind ("loop" or "merge"). Closures without two finite [x, y, z] positions,
// and summaries without "loop_closing" (runs before loop closing), give none.
export function loopEdgeSegments(summary) {
  const out = { loop: [], merge: [], count: 0 };
  const closures = summary && summary.loop_closing && summary.loop_closing.closures;
  if (!Array.isArray(closures)) return out;
  const point = (p) => Array.isArray(p) && p.length === 3 && p.every((v) => typeof v === 'number' && Number.isFinite(v));
  for (const c of closures) {
    if (!c || !point(c.query_position) || !point(c.match_position)) continue;
    const target = c.kind === 'merge' ? out.merge : out.loop;
    target.push(...c.query_position, ...c.match_position);
    out.count++;
  }
  return out;
}
