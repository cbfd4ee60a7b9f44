// The three.js frame of penumbra's frame benchmark (issue 17): loads /scene.glb (a file that
// `penumbra scene export` wrote), draws it from its first glTF camera with its KHR_lights_punctual
// lights, every mesh a MeshLambertMaterial of its base colour (penumbra shades Lambertian), at
// 1920×1080, and times frames.
//
// Query: variant=none|basic|pcf (no shadows, THREE.BasicShadowMap, THREE.PCFShadowMap),
// frames=N, warmup=N, map_size=N (every light's shadow map, a cube face for a point light).
// The result goes to window.bench: { status: 'done', result } or { status: 'error', error }.
//
// One frame is renderer.render() and a 1-pixel gl.readPixels, timed with performance.now(). The
// read-back is the sync: it cannot return before the frame's last draw has written the
// framebuffer, so the time covers the whole frame; gl.finish() in Chromium only promises that the
// GPU process has handed the commands to the driver.
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';

const WIDTH = 1920;
const HEIGHT = 1080;
// variant -> three's shadow map type
const SHADOW_TYPES = { none: null, basic: 'BasicShadowMap', pcf: 'PCFShadowMap' };

const query = new URLSearchParams(location.search);
const options = {
  variant: query.get('variant') ?? 'none',
  frames: Number(query.get('frames') ?? 20),
  warmup: Number(query.get('warmup') ?? 3),
  mapSize: Number(query.get('map_size') ?? 2048),
};
window.bench = { status: 'running' };

function createRenderer() {
  const canvas = document.createElement('canvas');
  canvas.style.width = `${WIDTH}px`;
  canvas.style.height = `${HEIGHT}px`;
  document.body.appendChild(canvas);
  const renderer = new THREE.WebGLRenderer({ canvas, antialias: false, powerPreference: 'high-performance' });
  renderer.setPixelRatio(1);
  renderer.setSize(WIDTH, HEIGHT, false);
  renderer.setClearColor(0x000000, 1);
  const gl = renderer.getContext();
  if (gl.drawingBufferWidth !== WIDTH || gl.drawingBufferHeight !== HEIGHT) {
    throw new Error(`drawing buffer is ${gl.drawingBufferWidth}x${gl.drawingBufferHeight}, not ${WIDTH}x${HEIGHT}`);
  }
  return renderer;
}

function rendererString(gl) {
  const info = gl.getExtension('WEBGL_debug_renderer_info');
  return {
    renderer: info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER),
    vendor: info ? gl.getParameter(info.UNMASKED_VENDOR_WEBGL) : gl.getParameter(gl.VENDOR),
    version: gl.getParameter(gl.VERSION),
  };
}

/** Every mesh as Lambertian with the glTF material's base colour, emission and sidedness. */
function lambertMaterials(root) {
  const made = new Map();
  let triangles = 0;
  root.traverse((object) => {
    if (!object.isMesh) return;
    const source = object.material;
    if (!made.has(source)) {
      made.set(source, new THREE.MeshLambertMaterial({
        name: source.name,
        color: source.color,
        emissive: source.emissive,
        emissiveIntensity: source.emissiveIntensity ?? 1,
        side: source.side,
      }));
      source.dispose();
    }
    object.material = made.get(source);
    const geometry = object.geometry;
    triangles += (geometry.index ? geometry.index.count : geometry.attributes.position.count) / 3;
  });
  return triangles;
}

/**
 * A directional light's shadow camera: orthographic, looking along the light at the centre of the
 * scene's bounds, its box the light-space bounds of the scene's bounding-box corners.
 */
function fitDirectionalShadow(light, scene, bounds) {
  // The direction the light travels: from the light to its target (glTF: the node's -Z).
  const ws_direction = light.target.getWorldPosition(new THREE.Vector3()).sub(light.getWorldPosition(new THREE.Vector3())).normalize();
  const ws_center = bounds.getCenter(new THREE.Vector3());
  const radius = bounds.getBoundingSphere(new THREE.Sphere()).radius;
  light.removeFromParent();
  scene.add(light);
  scene.add(light.target);
  light.position.copy(ws_center).addScaledVector(ws_direction, -2 * radius);
  light.target.position.copy(ws_center);
  light.updateMatrixWorld();
  light.target.updateMatrixWorld();

  const camera = light.shadow.camera;
  camera.position.copy(light.position);
  camera.lookAt(ws_center);
  camera.updateMatrixWorld();
  const ls_bounds = new THREE.Box3();
  for (let corner = 0; corner < 8; corner++) {
    const ws_corner = new THREE.Vector3(
      corner & 1 ? bounds.max.x : bounds.min.x,
      corner & 2 ? bounds.max.y : bounds.min.y,
      corner & 4 ? bounds.max.z : bounds.min.z,
    );
    ls_bounds.expandByPoint(ws_corner.applyMatrix4(camera.matrixWorldInverse));
  }
  camera.left = ls_bounds.min.x;
  camera.right = ls_bounds.max.x;
  camera.bottom = ls_bounds.min.y;
  camera.top = ls_bounds.max.y;
  // The camera looks down its -Z.
  camera.near = -ls_bounds.max.z;
  camera.far = -ls_bounds.min.z;
  camera.updateProjectionMatrix();
  const texel = Math.max(camera.right - camera.left, camera.top - camera.bottom) / options.mapSize;
  light.shadow.normalBias = texel;
  light.shadow.bias = -0.0001;
}

