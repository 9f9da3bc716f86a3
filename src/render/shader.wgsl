// One pass, two targets: shaded colour and per-pixel semantic class.
// Vertex colour alpha = 1 takes the instance tint (car paint), alpha = 0 keeps the vertex colour.

struct Camera {
    view_proj: mat4x4<f32>,
    eye: vec4<f32>,
};

@group(0) @binding(0) var<uniform> camera: Camera;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) colour: vec4<f32>,
    @location(3) class_id: u32,
    @location(4) m0: vec4<f32>,
    @location(5) m1: vec4<f32>,
    @location(6) m2: vec4<f32>,
    @location(7) m3: vec4<f32>,
    @location(8) tint: vec4<f32>,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) colour: vec3<f32>,
    @location(3) @interpolate(flat) class_id: u32,
};

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    let model = mat4x4<f32>(v.m0, v.m1, v.m2, v.m3);
    let world = model * vec4<f32>(v.position, 1.0);
    var out: VertexOut;
    out.clip = camera.view_proj * world;
    out.world = world.xyz;
    out.normal = normalize((model * vec4<f32>(v.normal, 0.0)).xyz);
    out.colour = mix(v.colour.rgb, v.colour.rgb * v.tint.rgb, v.colour.a);
    out.class_id = v.class_id;
    return out;
}

struct FragmentOut {
    @location(0) colour: vec4<f32>,
    @location(1) class_id: u32,
};

const SUN: vec3<f32> = vec3<f32>(0.45, 0.30, 0.84);
const SKY: vec3<f32> = vec3<f32>(0.62, 0.74, 0.90);

@fragment
fn fs_main(f: VertexOut) -> FragmentOut {
    let n = normalize(f.normal);
    let lambert = max(dot(n, normalize(SUN)), 0.0);
    let shade = 0.42 + 0.58 * lambert;
    // Aerial perspective: far things fade towards the sky colour, so near reads from far.
    let d = distance(f.world, camera.eye.xyz);
    let fog = clamp((d - 25.0) / 140.0, 0.0, 0.65);
    var out: FragmentOut;
    out.colour = vec4<f32>(mix(f.colour * shade, SKY, fog), 1.0);
    out.class_id = f.class_id;
    return out;
}
