// seamesh viewer: shows one `seamesh run` output folder in the browser.
//
// Data comes from data/ beside this page (served by `seamesh view`, or copied
// by `seamesh view --static`). A static folder also carries data.js, which
// embeds the files the viewer needs as base64 so that the page works from
// file://, where fetch() is not allowed. data/manifest.json (or the embedded
// manifest) lists the files that exist, so optional files are never requested
// blindly: a 404 would show up as a console error.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { parseTum, frustumSegments, loopEdgeSegments, trajectoryBounds } from './geometry.js';

const COLORS = {
  background: 0x0b1e2d, estimate: 0xffb020, groundTruth: 0x30d080, keyframe: 0x4fc3ff,
  online: 0xb08cff, loop: 0xff3b6b, merge: 0xff00ff,
};

// Our world frame is the first camera's (x right, y down, z forward); glTF is
// Y-up with the viewer looking along -Z. scene.glb carries this same rotation
// in its root node, so trajectories drawn in the world frame must get it too.
const WORLD_TO_GLTF = new THREE.Matrix4().makeScale(1, -1, -1);

const embedded = window.SEAMESH_DATA || null;

function base64ToBytes(b64) {
  const bin = atob(b64);
  const out = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) out[i] = bin.charCodeAt(i);
  return out;
}

async function loadManifest() {
  if (embedded) return embedded.manifest;
  const r = await fetch('data/manifest.json');
  if (!r.ok) throw new Error(`data/manifest.json: HTTP ${r.status}`);
  return (await r.json()).files;
}

async function loadBytes(name) {
  if (embedded) {
    const b64 = embedded.files[name];
    if (b64 === undefined) throw new Error(`${name} is not embedded in data.js`);
    return base64ToBytes(b64).buffer;
  }
  const r = await fetch('data/' + name);
  if (!r.ok) throw new Error(`data/${name}: HTTP ${r.status}`);
  return r.arrayBuffer();
}

async function loadText(name) {
  return new TextDecoder().decode(await loadBytes(name));
}

function parseGlb(buffer, name) {
  return new Promise((resolve, reject) => {
    new GLTFLoader().parse(buffer, '', resolve, (e) => reject(new Error(`${name}: ${e && e.message ? e.message : e}`)));
  });
}

// A photorealistic textured mesh should show the captured colours, not be
// re-lit: swap every material for an unlit one with the same texture.
function makeUnlit(root) {
  const stats = { vertices: 0, triangles: 0 };
  root.traverse((obj) => {
    if (obj.isLine || obj.isPoints) {
      obj.userData.seameshOverlay = true;
      return;
    }
    if (!obj.isMesh) return;
    const geom = obj.geometry;
    stats.vertices += geom.attributes.position.count;
    stats.triangles += geom.index ? geom.index.count / 3 : geom.attributes.position.count / 3;
    const old = Array.isArray(obj.material) ? obj.material[0] : obj.material;
    const map = old && old.map ? old.map : null;
    obj.material = new THREE.MeshBasicMaterial({
      map,
      color: map ? 0xffffff : old && old.color ? old.color : 0xcccccc,
      vertexColors: !map && !!geom.attributes.color,
      side: THREE.DoubleSide,
    });
  });
  return stats;
}

function lineFromPoints(points, color) {
  const geom = new THREE.BufferGeometry().setFromPoints(points.map((p) => new THREE.Vector3(p[0], p[1], p[2])));
  return new THREE.Line(geom, new THREE.LineBasicMaterial({ color }));
}

function setStatus(text, isError) {
  const el = document.getElementById('status');
  el.textContent = text;
  el.classList.toggle('error', !!isError);
}

function addStat(name, value) {
  const dl = document.getElementById('stats');
  const dt = document.createElement('dt');
  dt.textContent = name;
  const dd = document.createElement('dd');
  dd.textContent = value;
  dl.append(dt, dd);
}

