// A small WebGL2 renderer: the wgpu renderer's meshes, instances and shading (Blinn-Phong,
// one key light placed as the video's camera places it, sRGB written by the shader).

Pivot.Mat = {
  // Column-major 4×4 from a solid's 12 floats (rows 0–2 of each column).
  fromModel(src, offset) {
    const m = new Float32Array(16);
    for (let c = 0; c < 4; c++) {
      for (let r = 0; r < 3; r++) m[c * 4 + r] = src[offset + c * 3 + r];
    }
    m[15] = 1;
    return m;
  },
  // Inverse transpose of the upper 3×3 (normals under a scaled model).
  normal(m) {
    const a = m[0], b = m[4], c = m[8], d = m[1], e = m[5], f = m[9], g = m[2], h = m[6], i = m[10];
    const A = e * i - f * h, B = -(d * i - f * g), C = d * h - e * g;
    const det = a * A + b * B + c * C || 1e-30;
    const inv = [A, -(b * i - c * h), b * f - c * e, B, a * i - c * g, -(a * f - c * d), C, -(a * h - b * g), a * e - b * d];
    // inv is row-major inverse; its transpose in column-major is inv read row-major.
    return new Float32Array([inv[0], inv[1], inv[2], inv[3], inv[4], inv[5], inv[6], inv[7], inv[8]].map((v) => v / det));
  },
  mul(a, b) {
    const o = new Float32Array(16);
    for (let c = 0; c < 4; c++) for (let r = 0; r < 4; r++) {
      let s = 0;
      for (let k = 0; k < 4; k++) s += a[k * 4 + r] * b[c * 4 + k];
      o[c * 4 + r] = s;
    }
    return o;
  },
};

Pivot.Vec = {
  sub: (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]],
  add: (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]],
  scale: (a, s) => [a[0] * s, a[1] * s, a[2] * s],
  dot: (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2],
  cross: (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]],
  norm: (a) => Math.hypot(a[0], a[1], a[2]),
  unit: (a) => Pivot.Vec.scale(a, 1 / (Pivot.Vec.norm(a) || 1)),
};

// A pinhole camera as the video's: eye, target, up, vertical field of view; the clip planes
// follow the distance to the target as the Rust camera's do.
Pivot.Camera = class {
  constructor(eye, target, up, fovY) {
    this.eye = eye.slice(); this.target = target.slice(); this.up = up.slice(); this.fovY = fovY;
  }
  viewProjection(aspect) {
    const V = Pivot.Vec;
    const distance = V.norm(V.sub(this.target, this.eye));
    const near = Math.max(distance * 1e-3, 1e-3), far = distance * 20 + 10;
    const f = V.unit(V.sub(this.target, this.eye));
    const s = V.unit(V.cross(f, this.up));
    const u = V.cross(s, f);
    const e = this.eye;
    const view = new Float32Array([s[0], u[0], -f[0], 0, s[1], u[1], -f[1], 0, s[2], u[2], -f[2], 0,
      -V.dot(s, e), -V.dot(u, e), V.dot(f, e), 1]);
    const t = 1 / Math.tan(this.fovY / 2);
    const proj = new Float32Array([t / aspect, 0, 0, 0, 0, t, 0, 0, 0, 0, (far + near) / (near - far), -1,
      0, 0, (2 * far * near) / (near - far), 0]);
    return Pivot.Mat.mul(proj, view);
  }
  // Above and to the left of the camera, as `Camera::light_direction`.
  light() {
    const V = Pivot.Vec;
    const back = V.unit(V.sub(this.eye, this.target));
    const right = V.unit(V.cross(this.up, back));
    const up = V.cross(back, right);
    return V.unit(V.add(V.add(back, V.scale(up, 0.6)), V.scale(right, -0.4)));
  }
};

const VERTEX = `#version 300 es
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
uniform mat4 view_proj;
uniform mat4 model;
uniform mat3 normal_matrix;
out vec3 v_world;
out vec3 v_normal;
void main() {
  vec4 w = model * vec4(position, 1.0);
  v_world = w.xyz;
  v_normal = normal_matrix * normal;
  gl_Position = view_proj * w;
}`;