/**
 * A point light's cube shadow: near 0.5 m (three's default), far the farthest bounding-box
 * corner, no bias: three adds its bias to the post-projection depth, where a constant costs
 * metres far from a close near plane.
 */
function fitPointShadow(light, bounds) {
  const ws_position = light.getWorldPosition(new THREE.Vector3());
  let far = 0;
  for (let corner = 0; corner < 8; corner++) {
    const ws_corner = new THREE.Vector3(
      corner & 1 ? bounds.max.x : bounds.min.x,
      corner & 2 ? bounds.max.y : bounds.min.y,
      corner & 4 ? bounds.max.z : bounds.min.z,
    );
    far = Math.max(far, ws_corner.distanceTo(ws_position));
  }
  const camera = light.shadow.camera;
  camera.near = 0.5;
  camera.far = 1.01 * far;
  camera.updateProjectionMatrix();
}

function setUpShadows(renderer, scene, lights) {
  const type = SHADOW_TYPES[options.variant];
  if (type === undefined) throw new Error(`unknown variant '${options.variant}' (none, basic, pcf)`);
  if (type === null) return;
  renderer.shadowMap.enabled = true;
  renderer.shadowMap.type = THREE[type];
  scene.traverse((object) => {
    if (object.isMesh) {
      object.castShadow = true;
      object.receiveShadow = true;
    }
  });
  const bounds = new THREE.Box3();
  scene.traverse((object) => object.isMesh && bounds.expandByObject(object));
  for (const light of lights) {
    light.castShadow = true;
    light.shadow.mapSize.set(options.mapSize, options.mapSize);
    if (light.isDirectionalLight) fitDirectionalShadow(light, scene, bounds);
    else if (light.isPointLight) fitPointShadow(light, bounds);
  }
}

async function main() {
  const renderer = createRenderer();
  const gl = renderer.getContext();
  const gltf = await new GLTFLoader().loadAsync('/scene.glb');
  const scene = gltf.scene;
  const camera = gltf.cameras[0];
  if (!camera) throw new Error('the glTF file has no camera');
  camera.aspect = WIDTH / HEIGHT;
  camera.updateProjectionMatrix();
  const triangles = lambertMaterials(scene);
  // penumbra's ambient is a radiance (ρ · ambient leaves the surface); three's Lambertian ambient
  // leaves ρ/π · irradiance.
  const ambient = gltf.scenes[0]?.userData?.penumbra_scene?.ambient ?? [0, 0, 0];
  if (Math.max(...ambient) > 0) {
    const color = new THREE.Color().setRGB(...ambient, THREE.LinearSRGBColorSpace);
    scene.add(new THREE.AmbientLight(color, Math.PI));
  }
  const lights = [];
  scene.traverse((object) => object.isLight && lights.push(object));
  setUpShadows(renderer, scene, lights);
  scene.updateMatrixWorld(true);

  const pixel = new Uint8Array(4);
  const frame = () => {
    renderer.render(scene, camera);
    gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, pixel);
  };
  for (let i = 0; i < options.warmup; i++) frame();
  const ms = [];
  for (let i = 0; i < options.frames; i++) {
    const start = performance.now();
    frame();
    ms.push(performance.now() - start);
  }
  window.renderPng = () => {
    renderer.render(scene, camera);
    return renderer.domElement.toDataURL('image/png');
  };
  return {
    ...rendererString(gl),
    three: THREE.REVISION,
    variant: options.variant,
    shadow_map_type: SHADOW_TYPES[options.variant] && `THREE.${SHADOW_TYPES[options.variant]}`,
    map_size: SHADOW_TYPES[options.variant] ? options.mapSize : null,
    lights: lights.map((l) => ({ name: l.name, type: l.type, intensity: l.intensity })),
    width: gl.drawingBufferWidth,
    height: gl.drawingBufferHeight,
    device_pixel_ratio: window.devicePixelRatio,
    scene_triangles: triangles,
    // Every triangle drawn in the frame, the shadow passes' included (three's renderer.info).
    triangles_drawn: renderer.info.render.triangles,
    draw_calls: renderer.info.render.calls,
    frames: options.frames,
    warmup: options.warmup,
    sync: '1-pixel readPixels',
    ...stats(ms),
    frame_ms: ms,
  };
}

/** Median, min and max as penumbra's bench takes them (the sample at round(q · (n − 1))). */
function stats(samples) {
  const sorted = [...samples].sort((a, b) => a - b);
  const at = (q) => sorted[Math.round(q * (sorted.length - 1))];
  return { median_ms: at(0.5), min_ms: at(0), max_ms: at(1) };
}

main().then(
  (result) => { window.bench = { status: 'done', result }; },
  (error) => { window.bench = { status: 'error', error: String(error?.stack ?? error) }; },
);
