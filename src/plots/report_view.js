// The 3D view of report.html (src/plots/report_page.rs): the aggregates of the page's
// `aggregate-data` JSON as spheres, coloured by each particle's external fraction.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const data = JSON.parse(document.getElementById('aggregate-data').textContent);
const canvas = document.getElementById('aggregate-view');
const caption = document.getElementById('view-caption');
const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(1);
renderer.setSize(canvas.width, canvas.height, false);

const scene = new THREE.Scene();
scene.background = new THREE.Color(0xffffff);
const camera = new THREE.PerspectiveCamera(35, canvas.width / canvas.height, 0.01, 1e5);
// Soft light from the camera's upper left, so every view is lit the same way.
const light = new THREE.DirectionalLight(0xffffff, 0.8);
light.position.set(-1, 1, 2);
camera.add(light);
scene.add(camera);
scene.add(new THREE.AmbientLight(0xffffff, 0.45));

const controls = new OrbitControls(camera, canvas);
controls.enableDamping = false;
const sphere = new THREE.SphereGeometry(1, 32, 16);
const poreMaterial = new THREE.MeshBasicMaterial({ color: 0x0072b2, wireframe: true, transparent: true, opacity: 0.6 });
let shown = null;

function render() {
  renderer.render(scene, camera);
}

function show(k) {
  if (shown) {
    scene.remove(shown);
    shown.children.forEach((m) => m.dispose && m.dispose());
  }
  const a = data.aggregates[k];
  const n = a.radii_um.length;
  shown = new THREE.Group();
  const spheres = new THREE.InstancedMesh(sphere, new THREE.MeshLambertMaterial({ color: 0xffffff }), n);
  const pores = a.closed_pore.filter((p) => p).length;
  const poreMesh = pores > 0 ? new THREE.InstancedMesh(sphere, poreMaterial, pores) : null;
  const m = new THREE.Matrix4();
  const colour = new THREE.Color();
  let extent = 0;
  let p = 0;
  for (let i = 0; i < n; i++) {
    const [x, y, z] = a.centres_um[i];
    const r = a.radii_um[i];
    m.makeScale(r, r, r).setPosition(x, y, z);
    spheres.setMatrixAt(i, m);
    spheres.setColorAt(i, colour.set(a.colours[i]));
    if (a.closed_pore[i]) {
      m.makeScale(1.03 * r, 1.03 * r, 1.03 * r).setPosition(x, y, z);
      poreMesh.setMatrixAt(p++, m);
    }
    extent = Math.max(extent, Math.hypot(x, y, z) + r);
  }
  shown.add(spheres);
  if (poreMesh) shown.add(poreMesh);
  scene.add(shown);
  // The whole aggregate in view, looking down z (the plane of planar runs).
  const distance = extent / Math.tan((camera.fov * Math.PI) / 360) * 1.1;
  camera.position.set(0, 0, distance);
  camera.near = distance / 100;
  camera.far = distance * 100;
  camera.updateProjectionMatrix();
  controls.target.set(0, 0, 0);
  controls.update();
  caption.textContent = `aggregate ${a.label}: ${n} particles, ${pores} facing closed pores`;
  render();
  window.flocdemView = { shown: k, external_fraction: a.external_fraction, scale: data.scale, rendered: true };
}

controls.addEventListener('change', render);
document.querySelectorAll('#view-choice button').forEach((b) => {
  b.addEventListener('click', () => show(Number(b.dataset.aggregate)));
});
show(0);