const FRAGMENT = `#version 300 es
precision highp float;
uniform vec4 colour;
uniform vec3 eye;
uniform vec3 light;
uniform vec4 shading;
uniform int flat_colour;
in vec3 v_world;
in vec3 v_normal;
out vec4 out_colour;
vec3 srgb(vec3 c) {
  c = clamp(c, 0.0, 1.0);
  return mix(1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, c * 12.92, vec3(lessThanEqual(c, vec3(0.0031308))));
}
void main() {
  if (flat_colour == 1) { out_colour = vec4(srgb(colour.rgb), colour.a); return; }
  vec3 n = normalize(v_normal);
  if (!gl_FrontFacing) n = -n;
  vec3 v = normalize(eye - v_world);
  vec3 h = normalize(light + v);
  float d = max(dot(n, light), 0.0);
  float s = d > 0.0 ? pow(max(dot(n, h), 0.0), shading.w) : 0.0;
  vec3 lit = colour.rgb * (shading.x + shading.y * d) + vec3(shading.z * s);
  out_colour = vec4(srgb(lit), colour.a);
}`;

Pivot.Renderer = class {
  constructor(canvas, scene) {
    // No multisampling: with a software GL (no GPU) it costs three frames in four.
    const gl = canvas.getContext("webgl2", { antialias: false, alpha: false, preserveDrawingBuffer: true });
    if (!gl) throw new Error("this browser has no WebGL2");
    this.gl = gl;
    this.canvas = canvas;
    this.shading = scene.shading;
    this.background = scene.background_srgb;
    this.program = this.link(VERTEX, FRAGMENT);
    this.u = {};
    for (const name of ["view_proj", "model", "normal_matrix", "colour", "eye", "light", "shading", "flat_colour"]) {
      this.u[name] = gl.getUniformLocation(this.program, name);
    }
    this.meshes = scene.meshes.map((m) => this.upload(m));
    this.lineBuffer = gl.createBuffer();
    this.lineVao = gl.createVertexArray();
    gl.bindVertexArray(this.lineVao);
    gl.bindBuffer(gl.ARRAY_BUFFER, this.lineBuffer);
    gl.enableVertexAttribArray(0);
    gl.vertexAttribPointer(0, 3, gl.FLOAT, false, 0, 0);
    gl.vertexAttrib3f(1, 0, 0, 1);
    gl.bindVertexArray(null);
    this.identity = new Float32Array([1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]);
  }

  link(vs, fs) {
    const gl = this.gl;
    const shader = (type, text) => {
      const s = gl.createShader(type);
      gl.shaderSource(s, text);
      gl.compileShader(s);
      if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(s));
      return s;
    };
    const p = gl.createProgram();
    gl.attachShader(p, shader(gl.VERTEX_SHADER, vs));
    gl.attachShader(p, shader(gl.FRAGMENT_SHADER, fs));
    gl.linkProgram(p);
    if (!gl.getProgramParameter(p, gl.LINK_STATUS)) throw new Error(gl.getProgramInfoLog(p));
    return p;
  }

  upload(mesh) {
    const gl = this.gl;
    const vao = gl.createVertexArray();
    gl.bindVertexArray(vao);
    const attribute = (location, data) => {
      const b = gl.createBuffer();
      gl.bindBuffer(gl.ARRAY_BUFFER, b);
      gl.bufferData(gl.ARRAY_BUFFER, data, gl.STATIC_DRAW);
      gl.enableVertexAttribArray(location);
      gl.vertexAttribPointer(location, 3, gl.FLOAT, false, 0, 0);
    };
    attribute(0, Pivot.decode(mesh.positions));
    attribute(1, Pivot.decode(mesh.normals));
    const indices = Pivot.decode(mesh.indices);
    const ib = gl.createBuffer();
    gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, ib);
    gl.bufferData(gl.ELEMENT_ARRAY_BUFFER, indices, gl.STATIC_DRAW);
    gl.bindVertexArray(null);
    return { vao, count: indices.length };
  }

  // Matches the drawing buffer to the canvas's displayed size (or a fixed size).
  resize(width, height) {
    const c = this.canvas;
    const ratio = window.devicePixelRatio || 1;
    const w = width || Math.max(1, Math.round(c.clientWidth * ratio));
    const h = height || Math.max(1, Math.round(c.clientHeight * ratio));
    if (c.width !== w || c.height !== h) { c.width = w; c.height = h; }
  }

  // items: {mesh, model (16), colour (4)}; lines: Float32Array of points and a colour.
  draw(camera, items, lines, lineColour, flat) {
    const gl = this.gl;
    const c = this.canvas;
    gl.viewport(0, 0, c.width, c.height);
    const bg = this.background;
    gl.clearColor(bg[0], bg[1], bg[2], 1);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    gl.useProgram(this.program);
    gl.uniformMatrix4fv(this.u.view_proj, false, camera.viewProjection(c.width / c.height));
    gl.uniform3fv(this.u.eye, camera.eye);
    gl.uniform3fv(this.u.light, camera.light());
    gl.uniform4fv(this.u.shading, this.shading);
    gl.uniform1i(this.u.flat_colour, flat ? 1 : 0);
    gl.enable(gl.DEPTH_TEST);
    gl.depthFunc(gl.LESS);
    const opaque = items.filter((i) => i.colour[3] >= 1);
    const eye = camera.eye;
    const distance = (i) => Math.hypot(i.model[12] - eye[0], i.model[13] - eye[1], i.model[14] - eye[2]);
    const clear = items.filter((i) => i.colour[3] < 1).sort((a, b) => distance(b) - distance(a));
    gl.disable(gl.BLEND);
    gl.enable(gl.CULL_FACE);
    gl.depthMask(true);
    for (const i of opaque) this.drawOne(i);
    if (lines && lines.length >= 6) {
      gl.uniform1i(this.u.flat_colour, 1);
      gl.uniformMatrix4fv(this.u.model, false, this.identity);
      gl.uniform4fv(this.u.colour, lineColour);
      gl.bindVertexArray(this.lineVao);
      gl.bindBuffer(gl.ARRAY_BUFFER, this.lineBuffer);
      gl.bufferData(gl.ARRAY_BUFFER, lines, gl.DYNAMIC_DRAW);
      gl.drawArrays(gl.LINE_STRIP, 0, lines.length / 3);
      gl.uniform1i(this.u.flat_colour, flat ? 1 : 0);
    }
    gl.disable(gl.CULL_FACE);
    gl.enable(gl.BLEND);
    gl.blendFuncSeparate(gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA, gl.ONE, gl.ONE_MINUS_SRC_ALPHA);
    gl.depthMask(false);
    for (const i of clear) this.drawOne(i);
    gl.depthMask(true);
    gl.bindVertexArray(null);
  }

  drawOne(item) {
    const gl = this.gl;
    const mesh = this.meshes[item.mesh];
    gl.uniformMatrix4fv(this.u.model, false, item.model);
    gl.uniformMatrix3fv(this.u.normal_matrix, false, item.normal || (item.normal = Pivot.Mat.normal(item.model)));
    gl.uniform4fv(this.u.colour, item.colour);
    gl.bindVertexArray(mesh.vao);
    gl.drawElements(gl.TRIANGLES, mesh.count, gl.UNSIGNED_INT, 0);
  }
};

