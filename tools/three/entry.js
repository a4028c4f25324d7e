// What replay.html (sim/assets/replay/app.js) takes of three.js, by name: esbuild bundles just
// these, tree-shaken, into one classic script that sets the global MPC_THREE. A name app.js uses
// must be listed here (mpc-sim's unit test `the_viewer_uses_only_what_the_bundle_exports`).
export {
  Box3, BoxGeometry, BufferAttribute, BufferGeometry, CapsuleGeometry, Color, CylinderGeometry,
  DirectionalLight, EdgesGeometry, GridHelper, Group, HemisphereLight, Line, LineBasicMaterial,
  LineSegments, Matrix4, Mesh, MeshBasicMaterial, MeshLambertMaterial, PerspectiveCamera, Points,
  PointsMaterial, Scene, SphereGeometry, TorusGeometry, Vector3, WebGLRenderer,
} from 'three';
export { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
