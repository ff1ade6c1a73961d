// Blinn-Phong with one key light and an ambient term; colours are linear and written to
// an sRGB-encoded 8-bit target by the shader itself (the target format is plain Unorm).

struct Globals {
    view_proj: mat4x4<f32>,
    eye: vec4<f32>,
    // Unit direction towards the key light (world).
    light: vec4<f32>,
    // ambient, diffuse, specular, shininess
    shading: vec4<f32>,
};

@group(0) @binding(0) var<uniform> globals: Globals;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) m0: vec4<f32>,
    @location(3) m1: vec4<f32>,
    @location(4) m2: vec4<f32>,
    @location(5) m3: vec4<f32>,
    @location(6) n0: vec4<f32>,
    @location(7) n1: vec4<f32>,
    @location(8) n2: vec4<f32>,
    @location(9) colour: vec4<f32>,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) colour: vec4<f32>,
};

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    let model = mat4x4<f32>(v.m0, v.m1, v.m2, v.m3);
    let normal_matrix = mat3x3<f32>(v.n0.xyz, v.n1.xyz, v.n2.xyz);
    let world = model * vec4<f32>(v.position, 1.0);
    var out: VertexOut;
    out.clip = globals.view_proj * world;
    out.world = world.xyz;
    out.normal = normal_matrix * v.normal;
    out.colour = v.colour;
    return out;
}

fn srgb(linear: vec3<f32>) -> vec3<f32> {
    let c = clamp(linear, vec3<f32>(0.0), vec3<f32>(1.0));
    let low = c * 12.92;
    let high = 1.055 * pow(c, vec3<f32>(1.0 / 2.4)) - 0.055;
    return select(high, low, c <= vec3<f32>(0.0031308));
}

@fragment
fn fs_main(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    var n = normalize(in.normal);
    if (!front) {
        n = -n; // the inside of a see-through solid
    }
    let l = globals.light.xyz;
    let view = normalize(globals.eye.xyz - in.world);
    let h = normalize(l + view);
    let s = globals.shading;
    let diffuse = max(dot(n, l), 0.0);
    let specular = select(0.0, pow(max(dot(n, h), 0.0), s.w), diffuse > 0.0);
    let lit = in.colour.rgb * (s.x + s.y * diffuse) + vec3<f32>(s.z * specular);
    return vec4<f32>(srgb(lit), in.colour.a);
}