async function main() {
  const host = document.getElementById('canvas-host');
  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  renderer.setSize(window.innerWidth, window.innerHeight);
  renderer.setClearColor(COLORS.background, 1);
  host.appendChild(renderer.domElement);

  const scene = new THREE.Scene();
  const camera = new THREE.PerspectiveCamera(50, window.innerWidth / window.innerHeight, 0.01, 1000);
  const controls = new OrbitControls(camera, renderer.domElement);
  controls.enableDamping = true;
  controls.screenSpacePanning = true;

  const world = new THREE.Group();
  world.matrixAutoUpdate = false;
  world.matrix.copy(WORLD_TO_GLTF);
  scene.add(world);

  window.addEventListener('resize', () => {
    camera.aspect = window.innerWidth / window.innerHeight;
    camera.updateProjectionMatrix();
    renderer.setSize(window.innerWidth, window.innerHeight);
  });

  const files = new Set(await loadManifest());
  const summary = files.has('summary.json') ? JSON.parse(await loadText('summary.json')) : null;

  // Trajectories first: they are small, and the frustum size depends on them.
  const estimate = files.has('trajectory.tum') ? parseTum(await loadText('trajectory.tum'), 'trajectory.tum') : [];
  const groundTruth = files.has('groundtruth_aligned.tum')
    ? parseTum(await loadText('groundtruth_aligned.tum'), 'groundtruth_aligned.tum')
    : [];
  const keyframes = files.has('keyframes.tum') ? parseTum(await loadText('keyframes.tum'), 'keyframes.tum') : [];
  // The trajectory as tracked, before loop corrections (runs with loop closing).
  const online = files.has('trajectory_online.tum')
    ? parseTum(await loadText('trajectory_online.tum'), 'trajectory_online.tum')
    : [];

  const estLine = estimate.length ? lineFromPoints(estimate.map((p) => p.t), COLORS.estimate) : null;
  const gtLine = groundTruth.length ? lineFromPoints(groundTruth.map((p) => p.t), COLORS.groundTruth) : null;
  if (estLine) world.add(estLine);
  if (gtLine) world.add(gtLine);
  const onlineLine = online.length ? lineFromPoints(online.map((p) => p.t), COLORS.online) : null;
  if (onlineLine) world.add(onlineLine);

  // Loop edges: query keyframe to matched keyframe of each closure (summary.json).
  const edges = loopEdgeSegments(summary);
  const loopLines = [];
  for (const kind of ['loop', 'merge']) {
    if (!edges[kind].length) continue;
    const geom = new THREE.BufferGeometry();
    geom.setAttribute('position', new THREE.Float32BufferAttribute(edges[kind], 3));
    // Drawn over the mesh: an edge often runs just above the surface it closes over.
    const mat = new THREE.LineBasicMaterial({ color: COLORS[kind], depthTest: false, transparent: true });
    const lines = new THREE.LineSegments(geom, mat);
    lines.renderOrder = 10;
    loopLines.push(lines);
    world.add(lines);
  }

  // Meshes.
  const meshes = {};
  let meshStats = null;
  if (files.has('scene.glb')) {
    const gltf = await parseGlb(await loadBytes('scene.glb'), 'scene.glb');
    meshStats = makeUnlit(gltf.scene);
    meshes.enhanced = gltf.scene;
    scene.add(gltf.scene);
  }
  if (files.has('scene_raw.glb')) {
    const gltf = await parseGlb(await loadBytes('scene_raw.glb'), 'scene_raw.glb');
    makeUnlit(gltf.scene);
    gltf.scene.visible = false;
    meshes.raw = gltf.scene;
    scene.add(gltf.scene);
    document.getElementById('texture-box').hidden = !meshes.enhanced;
  }

  // Bounds of everything, in glTF coordinates, to size frustums and fit the view.
  const box = new THREE.Box3();
  if (meshes.enhanced) box.expandByObject(meshes.enhanced);
  const trajBox = trajectoryBounds([estimate, groundTruth, keyframes, online]);
  if (trajBox) {
    const tb = new THREE.Box3(new THREE.Vector3(...trajBox.min), new THREE.Vector3(...trajBox.max));
    box.union(tb.applyMatrix4(WORLD_TO_GLTF));
  }
  if (box.isEmpty()) box.set(new THREE.Vector3(-1, -1, -1), new THREE.Vector3(1, 1, 1));
  const diag = box.getSize(new THREE.Vector3()).length();

  let kfLines = null;
  if (keyframes.length && summary && summary.camera) {
    const depth = Math.max(0.02, 0.03 * diag);
    const seg = frustumSegments(keyframes, summary.camera, depth);
    const geom = new THREE.BufferGeometry();
    geom.setAttribute('position', new THREE.Float32BufferAttribute(seg, 3));
    kfLines = new THREE.LineSegments(geom, new THREE.LineBasicMaterial({ color: COLORS.keyframe }));
    world.add(kfLines);
  }

  // The GLB also carries the trajectory as a line strip; with trajectory.tum
  // drawn here it would be a duplicate, so it follows the trajectory toggle.
  const glbOverlays = [];
  for (const root of Object.values(meshes)) root.traverse((o) => o.userData.seameshOverlay && glbOverlays.push(o));

  // Controls of the panel.
  const showMesh = document.getElementById('show-mesh');
  const showTraj = document.getElementById('show-traj');
  const showGt = document.getElementById('show-gt');
  const showKf = document.getElementById('show-kf');
  const showOnline = document.getElementById('show-online');
  const showLoops = document.getElementById('show-loops');
  let textureMode = 'enhanced';
  const applyVisibility = () => {
    if (meshes.enhanced) meshes.enhanced.visible = showMesh.checked && (textureMode === 'enhanced' || !meshes.raw);
    if (meshes.raw) meshes.raw.visible = showMesh.checked && textureMode === 'raw';
    for (const o of glbOverlays) o.visible = !estLine && showTraj.checked;
    if (estLine) estLine.visible = showTraj.checked;
    if (gtLine) gtLine.visible = showGt.checked;
    if (kfLines) kfLines.visible = showKf.checked;
    if (onlineLine) onlineLine.visible = showOnline.checked;
    for (const l of loopLines) l.visible = showLoops.checked;
  };
  showGt.disabled = !gtLine;
  showKf.disabled = !kfLines;
  showOnline.disabled = !onlineLine;
  showLoops.disabled = !loopLines.length;
  if (!estLine && !glbOverlays.length) showTraj.disabled = true;
  for (const el of [showMesh, showTraj, showGt, showKf, showOnline, showLoops]) el.addEventListener('change', applyVisibility);
  for (const el of document.querySelectorAll('input[name=texture]')) {
    el.addEventListener('change', () => {
      textureMode = el.value;
      applyVisibility();
    });
  }
  applyVisibility();

  const fitView = () => {
    const center = box.getCenter(new THREE.Vector3());
    const radius = Math.max(0.05, 0.5 * diag);
    const dist = radius / Math.sin(THREE.MathUtils.degToRad(camera.fov / 2));
    // From behind and above the first camera, which looks along -Z in glTF.
    const dir = new THREE.Vector3(0, 0.45, 1).normalize();
    camera.position.copy(center).addScaledVector(dir, dist * 0.9);
    camera.near = Math.max(dist / 1000, 1e-4);
    camera.far = dist * 100;
    camera.updateProjectionMatrix();
    controls.target.copy(center);
    controls.update();
  };
  fitView();
  document.getElementById('fit').addEventListener('click', fitView);

  if (files.has('report.html')) {
    const link = document.getElementById('report-link');
    link.href = 'data/report.html';
    link.hidden = false;
    const btn = document.getElementById('toggle-report');
    btn.disabled = false;
    btn.addEventListener('click', () => {
      const pane = document.getElementById('report-pane');
      const frame = document.getElementById('report-frame');
      if (!frame.src) frame.src = 'data/report.html';
      pane.hidden = !pane.hidden;
    });
  }

  if (summary && Number.isFinite(summary.frames)) addStat('frames', String(summary.frames));
  if (keyframes.length) addStat('keyframes', String(keyframes.length));
  if (meshStats) {
    addStat('mesh vertices', meshStats.vertices.toLocaleString('en'));
    addStat('mesh triangles', Math.round(meshStats.triangles).toLocaleString('en'));
  }
  if (summary && summary.loop_closing) {
    const lc = summary.loop_closing;
    const count = (n, word) => `${n} ${word}${n === 1 ? '' : 's'}`;
    addStat('loop closing', lc.enabled === false ? 'off' : `${count(lc.loops || 0, 'loop')}, ${count(lc.merges || 0, 'merge')}`);
  }
  if (summary && summary.ate && Number.isFinite(summary.ate.rmse)) addStat('ATE RMSE', `${summary.ate.rmse.toFixed(4)} m`);
  if (summary && summary.camera) addStat('image', `${summary.camera.width}\u00d7${summary.camera.height}`);
  setStatus(meshes.enhanced ? 'map loaded' : 'no scene.glb in this folder');

  const state = {
    mesh: !!meshes.enhanced,
    rawTexture: !!meshes.raw,
    vertices: meshStats ? meshStats.vertices : 0,
    triangles: meshStats ? meshStats.triangles : 0,
    trajectoryPoses: estimate.length,
    groundTruthPoses: groundTruth.length,
    keyframes: keyframes.length,
    onlinePoses: online.length,
    loopEdges: edges.count,
    report: files.has('report.html'),
  };
  window.__seameshState = state;
  window.__seameshSetLoops = (on) => {
    showLoops.checked = on;
    applyVisibility();
  };
  window.__seameshSetTexture = (mode) => {
    textureMode = mode;
    applyVisibility();
  };

  let frames = 0;
  const tick = () => {
    controls.update();
    renderer.render(scene, camera);
    // Ready once a frame with the map has been drawn, so a test can screenshot it.
    if (++frames === 2) window.__seameshReady = true;
    requestAnimationFrame(tick);
  };
  tick();
}

main().catch((e) => {
  window.__seameshError = String(e && e.message ? e.message : e);
  setStatus('error: ' + window.__seameshError, true);
  console.error('seamesh viewer:', e);
});