// The chain walked in the page: between two display frames the robot is drawn at the
// period's own joint positions. Link i+1 = link i · origin · the joint's motion at q.
Pivot.Kinematics = class {
  constructor(chain, parts) {
    this.chain = chain.map((s) => ({ origin: Pivot.Mat.fromModel(s.origin, 0), joint: s.joint }));
    this.parts = parts.map((p) => ({ link: p.link, local: Pivot.Mat.fromModel(p.local, 0) }));
  }

  // Each part's model matrix at q (q[offset ...]), and the tip link's position.
  pose(q, offset) {
    const M = Pivot.Mat;
    let pose = new Float32Array([1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]);
    const links = [pose];
    for (const s of this.chain) {
      pose = M.mul(pose, s.origin);
      if (s.joint) pose = M.mul(pose, motion(s.joint, q[offset + s.joint.dof]));
      links.push(pose);
    }
    const tip = links[links.length - 1];
    return { models: this.parts.map((p) => M.mul(links[p.link], p.local)), tip: [tip[12], tip[13], tip[14]] };
  }
};

// A joint's motion: a slide of v along its axis, or a turn of v about it (Rodrigues).
function motion(joint, v) {
  const [x, y, z] = joint.axis;
  if (joint.slides) return new Float32Array([1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, x * v, y * v, z * v, 1]);
  const c = Math.cos(v), s = Math.sin(v), t = 1 - c;
  return new Float32Array([
    c + t * x * x, t * x * y + s * z, t * x * z - s * y, 0,
    t * x * y - s * z, c + t * y * y, t * y * z + s * x, 0,
    t * x * z + s * y, t * y * z - s * x, c + t * z * z, 0,
    0, 0, 0, 1]);
}
