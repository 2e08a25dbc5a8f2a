// Unit tests of the viewer's pure helpers (node --test web/test/geometry.test.mjs; needs no packages).
import assert from 'node:assert/strict';
import { test } from 'node:test';
import { frustumSegments, loopEdgeSegments, parseTum, trajectoryBounds } from '../src/geometry.js';

const near = (a, b, eps = 1e-9) => assert.ok(Math.abs(a - b) < eps, `${a} != ${b}`);

test('parseTum reads stamp, translation and x y z w quaternion, skipping comments', () => {
  const poses = parseTum('# stamp tx ty tz qx qy qz qw\n\n1.5 1 2 3 0 0 0 1\n2.5 4 5 6 0 0.7071068 0 0.7071068\n', 't.tum');
  assert.equal(poses.length, 2);
  assert.deepEqual(poses[0], { stamp: 1.5, t: [1, 2, 3], q: [0, 0, 0, 1] });
  near(poses[1].q[1], 0.7071068);
});

test('parseTum names the file and line of a bad row', () => {
  assert.throws(() => parseTum('1 2 3 4 5 6 7 8\n1 2 3\n', 'bad.tum'), /bad\.tum:2:/);
  assert.throws(() => parseTum('1 2 3 4 5 6 7 x\n', 'bad.tum'), /bad\.tum:1:/);
});

test('frustum of the identity pose: apex at the origin, corners back-projected to the depth', () => {
  const cam = { width: 640, height: 480, fx: 320, fy: 240, cx: 320, cy: 240 };
  const seg = frustumSegments([{ t: [0, 0, 0], q: [0, 0, 0, 1] }], cam, 2);
  assert.equal(seg.length, 8 * 2 * 3);  // 4 edges from the apex + 4 around the image, 2 points each
  assert.deepEqual(seg.slice(0, 3), [0, 0, 0]);
  // Corner (0,0): x = (0-320)/320*2 = -2, y = (0-240)/240*2 = -2, z = 2 (x right, y down, z forward).
  assert.deepEqual(seg.slice(3, 6), [-2, -2, 2]);
});

test('frustum follows the pose: a 90 degree turn about y maps forward z to x', () => {
  const cam = { width: 2, height: 2, fx: 1, fy: 1, cx: 1, cy: 1 };
  const s = Math.SQRT1_2;
  const seg = frustumSegments([{ t: [10, 0, 0], q: [0, s, 0, s] }], cam, 1);
  // Corner (0,0) in the camera is (-1,-1,1); rotated by +90 degrees about y: (1,-1,1) -> x' = z, z' = -x.
  near(seg[3], 10 + 1);
  near(seg[4], -1);
  near(seg[5], 1);
});

test('trajectoryBounds covers every trajectory and is null when empty', () => {
  assert.equal(trajectoryBounds([[], []]), null);
  const b = trajectoryBounds([[{ t: [1, -2, 3] }], [{ t: [-1, 5, 0] }]]);
  assert.deepEqual(b, { min: [-1, -2, 0], max: [1, 5, 3] });
});

test('loopEdgeSegments: one segment per closure from query to match, split by kind', () => {
  const summary = {
    loop_closing: {
      enabled: true, loops: 2, merges: 1,
      closures: [
        { kind: 'loop', frame: 812, query_position: [1, 2, 3], match_position: [4, 5, 6] },
        { kind: 'merge', frame: 900, query_position: [0, 0, 0], match_position: [0, 1, 0] },
        { kind: 'loop', frame: 950, query_position: [7, 8, 9], match_position: [1, 1, 1] },
      ],
    },
  };
  const e = loopEdgeSegments(summary);
  assert.equal(e.count, 3);
  assert.deepEqual(e.loop, [1, 2, 3, 4, 5, 6, 7, 8, 9, 1, 1, 1]);
  assert.deepEqual(e.merge, [0, 0, 0, 0, 1, 0]);
});

test('loopEdgeSegments: old summaries, loop closing off and closures without positions give no edges', () => {
  for (const s of [null, {}, { loop_closing: { enabled: false, loops: 0, merges: 0, closures: [] } },
    { loop_closing: { closures: 'nope' } }]) {
    assert.deepEqual(loopEdgeSegments(s), { loop: [], merge: [], count: 0 });
  }
  const bad = { loop_closing: { closures: [null, { kind: 'loop', query_position: [1, 2] , match_position: [0, 0, 0] },
    { kind: 'loop', query_position: [1, 2, NaN], match_position: [0, 0, 0] }, { kind: 'loop', query_position: [1, 2, 3] }] } };
  assert.equal(loopEdgeSegments(bad).count, 0);
});
